// HandModel with URDF <mimic> joints: followers are no entries of q and move as
// multiplier * q_leader + offset. The test gripper (tests/data/mimic_gripper.urdf), the
// public Robotiq 2F-85 and Franka hands, the hash, and every mimic error.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <regex>
#include <string>
#include <vector>

#include "dexphase/control/model/hand_model.hpp"
#include "support/kinematics_probes.hpp"
#include "dexphase/control/spec/diagnostics.hpp"
#include "dexphase/control/spec/text_file.hpp"
#include "support/shared_hands.hpp"

namespace dexphase::control {
namespace {

const std::string kGripper = std::string(DEXPHASE_SOURCE_DIR) + "/tests/data/mimic_gripper.urdf";

std::string read(const std::string& path) {
  std::string text;
  const std::string why = read_text_file(path, text);
  EXPECT_EQ(why, "") << path;
  return text;
}

template <typename F>
std::string load_error(F&& f) {
  try {
    f();
  } catch (const LoadError& e) {
    return e.what();
  }
  return "";
}

using testing::fk;
using testing::potential;

// point Jacobians of a point on every link and gravity torques against central finite
// differences with respect to the actuated q, over configurations inside the leaders' limits
void check_derivatives(const HandModel& h, double* worst_jacobian, double* worst_gravity) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  const double step = 1e-6;
  *worst_jacobian = *worst_gravity = 0.0;
  Eigen::Matrix<double, 3, Eigen::Dynamic> J(3, h.dof());
  Eigen::VectorXd tau(h.dof());
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::VectorXd q(h.dof());
    for (int i = 0; i < h.dof(); ++i)
      q[i] = std::uniform_real_distribution<double>(h.dof_joint(i).lower, h.dof_joint(i).upper)(rng);
    const auto X = fk(h, q);
    const Eigen::Vector3d g_B = Eigen::AngleAxisd(0.1 * trial, Eigen::Vector3d(1, 2, 3).normalized()) *
                                Eigen::Vector3d(0, 0, -9.81);
    h.gravity_torques(X, g_B, tau);
    for (int i = 0; i < h.dof(); ++i) {
      Eigen::VectorXd qp = q, qm = q;
      qp[i] += step;
      qm[i] -= step;
      const auto Xp = fk(h, qp), Xm = fk(h, qm);
      for (std::size_t l = 0; l < h.links().size(); ++l) {
        const Eigen::Vector3d p_L(u(rng), u(rng), u(rng));
        h.point_jacobian(X, static_cast<int>(l), p_L, J);
        const Eigen::Vector3d d = (Xp[l] * p_L - Xm[l] * p_L) / (2 * step);
        *worst_jacobian = std::max(*worst_jacobian, (J.col(i) - d).norm());
      }
      const double dV = (potential(h, qp, g_B) - potential(h, qm, g_B)) / (2 * step);
      *worst_gravity = std::max(*worst_gravity, std::abs(tau[i] - dV));
    }
  }
}

// --- the test gripper ---

TEST(HandModelMimic, GripperHasOneDofAndThreeFollowers) {
  HandLoadOptions options;
  Diagnostics warnings;
  options.warnings = &warnings;
  const HandModel h = HandModel::from_urdf_file(kGripper, options);
  EXPECT_TRUE(warnings.empty()) << warnings.str();  // every follower's range is inside its limits
  EXPECT_EQ(h.dof(), 1);
  EXPECT_EQ(h.dof_names(), (std::vector<std::string>{"grip"}));
  EXPECT_EQ(h.dof_joint(0).name, "grip");
  EXPECT_FALSE(h.dof_joint(0).is_follower());
  EXPECT_EQ(h.dof_index("grip"), 0);
  const int grip = h.joint_index("grip");
  struct Expect {
    const char* name;
    double multiplier, offset;
  };
  for (const Expect& e : {Expect{"left_tilt", 5, 0.05}, Expect{"right_grip", -1, 0}, Expect{"right_tilt", -5, -0.05}}) {
    SCOPED_TRACE(e.name);
    const int k = h.joint_index(e.name);
    ASSERT_GE(k, 0);
    const Joint& j = h.joints()[static_cast<std::size_t>(k)];
    EXPECT_TRUE(j.is_follower());
    EXPECT_EQ(j.mimic_of, grip);
    EXPECT_EQ(j.dof, 0);
    EXPECT_EQ(j.mimic_multiplier, e.multiplier);
    EXPECT_EQ(j.mimic_offset, e.offset);
    EXPECT_EQ(h.dof_index(e.name), -1);  // not an entry of q
  }
  // a follower's own limits stay on the joint (the simulator's)
  EXPECT_EQ(h.joints()[static_cast<std::size_t>(h.joint_index("right_grip"))].lower, -0.036);
  // both fingers hang on the one dof, each listed once
  ASSERT_EQ(h.fingers().size(), 2u);
  EXPECT_EQ(h.fingers()[0].name, "left");
  EXPECT_EQ(h.fingers()[0].dofs, (std::vector<int>{0}));
  EXPECT_EQ(h.fingers()[1].name, "right");
  EXPECT_EQ(h.fingers()[1].dofs, (std::vector<int>{0}));
  EXPECT_EQ(h.fingers()[1].links.size(), 2u);
}

TEST(HandModelMimic, FollowersForwardKinematicsByHand) {
  const HandModel h = HandModel::from_urdf_file(kGripper);
  const double q = 0.02;
  const auto X = fk(h, Eigen::VectorXd::Constant(1, q));
  // the left finger slides along -y by q, the right along -y by -q: towards each other
  const auto at = [&](const char* link) { return X[static_cast<std::size_t>(h.link_index(link))]; };
  EXPECT_NEAR((at("left_finger").translation() - Eigen::Vector3d(0, 0.04 - q, -0.01)).norm(), 0, 1e-12);
  EXPECT_NEAR((at("right_finger").translation() - Eigen::Vector3d(0, -0.04 + q, -0.01)).norm(), 0, 1e-12);
  // the tips tilt about x by 5 q + 0.05 and -(5 q + 0.05)
  const double tilt = 5 * q + 0.05;
  EXPECT_NEAR((at("left_tip").translation() - Eigen::Vector3d(0, 0.04 - q, -0.07)).norm(), 0, 1e-12);
  EXPECT_NEAR((at("left_tip").linear() - Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()).toRotationMatrix()).norm(),
              0, 1e-12);
  EXPECT_NEAR((at("right_tip").linear() - Eigen::AngleAxisd(-tilt, Eigen::Vector3d::UnitX()).toRotationMatrix()).norm(),
              0, 1e-12);
  // the fingertip point: (0, 0, -0.03) in the tip frame
  const Finger& left = h.fingers()[0];
  EXPECT_NEAR((at("left_tip") * left.p_tip_L -
               Eigen::Vector3d(0, 0.04 - q + 0.03 * std::sin(tilt), -0.07 - 0.03 * std::cos(tilt)))
                  .norm(),
              0, 1e-12);
}

TEST(HandModelMimic, GripperJacobianAndGravityMatchFiniteDifferences) {
  const HandModel h = HandModel::from_urdf_file(kGripper);
  double jac = 0, grav = 0;
  check_derivatives(h, &jac, &grav);
  EXPECT_LT(jac, 1e-6);
  EXPECT_LT(grav, 1e-6);
  // the tip's Jacobian column gathers all three joints: the left tip moves in by 1 and
  // swings out by 5 * 0.03 cos(tilt) per unit of grip
  const auto X = fk(h, Eigen::VectorXd::Constant(1, 0.0));
  Eigen::Matrix<double, 3, Eigen::Dynamic> J;
  h.point_jacobian(X, h.fingers()[0].tip_link, h.fingers()[0].p_tip_L, J);
  EXPECT_NEAR(J(1, 0), -1 + 5 * 0.03 * std::cos(0.05), 1e-12);
}

// --- the hash ---

TEST(HandModelMimic, HashCoversTheCoupling) {
  const std::string text = read(kGripper);
  const std::string a = HandModel::from_urdf_string(text, "g.urdf").hash();
  for (const auto& [from, to] : {std::pair<std::string, std::string>{R"(multiplier="5")", R"(multiplier="4")"},
                                 {R"(offset="0.05")", R"(offset="0.06")"},
                                 {R"(<mimic joint="grip" multiplier="-1"/>)", ""}}) {
    std::string changed = text;
    ASSERT_NE(changed.find(from), std::string::npos) << from;
    changed.replace(changed.find(from), from.size(), to);
    EXPECT_NE(HandModel::from_urdf_string(changed, "g.urdf").hash(), a) << from << " -> " << to;
  }
  EXPECT_EQ(HandModel::from_urdf_string(text, "elsewhere.urdf").hash(), a);
}

// --- errors: at the <mimic> element ---

// a follower `follow` of `lead`; the <mimic> (or whatever stands for it) is on line 7, column 5
std::string mimic_hand(const std::string& mimic, const std::string& follow_type = "revolute",
                       const std::string& lead_type = "revolute") {
  const std::string inertial =
      R"(<inertial><mass value="0.01"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial>)";
  const std::string limit = R"(<limit lower="-1" upper="1" effort="1" velocity="1"/>)";
  return "<robot name=\"m\">\n"
         "  <link name=\"palm\"/>\n"
         "  <link name=\"a\">" + inertial + "</link>\n"
         "  <link name=\"b\">" + inertial + "</link>\n"
         "  <joint name=\"lead\" type=\"" + lead_type + "\"><parent link=\"palm\"/><child link=\"a\"/>" + limit + "</joint>\n"
         "  <joint name=\"follow\" type=\"" + follow_type + "\"><parent link=\"palm\"/><child link=\"b\"/>" + limit + "\n"
         "    " + mimic + "\n"
         "  </joint>\n"
         "</robot>\n";
}

std::string mimic_error(const std::string& urdf) {
  return load_error([&] { HandModel::from_urdf_string(urdf, "m.urdf"); });
}

TEST(HandModelMimicErrors, ValidFollowerLoads) {
  EXPECT_EQ(mimic_error(mimic_hand(R"(<mimic joint="lead" multiplier="0.5" offset="0.1"/>)")), "");
  // a prismatic joint may follow a revolute one
  const HandModel h = HandModel::from_urdf_string(mimic_hand(R"(<mimic joint="lead"/>)", "prismatic"), "m.urdf");
  EXPECT_EQ(h.dof(), 1);
  EXPECT_EQ(h.joints()[1].mimic_multiplier, 1.0);
  EXPECT_EQ(h.joints()[1].mimic_offset, 0.0);
}

TEST(HandModelMimicErrors, LeaderMissing) {
  EXPECT_EQ(mimic_error(mimic_hand(R"(<mimic joint="nope"/>)")),
            "m.urdf:7:5: error: hand.joint.follow.mimic: mimics joint 'nope', which is not a joint of hand 'm'");
  EXPECT_EQ(mimic_error(mimic_hand(R"(<mimic multiplier="2"/>)")),
            "m.urdf:7:5: error: hand.joint.follow.mimic: <mimic> names no leader; expected <mimic joint=\"LEADER\" "
            "multiplier=\"M\" offset=\"O\"/>");
}

TEST(HandModelMimicErrors, LeaderFixedOrSelf) {
  EXPECT_EQ(mimic_error(mimic_hand(R"(<mimic joint="lead"/>)", "revolute", "fixed")),
            "m.urdf:7:5: error: hand.joint.follow.mimic: mimics joint 'lead', which is fixed; a leader is a revolute, "
            "continuous or prismatic joint");
  EXPECT_EQ(mimic_error(mimic_hand(R"(<mimic joint="follow"/>)")),
            "m.urdf:7:5: error: hand.joint.follow.mimic: joint 'follow' mimics itself; name the joint whose actuator "
            "drives it");
  EXPECT_EQ(mimic_error(mimic_hand(R"(<mimic joint="lead"/>)", "fixed")),
            "m.urdf:7:5: error: hand.joint.follow.mimic: a fixed joint cannot mimic another; make it revolute, "
            "continuous or prismatic, or remove the <mimic>");
}

TEST(HandModelMimicErrors, ChainsAreRefusedWithTheComposedCoupling) {
  // lead <- mid (2 q + 0.2) <- follow (0.5 q_mid + 0.1) = 1 q + 0.2
  std::string urdf = mimic_hand(R"(<mimic joint="mid" multiplier="0.5" offset="0.1"/>)");
  urdf.replace(urdf.find("</robot>"), 8,
               R"(<link name="c"><inertial><mass value="0.01"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial></link>
<joint name="mid" type="revolute"><parent link="palm"/><child link="c"/><limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="lead" multiplier="2" offset="0.2"/></joint>
</robot>)");
  EXPECT_EQ(mimic_error(urdf),
            "m.urdf:7:5: error: hand.joint.follow.mimic: mimics joint 'mid', which itself mimics 'lead'; chains of "
            "mimics are not resolved: mimic 'lead' directly, with multiplier=\"1\" offset=\"0.2\"");
}

TEST(HandModelMimicErrors, NumbersMustBeFinite) {
  EXPECT_EQ(mimic_error(mimic_hand(R"(<mimic joint="lead" multiplier="nan"/>)")),
            "m.urdf:7:5: error: hand.joint.follow.mimic: mimic multiplier \"nan\" is not a finite number; expected q = "
            "multiplier * q_leader + offset with numbers");
  EXPECT_EQ(mimic_error(mimic_hand(R"(<mimic joint="lead" multiplier="2" offset="1e999"/>)")),
            "m.urdf:7:5: error: hand.joint.follow.mimic: mimic offset \"1e999\" is not a finite number; expected q = "
            "multiplier * q_leader + offset with numbers");
  EXPECT_EQ(mimic_error(mimic_hand(R"(<mimic joint="lead" multiplier="two"/>)")),
            "m.urdf:7:5: error: hand.joint.follow.mimic: mimic multiplier \"two\" is not a finite number; expected q = "
            "multiplier * q_leader + offset with numbers");
}

// --- the public hands, their mesh collisions left out ---

// the text without its <collision> elements, each replaced by its line breaks (the lines
// of everything else stay where they are in the file)
std::string without_collisions(const std::string& urdf) {
  const std::regex collision(R"(<collision>[\s\S]*?</collision>)");
  std::string out;
  std::size_t at = 0;
  for (auto m = std::sregex_iterator(urdf.begin(), urdf.end(), collision); m != std::sregex_iterator(); ++m) {
    out += urdf.substr(at, static_cast<std::size_t>(m->position()) - at);
    for (const char c : m->str())
      if (c == '\n') out += c;
    at = static_cast<std::size_t>(m->position() + m->length());
  }
  return out + urdf.substr(at);
}

TEST(HandModelMimicPublicHands, Robotiq2F85HasOneDofAndFiveFollowers) {
  DEXPHASE_REQUIRE_SHARED_HANDS();
  const std::string path = dexphase::test::shared_hand("robotiq_2f_85/robotiq_arg85_description.URDF");
  const HandModel h = HandModel::from_urdf_string(without_collisions(read(path)), path);
  EXPECT_EQ(h.dof(), 1);
  EXPECT_EQ(h.dof_names(), (std::vector<std::string>{"finger_joint"}));
  int followers = 0;
  for (const Joint& j : h.joints())
    if (j.is_follower()) {
      ++followers;
      EXPECT_EQ(j.dof, 0) << j.name;
      EXPECT_EQ(std::abs(j.mimic_multiplier), 1.0) << j.name;
    }
  EXPECT_EQ(followers, 5);
  // three followers turn the other way than their limits allow: a warning each
  HandLoadOptions options;
  Diagnostics warnings;
  options.warnings = &warnings;
  HandModel::from_urdf_string(without_collisions(read(path)), path, options);
  ASSERT_EQ(warnings.warning_count(), 3u) << warnings.str();
  EXPECT_EQ(warnings.items()[0].path, "hand.joint.left_inner_finger_joint.mimic");
  EXPECT_EQ(warnings.items()[0].message,
            "over its leader's range [0, 0.725] the joint would move over [-0.725, 0], outside its own limits [0, "
            "0.8757]: the simulator stops it, and its leader with it, at those limits");
  EXPECT_EQ(warnings.items()[0].loc.str(), path + ":273:5");
  for (const Finger& f : h.fingers()) EXPECT_EQ(f.dofs, (std::vector<int>{0})) << f.name;
  EXPECT_EQ(h.fingers().size(), 4u);
  double jac = 0, grav = 0;
  check_derivatives(h, &jac, &grav);
  EXPECT_LT(jac, 1e-6);
  EXPECT_LT(grav, 1e-6);
}

TEST(HandModelMimicPublicHands, FrankaHandHasOneDof) {
  DEXPHASE_REQUIRE_SHARED_HANDS();
  const std::string path = dexphase::test::shared_hand("franka_hand/hand.urdf");
  // the fingers carry no <inertial> in the file: give them one for the loader
  const std::string text = std::regex_replace(
      without_collisions(read(path)), std::regex(R"((<link name="panda_(left|right)finger">))"),
      R"($1<inertial><origin xyz="0 0 0.02"/><mass value="0.015"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial>)");
  const HandModel h = HandModel::from_urdf_string(text, path);
  EXPECT_EQ(h.dof(), 1);
  EXPECT_EQ(h.dof_names(), (std::vector<std::string>{"panda_finger_joint1"}));
  const Joint& j2 = h.joints()[static_cast<std::size_t>(h.joint_index("panda_finger_joint2"))];
  EXPECT_TRUE(j2.is_follower());
  EXPECT_EQ(j2.mimic_multiplier, 1.0);  // no multiplier: 1
  EXPECT_EQ(j2.mimic_offset, 0.0);      // no offset: 0
  // the fingers open symmetrically: at q the right finger is where the left one is, mirrored in y
  const auto X = fk(h, Eigen::VectorXd::Constant(1, 0.03));
  const Eigen::Vector3d l = X[static_cast<std::size_t>(h.link_index("panda_leftfinger"))].translation();
  const Eigen::Vector3d r = X[static_cast<std::size_t>(h.link_index("panda_rightfinger"))].translation();
  EXPECT_NEAR((l - Eigen::Vector3d(0, 0.03, 0.0584)).norm(), 0, 1e-12);
  EXPECT_NEAR((r - Eigen::Vector3d(0, -0.03, 0.0584)).norm(), 0, 1e-12);
  double jac = 0, grav = 0;
  check_derivatives(h, &jac, &grav);
  EXPECT_LT(jac, 1e-6);
  EXPECT_LT(grav, 1e-6);
}

}  // namespace
}  // namespace dexphase::control
