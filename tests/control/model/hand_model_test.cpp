// HandModel: URDF loading, the shipped hands, kinematics against closed forms and finite
// differences, gravity torques against the potential energy, the hash, and load errors.
#include "dexphase/control/model/hand_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "dexphase/control/spec/diagnostics.hpp"
#include "support/kinematics_probes.hpp"

namespace dexphase::control {
namespace {

const std::string kHands = std::string(DEXPHASE_SCENES_DIR) + "/hands/";

HandModel load(const std::string& file, const std::vector<FingerHint>& hints = {}) {
  HandLoadOptions options;
  options.fingers = hints;
  return HandModel::from_urdf_file(kHands + file, options);
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

// the message of the LoadError that `f` throws, or "" when it does not throw one
template <typename F>
std::string load_error(F&& f) {
  try {
    f();
  } catch (const LoadError& e) {
    return e.what();
  }
  return "";
}

std::vector<std::string> finger_names(const HandModel& h) {
  std::vector<std::string> out;
  for (const auto& f : h.fingers()) out.push_back(f.name);
  return out;
}

std::vector<std::string> link_names(const HandModel& h) {
  std::vector<std::string> out;
  for (const auto& l : h.links()) out.push_back(l.name);
  return out;
}

// a configuration drawn inside the joint limits (continuous joints: within +-pi)
Eigen::VectorXd random_q(const HandModel& h, std::mt19937& rng) {
  Eigen::VectorXd q(h.dof());
  for (int i = 0; i < h.dof(); ++i) {
    const Joint& j = h.dof_joint(i);
    const double lo = std::isfinite(j.lower) ? j.lower : -M_PI;
    const double hi = std::isfinite(j.upper) ? j.upper : M_PI;
    q[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

using testing::fk;
using testing::potential;

// a hand with every joint type, origins with rpy, a non-unit axis, a fixed tip link, and
// joints declared in an order that is not alphabetical
const char* kMixedUrdf = R"(<?xml version="1.0"?>
<robot name="mixed">
  <link name="base"/>
  <link name="slider">
    <inertial><origin xyz="0.01 0 0.02"/><mass value="0.1"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
  </link>
  <link name="arm">
    <inertial><origin xyz="0 0.03 -0.01" rpy="0.1 0.2 0.3"/><mass value="0.05"/>
      <inertia ixx="2e-6" ixy="1e-7" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial>
    <collision><origin xyz="0 0.03 0"/><geometry><box size="0.01 0.06 0.01"/></geometry></collision>
  </link>
  <link name="wheel">
    <inertial><origin xyz="0.002 0 0"/><mass value="0.02"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial>
  </link>
  <link name="pad_tip_link">
    <inertial><mass value="0.005"/>
      <inertia ixx="1e-8" ixy="0" ixz="0" iyy="1e-8" iyz="0" izz="1e-8"/></inertial>
    <collision><origin xyz="0 0 0.004"/><geometry><cylinder radius="0.005" length="0.01"/></geometry></collision>
  </link>
  <link name="camera"/>
  <joint name="z_slide" type="prismatic">
    <parent link="base"/><child link="slider"/>
    <origin xyz="0.1 0.0 0.05" rpy="0.3 -0.2 0.5"/>
    <axis xyz="0 0 2"/>
    <limit lower="-0.02" upper="0.03" effort="20" velocity="0.5"/>
  </joint>
  <joint name="m_hinge" type="revolute">
    <parent link="slider"/><child link="arm"/>
    <origin xyz="0.0 0.02 0.01" rpy="-0.4 0.1 0.0"/>
    <axis xyz="1 1 0"/>
    <limit lower="-1" upper="1.2" effort="4" velocity="3"/>
    <dynamics damping="0.02"/>
  </joint>
  <joint name="b_spin" type="continuous">
    <parent link="arm"/><child link="wheel"/>
    <origin xyz="0 0.06 0" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="a_pad" type="fixed">
    <parent link="wheel"/><child link="pad_tip_link"/>
    <origin xyz="0.01 0.005 0" rpy="0.2 0 0"/>
  </joint>
  <joint name="c_camera" type="fixed">
    <parent link="base"/><child link="camera"/>
    <origin xyz="0 0 0.2"/>
  </joint>
</robot>
)";

HandModel mixed() { return HandModel::from_urdf_string(kMixedUrdf, "mixed.urdf"); }

// --- the shipped hands ---

TEST(HandModelHands, TwoFingerLayout) {
  const HandModel h = load("two_finger.urdf");
  EXPECT_EQ(h.name(), "two_finger");
  EXPECT_EQ(h.source(), kHands + "two_finger.urdf");
  EXPECT_EQ(h.dof(), 4);
  EXPECT_EQ(h.dof_names(), (std::vector<std::string>{"left_j1", "left_j2", "right_j1", "right_j2"}));
  EXPECT_EQ(link_names(h), (std::vector<std::string>{"palm", "left_proximal", "left_tip", "right_proximal", "right_tip"}));
  EXPECT_EQ(finger_names(h), (std::vector<std::string>{"left", "right"}));

  const Finger& left = h.fingers()[0];
  EXPECT_EQ(left.dofs, (std::vector<int>{0, 1}));
  EXPECT_EQ(left.links, (std::vector<int>{1, 2}));
  EXPECT_EQ(left.tip_link, h.link_index("left_tip"));
  EXPECT_EQ(left.p_tip_L, Eigen::Vector3d(0, 0, -0.05));
  EXPECT_EQ(h.fingers()[1].dofs, (std::vector<int>{2, 3}));
  EXPECT_EQ(h.finger_index("right"), 1);
  EXPECT_EQ(h.finger_index("thumb"), -1);

  const Joint& j1 = h.dof_joint(0);
  EXPECT_EQ(j1.name, "left_j1");
  EXPECT_EQ(j1.type, JointType::kRevolute);
  EXPECT_EQ(j1.parent_link, 0);
  EXPECT_EQ(j1.child_link, 1);
  EXPECT_EQ(j1.axis_J, Eigen::Vector3d(0, -1, 0));
  EXPECT_EQ(j1.X_PJ.translation(), Eigen::Vector3d(-0.04, 0, -0.015));
  EXPECT_DOUBLE_EQ(j1.lower, -1.6);
  EXPECT_DOUBLE_EQ(j1.upper, 1.6);
  EXPECT_DOUBLE_EQ(j1.effort_limit, 3.0);
  EXPECT_DOUBLE_EQ(j1.velocity_limit, 6.0);
  EXPECT_DOUBLE_EQ(j1.damping, 0.01);
  EXPECT_DOUBLE_EQ(h.dof_joint(1).effort_limit, 2.0);
  EXPECT_EQ(h.dof_joint(3).axis_J, Eigen::Vector3d(0, 1, 0));
  EXPECT_EQ(h.dof_index("right_j2"), 3);
  EXPECT_EQ(h.dof_index("nope"), -1);
  EXPECT_EQ(h.joint_index("right_j1"), 2);

  // inertias and collisions
  const Link& tip = h.links()[2];
  EXPECT_EQ(tip.parent_joint, 1);
  EXPECT_DOUBLE_EQ(tip.inertial.mass_kg, 0.025);
  EXPECT_DOUBLE_EQ(tip.inertial.X_LC.translation().z(), -0.03);
  ASSERT_EQ(tip.collisions.size(), 2u);
  EXPECT_EQ(tip.collisions[0].type, Shape::Type::kCylinder);
  EXPECT_EQ(tip.collisions[0].size, Eigen::Vector3d(0.007, 0.05, 0));
  EXPECT_EQ(tip.collisions[1].type, Shape::Type::kSphere);
  EXPECT_EQ(tip.collisions[1].size, Eigen::Vector3d(0.008, 0, 0));
  const Link& palm = h.links()[0];
  EXPECT_EQ(palm.parent_joint, -1);
  EXPECT_DOUBLE_EQ(palm.inertial.mass_kg, 0.5);
  ASSERT_EQ(palm.collisions.size(), 1u);
  EXPECT_EQ(palm.collisions[0].type, Shape::Type::kBox);
  EXPECT_EQ(palm.collisions[0].size, Eigen::Vector3d(0.14, 0.04, 0.03));
}

TEST(HandModelHands, ThreeFingerLayout) {
  const HandModel h = load("three_finger.urdf");
  EXPECT_EQ(h.dof(), 9);
  EXPECT_EQ(finger_names(h), (std::vector<std::string>{"f1", "f2", "f3"}));
  EXPECT_EQ(h.dof_names(), (std::vector<std::string>{"f1_abd", "f1_j1", "f1_j2", "f2_abd", "f2_j1", "f2_j2", "f3_abd",
                                                      "f3_j1", "f3_j2"}));
  for (int f = 0; f < 3; ++f) {
    const Finger& finger = h.fingers()[static_cast<std::size_t>(f)];
    EXPECT_EQ(finger.dofs, (std::vector<int>{3 * f, 3 * f + 1, 3 * f + 2}));
    EXPECT_EQ(finger.links.size(), 3u);
    EXPECT_EQ(h.links()[static_cast<std::size_t>(finger.tip_link)].name, finger.name + "_tip");
    EXPECT_EQ(finger.p_tip_L, Eigen::Vector3d(0, 0, -0.04));
    EXPECT_DOUBLE_EQ(h.dof_joint(3 * f).lower, -0.5);
    EXPECT_DOUBLE_EQ(h.dof_joint(3 * f).upper, 0.5);
    EXPECT_DOUBLE_EQ(h.dof_joint(3 * f + 1).upper, 1.6);
  }
  // at q = 0 the tips hang 0.115 m below the palm centre, 0.04 m from its axis, 120 deg apart
  const auto X = fk(h, Eigen::VectorXd::Zero(9));
  for (int f = 0; f < 3; ++f) {
    const Finger& finger = h.fingers()[static_cast<std::size_t>(f)];
    const Eigen::Vector3d p = X[static_cast<std::size_t>(finger.tip_link)] * finger.p_tip_L;
    const double phi = 2.0 * M_PI * f / 3.0;
    EXPECT_NEAR((p - Eigen::Vector3d(0.04 * std::cos(phi), 0.04 * std::sin(phi), -0.115)).norm(), 0.0, 1e-9);
  }
}

TEST(HandModelHands, FourFingerLayout) {
  const HandModel h = load("four_finger.urdf");
  EXPECT_EQ(h.dof(), 12);
  EXPECT_EQ(finger_names(h), (std::vector<std::string>{"middle", "index", "thumb", "ring"}));
  EXPECT_EQ(h.dof_names()[0], "middle_abd");
  EXPECT_EQ(h.dof_names()[8], "thumb_j2");
  EXPECT_EQ(h.fingers()[3].dofs, (std::vector<int>{9, 10, 11}));
  EXPECT_DOUBLE_EQ(h.dof_joint(11).effort_limit, 2.0);
}

TEST(HandModelHands, DeclaredFingersAreTheOnlyFingers) {
  const HandModel h = load("two_finger.urdf", {{"thumb", "right_tip"}});
  EXPECT_EQ(finger_names(h), (std::vector<std::string>{"thumb"}));
  EXPECT_EQ(h.finger_index("thumb"), 0);
  EXPECT_EQ(h.fingers()[0].dofs, (std::vector<int>{2, 3}));
}

// --- kinematics ---

TEST(HandModelKinematics, TwoFingerForwardKinematicsMatchesClosedForm) {
  const HandModel h = load("two_finger.urdf");
  Eigen::VectorXd q(4);
  q << 0.3, -0.2, 0.5, 0.1;
  const auto X = fk(h, q);
  EXPECT_TRUE(X[0].isApprox(Eigen::Isometry3d::Identity(), 0.0));

  // left flexes about -y: its links point along (sin a, 0, -cos a); right about +y: (-sin a, 0, -cos a)
  const double l1 = 0.06, l2 = 0.05;
  const Eigen::Vector3d left_tip(-0.04 + l1 * std::sin(0.3) + l2 * std::sin(0.1), 0.0,
                                 -0.015 - l1 * std::cos(0.3) - l2 * std::cos(0.1));
  const Eigen::Vector3d right_tip(0.04 - l1 * std::sin(0.5) - l2 * std::sin(0.6), 0.0,
                                  -0.015 - l1 * std::cos(0.5) - l2 * std::cos(0.6));
  const Finger& left = h.fingers()[0];
  const Finger& right = h.fingers()[1];
  EXPECT_NEAR((X[2] * left.p_tip_L - left_tip).norm(), 0.0, 1e-12);
  EXPECT_NEAR((X[4] * right.p_tip_L - right_tip).norm(), 0.0, 1e-12);

  // joint 2 of the right finger sits at the end of its proximal link
  const Eigen::Vector3d right_j2(0.04 - l1 * std::sin(0.5), 0.0, -0.015 - l1 * std::cos(0.5));
  EXPECT_NEAR((X[4].translation() - right_j2).norm(), 0.0, 1e-12);
  const Eigen::Matrix3d R_left = Eigen::AngleAxisd(-0.1, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_NEAR((X[2].linear() - R_left).norm(), 0.0, 1e-12);
}

TEST(HandModelKinematics, JacobianMatchesFiniteDifferences) {
  std::mt19937 rng(20240607);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  const double h_step = 1e-6;
  for (const HandModel& h : {load("two_finger.urdf"), load("three_finger.urdf"), load("four_finger.urdf"), mixed()}) {
    SCOPED_TRACE(h.name());
    std::vector<Eigen::Isometry3d> X(h.links().size());
    Eigen::Matrix<double, 3, Eigen::Dynamic> J(3, h.dof());
    double worst = 0.0;
    for (int trial = 0; trial < 200; ++trial) {
      const Eigen::VectorXd q = random_q(h, rng);
      h.forward_kinematics(q, X);
      // every fingertip, and a random point on every link
      std::vector<std::pair<int, Eigen::Vector3d>> points;
      for (const Finger& f : h.fingers()) points.emplace_back(f.tip_link, f.p_tip_L);
      for (std::size_t l = 0; l < h.links().size(); ++l)
        points.emplace_back(static_cast<int>(l), Eigen::Vector3d(u(rng), u(rng), u(rng)));
      for (const auto& [link, p_L] : points) {
        h.point_jacobian(X, link, p_L, J);
        for (int i = 0; i < h.dof(); ++i) {
          Eigen::VectorXd qp = q, qm = q;
          qp[i] += h_step;
          qm[i] -= h_step;
          const Eigen::Vector3d d = (fk(h, qp)[static_cast<std::size_t>(link)] * p_L -
                                     fk(h, qm)[static_cast<std::size_t>(link)] * p_L) /
                                    (2.0 * h_step);
          worst = std::max(worst, (J.col(i) - d).norm());
        }
      }
    }
    EXPECT_LT(worst, 1e-7);
  }
}

TEST(HandModelKinematics, JacobianColumnsOffThePathAreZero) {
  const HandModel h = load("two_finger.urdf");
  std::vector<Eigen::Isometry3d> X(h.links().size());
  Eigen::VectorXd q(4);
  q << 0.2, 0.4, -0.3, 0.7;
  h.forward_kinematics(q, X);
  Eigen::Matrix<double, 3, Eigen::Dynamic> J(3, 4);
  h.point_jacobian(X, h.link_index("left_tip"), h.fingers()[0].p_tip_L, J);
  EXPECT_EQ(J.col(2), Eigen::Vector3d::Zero());
  EXPECT_EQ(J.col(3), Eigen::Vector3d::Zero());
  EXPECT_GT(J.col(0).norm(), 0.1);
  // planar hand: no motion along y
  EXPECT_EQ(J.row(1).norm(), 0.0);
  // the palm does not move
  h.point_jacobian(X, 0, Eigen::Vector3d(0.01, 0.02, 0.03), J);
  EXPECT_EQ(J.norm(), 0.0);
}

// --- gravity ---

TEST(HandModelGravity, HorizontalFingerHoldTorqueByHand) {
  // right finger straight out along -x (q1 = pi/2 about +y): gravity pulls it back down
  // towards q1 = 0, so holding it needs positive torque on both joints:
  //   tau_j1 = g (m1 c1 + m2 (l1 + c2)) = 9.81 (0.03 * 0.03 + 0.025 * (0.06 + 0.03))
  //   tau_j2 = g m2 c2 = 9.81 * 0.025 * 0.03
  // the left finger hangs straight down: no torque
  const HandModel h = load("two_finger.urdf");
  Eigen::VectorXd q(4);
  q << 0.0, 0.0, M_PI / 2, 0.0;
  const auto X = fk(h, q);
  Eigen::VectorXd tau(4);
  h.gravity_torques(X, Eigen::Vector3d(0, 0, -9.81), tau);
  EXPECT_NEAR(tau[0], 0.0, 1e-15);
  EXPECT_NEAR(tau[1], 0.0, 1e-15);
  EXPECT_NEAR(tau[2], 0.0309015, 1e-12);
  EXPECT_NEAR(tau[3], 0.0073575, 1e-12);
}

TEST(HandModelGravity, SingleLinkSignAboutY) {
  // a link along +x on a joint about +y: +q turns +x towards -z, so gravity helps +q and
  // the hold torque is negative: tau = -m g l
  const char* urdf = R"(<robot name="one">
    <link name="base"/>
    <link name="bar"><inertial><origin xyz="0.1 0 0"/><mass value="0.2"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial></link>
    <joint name="j" type="revolute"><parent link="base"/><child link="bar"/><axis xyz="0 1 0"/>
      <limit lower="-3" upper="3" effort="5" velocity="1"/></joint>
  </robot>)";
  const HandModel h = HandModel::from_urdf_string(urdf, "one.urdf");
  Eigen::VectorXd tau;
  h.gravity_torques(fk(h, Eigen::VectorXd::Zero(1)), Eigen::Vector3d(0, 0, -9.81), tau);
  ASSERT_EQ(tau.size(), 1);
  EXPECT_NEAR(tau[0], -0.2 * 9.81 * 0.1, 1e-15);
  // it is the slope of V(q) = -m g . p_com = -m 9.81 l sin q at q = 0
  EXPECT_NEAR((potential(h, Eigen::VectorXd::Constant(1, 1e-6), {0, 0, -9.81}) -
               potential(h, Eigen::VectorXd::Constant(1, -1e-6), {0, 0, -9.81})) /
                  2e-6,
              tau[0], 1e-9);
}

TEST(HandModelGravity, HoldTorqueIsSlopeOfPotential) {
  std::mt19937 rng(7);
  const double h_step = 1e-6;
  for (const HandModel& h : {load("two_finger.urdf"), load("three_finger.urdf"), load("four_finger.urdf"), mixed()}) {
    SCOPED_TRACE(h.name());
    double worst = 0.0;
    Eigen::VectorXd tau(h.dof());
    for (int trial = 0; trial < 200; ++trial) {
      const Eigen::VectorXd q = random_q(h, rng);
      const Eigen::Vector3d g_B = Eigen::AngleAxisd(0.01 * trial, Eigen::Vector3d(1, 2, 0).normalized()) *
                                  Eigen::Vector3d(0, 0, -9.81);
      h.gravity_torques(fk(h, q), g_B, tau);
      for (int i = 0; i < h.dof(); ++i) {
        Eigen::VectorXd qp = q, qm = q;
        qp[i] += h_step;
        qm[i] -= h_step;
        const double dV = (potential(h, qp, g_B) - potential(h, qm, g_B)) / (2.0 * h_step);
        worst = std::max(worst, std::abs(tau[i] - dV));
      }
    }
    EXPECT_LT(worst, 1e-7);
  }
}

// --- the mixed hand: joint types, order, conversions ---

TEST(HandModelUrdf, JointTypesOrderAndAxes) {
  const HandModel h = mixed();
  // depth first from the root, children in document order (not urdfdom's alphabetical order)
  EXPECT_EQ(link_names(h), (std::vector<std::string>{"base", "slider", "arm", "wheel", "pad_tip_link", "camera"}));
  EXPECT_EQ(h.dof_names(), (std::vector<std::string>{"z_slide", "m_hinge", "b_spin"}));
  ASSERT_EQ(h.joints().size(), 5u);
  for (std::size_t i = 0; i < h.joints().size(); ++i) {
    EXPECT_LT(h.joints()[i].parent_link, h.joints()[i].child_link);
    EXPECT_EQ(h.links()[static_cast<std::size_t>(h.joints()[i].child_link)].parent_joint, static_cast<int>(i));
  }
  const Joint& slide = h.joints()[0];
  EXPECT_EQ(slide.type, JointType::kPrismatic);
  EXPECT_EQ(slide.axis_J, Eigen::Vector3d(0, 0, 1));
  EXPECT_DOUBLE_EQ(slide.lower, -0.02);
  EXPECT_DOUBLE_EQ(slide.upper, 0.03);
  const Joint& hinge = h.joints()[1];
  EXPECT_NEAR((hinge.axis_J - Eigen::Vector3d(1, 1, 0) / std::sqrt(2.0)).norm(), 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(hinge.damping, 0.02);
  const Joint& spin = h.joints()[2];
  EXPECT_EQ(spin.type, JointType::kRevolute);
  EXPECT_EQ(spin.lower, -std::numeric_limits<double>::infinity());
  EXPECT_EQ(spin.upper, std::numeric_limits<double>::infinity());
  const Joint& pad = h.joints()[3];
  EXPECT_EQ(pad.type, JointType::kFixed);
  EXPECT_EQ(pad.dof, -1);
  EXPECT_EQ(pad.lower, 0.0);
  EXPECT_EQ(pad.upper, 0.0);
  EXPECT_EQ(h.dof_index("a_pad"), -1);
  // the rpy origin: R = Rz(yaw) Ry(pitch) Rx(roll)
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  EXPECT_NEAR((slide.X_PJ.linear() - R).norm(), 0.0, 1e-12);
  // inertia is symmetric, in the CoM frame
  EXPECT_DOUBLE_EQ(h.links()[2].inertial.inertia_C(0, 1), 1e-7);
  EXPECT_DOUBLE_EQ(h.links()[2].inertial.inertia_C(1, 0), 1e-7);
}

TEST(HandModelUrdf, FingerThroughFixedTipLink) {
  const HandModel h = mixed();
  // the camera is a leaf with no moving joint on its path: not a finger
  ASSERT_EQ(finger_names(h), (std::vector<std::string>{"pad"}));
  const Finger& f = h.fingers()[0];
  EXPECT_EQ(f.dofs, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(f.links, (std::vector<int>{1, 2, 3, 4}));
  EXPECT_EQ(f.tip_link, 4);
  // no sphere on the tip: the centre of its first shape
  EXPECT_EQ(f.p_tip_L, Eigen::Vector3d(0, 0, 0.004));
}

// --- hash ---

TEST(HandModelHash, StableAndSensitive) {
  const std::string path = kHands + "two_finger.urdf";
  const std::string text = read_text(path);
  const std::string a = HandModel::from_urdf_file(path).hash();
  EXPECT_EQ(a.size(), 16u);
  EXPECT_EQ(a.find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_EQ(HandModel::from_urdf_file(path).hash(), a);
  // the source name is not part of the model
  EXPECT_EQ(HandModel::from_urdf_string(text, "elsewhere.urdf").hash(), a);

  // one limit changed
  std::string changed = text;
  const std::string limit = R"(upper="1.6" effort="2")";
  ASSERT_NE(changed.find(limit), std::string::npos);
  changed.replace(changed.find(limit), limit.size(), R"(upper="1.5" effort="2")");
  EXPECT_NE(HandModel::from_urdf_string(changed, "changed.urdf").hash(), a);
  // a finger renamed by a hint
  EXPECT_NE(HandModel::from_urdf_string(text, "x.urdf", HandLoadOptions{{{"thumb", "left_tip"}}}).hash(), a);
  EXPECT_NE(load("three_finger.urdf").hash(), load("four_finger.urdf").hash());
  // declaring the fingers the URDF has, pads not declared, is the same model
  EXPECT_EQ(load("two_finger.urdf", {{"left", "left_tip"}, {"right", "right_tip"}}).hash(), a);
}

TEST(HandModelHash, PinnedForMixedHand) {
  // the hash is a wire identity (session handshake): a change to the canonical text must be
  // deliberate, and bumps the version line inside it
  EXPECT_EQ(mixed().hash(), "889ba8eecaf3bc71");
}

// --- errors ---

TEST(HandModelErrors, MalformedXml) {
  EXPECT_EQ(load_error([] { HandModel::from_urdf_string("<robot name='x'><link name='a'></robot>", "bad.urdf"); }),
            "bad.urdf: error: hand: cannot parse URDF: Error reading end tag.");
}

TEST(HandModelErrors, MissingFile) {
  EXPECT_EQ(load_error([] { HandModel::from_urdf_file("/nonexistent/hand.urdf"); }),
            "/nonexistent/hand.urdf: error: hand: cannot read the URDF file: no such file");
}

TEST(HandModelErrors, UrdfdomReasonsAreKept) {
  EXPECT_EQ(load_error([] { HandModel::from_urdf_string("<robot name='x'/>", "empty.urdf"); }),
            "empty.urdf: error: hand: cannot parse URDF: No link elements found in urdf file");
  EXPECT_EQ(load_error([] {
              HandModel::from_urdf_string("<robot name='x'><link name='a'/><link name='b'/></robot>", "two.urdf");
            }),
            "two.urdf: error: hand: cannot parse URDF: Failed to find root link: Two root links found: [a] and [b]");
}

const char* kMeshUrdf = R"(<robot name="meshy">
  <link name="palm"/>
  <link name="tip">
    <inertial><mass value="0.01"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial>
    <collision><geometry><mesh filename="tip.stl"/></geometry></collision>
  </link>
  <joint name="j" type="revolute"><parent link="palm"/><child link="tip"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>)";

// meshes load (tests/control/model/mesh_test.cpp); a missing one names what was tried
TEST(HandModelErrors, MeshGeometry) {
  EXPECT_EQ(load_error([] { HandModel::from_urdf_string(kMeshUrdf, "mesh.urdf"); }),
            "mesh.urdf:5:26: error: hand.link.tip.collision: mesh file \"tip.stl\" not found; tried tip.stl "
            "(hand.collision can replace the link's collision geometry)");
}

TEST(HandModelErrors, UnknownFingerHint) {
  EXPECT_EQ(load_error([] { load("two_finger.urdf", {{"thumb", "thumb_tip"}}); }),
            kHands + "two_finger.urdf: error: hand.fingers.thumb.tip_link: tip link 'thumb_tip' is not a link of hand "
                     "'two_finger'");
  EXPECT_EQ(load_error([] { load("two_finger.urdf", {{"thumb", "palm"}}); }),
            kHands + "two_finger.urdf: error: hand.fingers.thumb.tip_link: link 'palm' is part of the palm ('palm' and "
                     "the links fixed to it); a fingertip moves");
  EXPECT_EQ(load_error([] { load("two_finger.urdf", {{"left", "right_tip"}, {"left", "left_tip"}}); }),
            kHands + "two_finger.urdf: error: hand.fingers.left: finger 'left' is declared more than once");
}

// a two-link hand whose joint and link elements are replaced to make one error each
std::string one_joint_hand(const std::string& joint_type, const std::string& joint_body,
                           const std::string& tip_body = R"(<inertial><mass value="0.01"/>)"
                                                         R"(<inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial>)") {
  // the tip link is on line 3 (its body on line 4), the joint on line 6 (its body on line 7)
  return R"(<robot name="h">
  <link name="palm"/>
  <link name="tip">
    )" + tip_body + R"(</link>
  <!-- the joint -->
  <joint name="j" type=")" + joint_type + R"("><parent link="palm"/><child link="tip"/>
    )" + joint_body + "</joint>\n</robot>";
}

TEST(HandModelErrors, UnsupportedJoints) {
  EXPECT_EQ(load_error([] { HandModel::from_urdf_string(one_joint_hand("floating", ""), "f.urdf"); }),
            "f.urdf:6:3: error: hand.joint.j: joint type 'floating' is not supported; use revolute, continuous, "
            "prismatic or fixed");
  EXPECT_EQ(load_error([] {
              HandModel::from_urdf_string(
                  one_joint_hand("planar", R"(<limit lower="-1" upper="1" effort="1" velocity="1"/>)"), "p.urdf");
            }),
            "p.urdf:6:3: error: hand.joint.j: joint type 'planar' is not supported; use revolute, continuous, "
            "prismatic or fixed");
  EXPECT_EQ(load_error([] { HandModel::from_urdf_string(one_joint_hand("fixed", ""), "x.urdf"); }),
            "x.urdf: error: hand: the hand has no moving joints");
}

TEST(HandModelErrors, BadAxisAndLimits) {
  EXPECT_EQ(load_error([] {
              HandModel::from_urdf_string(
                  one_joint_hand("revolute", R"(<axis xyz="0 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>)"),
                  "a.urdf");
            }),
            "a.urdf:7:5: error: hand.joint.j.axis: axis has zero length");
  EXPECT_EQ(load_error([] {
              HandModel::from_urdf_string(
                  one_joint_hand("revolute", R"(<limit lower="1" upper="-1" effort="1" velocity="1"/>)"), "l.urdf");
            }),
            "l.urdf:7:5: error: hand.joint.j.limit: lower limit 1 is above upper limit -1");
}

constexpr const char* kNegativeMass =
    R"(<inertial><mass value="-1"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial>)";

TEST(HandModelErrors, MovingLinkNeedsAPositiveMass) {
  EXPECT_EQ(load_error([] { HandModel::from_urdf_string(one_joint_hand("continuous", "", kNegativeMass), "i.urdf"); }),
            "i.urdf:4:15: error: hand.link.tip.inertial: a moving link needs a mass > 0 kg, got -1");
  // without an <inertial>, it loads with a mass assumed (hand_defaults_test)
  EXPECT_GT(HandModel::from_urdf_string(one_joint_hand("continuous", "", ""), "i.urdf").links()[1].inertial.mass_kg, 0.0);
}

// every error at its element, in the file's line order (the link's mass on line 4 before the
// joint's axis and limit on line 7,
// although the checks visit joints first)
TEST(HandModelErrors, AllErrorsOfAFileAreCollected) {
  try {
    HandModel::from_urdf_string(
        one_joint_hand("revolute", R"(<axis xyz="0 0 0"/><limit lower="1" upper="-1" effort="1" velocity="1"/>)",
                       kNegativeMass),
        "many.urdf");
    FAIL() << "expected a LoadError";
  } catch (const LoadError& e) {
    EXPECT_EQ(e.diagnostics().error_count(), 3u);
    EXPECT_EQ(e.diagnostics().str(),
              "many.urdf:4:15: error: hand.link.tip.inertial: a moving link needs a mass > 0 kg, got -1\n"
              "many.urdf:7:5: error: hand.joint.j.axis: axis has zero length\n"
              "many.urdf:7:24: error: hand.joint.j.limit: lower limit 1 is above upper limit -1\n");
  }
}

TEST(HandModelErrors, NotATree) {
  const char* urdf = R"(<robot name="loop">
  <link name="base"/>
  <link name="a"><inertial><mass value="0.01"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial></link>
  <link name="b"><inertial><mass value="0.01"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial></link>
  <joint name="j1" type="continuous"><parent link="base"/><child link="a"/></joint>
  <joint name="j2" type="continuous"><parent link="base"/><child link="b"/></joint>
  <joint name="j3" type="continuous"><parent link="b"/><child link="a"/></joint>
</robot>)";
  EXPECT_EQ(load_error([&] { HandModel::from_urdf_string(urdf, "loop.urdf"); }),
            "loop.urdf:7:3: error: hand.joint.j3: link 'a' is already the child of joint 'j1'; a hand must be a tree");
}

// --- values urdfdom drops or misreads, and files that are not URDF ---

TEST(HandModelErrors, NanMassIsReportedAsWritten) {
  // urdfdom reads a mass it cannot parse as 0 and goes on; the message must show the value
  const std::string urdf = one_joint_hand(
      "revolute", R"(<limit lower="-1" upper="1" effort="1" velocity="1"/>)",
      R"(<inertial><mass value="nan"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial>)");
  EXPECT_EQ(load_error([&] { HandModel::from_urdf_string(urdf, "m.urdf"); }),
            "m.urdf:4:15: error: hand.link.tip.inertial.mass: expected a mass in kg, a number > 0, got \"nan\"");
  const std::string huge = one_joint_hand(
      "revolute", R"(<limit lower="-1" upper="1" effort="1" velocity="1"/>)",
      R"(<inertial><mass value="1e999"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial>)");
  EXPECT_EQ(load_error([&] { HandModel::from_urdf_string(huge, "m.urdf"); }),
            "m.urdf:4:15: error: hand.link.tip.inertial.mass: expected a mass in kg, a number > 0, got \"1e999\"");
}

TEST(HandModelErrors, ValuesUrdfdomDropsAreErrorsAtTheirLink) {
  // a collision radius urdfdom cannot read: it drops the collision and only logs it
  const std::string urdf = one_joint_hand(
      "revolute", R"(<limit lower="-1" upper="1" effort="1" velocity="1"/>)",
      R"(<inertial><mass value="0.01"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial>)"
      R"(<collision><geometry><sphere radius="nan"/></geometry></collision>)");
  EXPECT_EQ(load_error([&] { HandModel::from_urdf_string(urdf, "r.urdf"); }),
            "r.urdf:4:134: error: hand.link.tip: urdfdom could not read this element: radius [nan] is not a valid "
            "float; Could not parse collision element for Link [tip]");
  // an inertia urdfdom cannot read: one message, not a second one about a mass of 0
  const std::string inertia = one_joint_hand(
      "revolute", R"(<limit lower="-1" upper="1" effort="1" velocity="1"/>)",
      R"(<inertial><mass value="0.01"/><inertia ixx="nan" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial>)");
  EXPECT_EQ(load_error([&] { HandModel::from_urdf_string(inertia, "i.urdf"); }),
            "i.urdf:4:35: error: hand.link.tip: urdfdom could not read this element: Inertial: inertia element ixx "
            "is not a valid double; Could not parse inertial element for Link [tip]");
}

TEST(HandModelErrors, NotXmlSaysSo) {
  EXPECT_EQ(load_error([] { HandModel::from_urdf_string("hand:\n  urdf: x\n", "scene.yaml"); }),
            "scene.yaml: error: hand: not an XML file: a URDF starts with `<?xml` or `<robot`, this one with "
            "`hand:`");
  EXPECT_EQ(load_error([] { HandModel::from_urdf_string(" \n\t", "blank.urdf"); }),
            "blank.urdf: error: hand: the URDF file is empty; expected XML with a <robot> element");
}

TEST(HandModelErrors, DirectoryIsNotAUrdf) {
  EXPECT_EQ(load_error([] { HandModel::from_urdf_file(kHands); }),
            kHands + ": error: hand: cannot read the URDF file: it is a directory, not a file");
}

TEST(HandModelErrors, TooLargeOrTooDeepXmlIsRefusedBeforeParsing) {
  // TinyXML recurses once per level: a file 200000 deep crashed it (the element cap
  // refuses that one; this one passes it)
  const std::string deep = "<robot name='d'>" + [] {
    std::string t;
    for (int i = 0; i < 10000; ++i) t += "<a>";
    for (int i = 0; i < 10000; ++i) t += "</a>";
    return t;
  }() + "</robot>";
  EXPECT_EQ(load_error([&] { HandModel::from_urdf_string(deep, "deep.urdf"); }),
            "deep.urdf:1:206: error: hand: XML elements nested deeper than 64 levels; expected at most 64");
  std::string many = "<robot name='m'>";
  for (int i = 0; i < 100001; ++i) many += "<link name='l" + std::to_string(i) + "'/>";
  many += "</robot>";
  EXPECT_EQ(load_error([&] { HandModel::from_urdf_string(many, "many.urdf"); }),
            "many.urdf: error: hand: more than 100000 XML elements; expected at most 100000");
  const std::string big(std::size_t{17} << 20, ' ');
  EXPECT_EQ(load_error([&] { HandModel::from_urdf_string(big, "big.urdf"); }),
            "big.urdf: error: hand: the URDF is 17825792 bytes, more than the limit of 16 MiB (16777216 bytes)");
}

TEST(HandModelErrors, EqualLimitsAreRefused) {
  // urdfdom reads a missing lower or upper as 0: a joint that silently could not move
  EXPECT_EQ(load_error([] {
              HandModel::from_urdf_string(one_joint_hand("revolute", R"(<limit effort="1" velocity="1"/>)"), "e.urdf");
            }),
            "e.urdf:7:5: error: hand.joint.j.limit: lower and upper limits are both 0, so the joint could not move "
            "(a missing `lower` or `upper` reads as 0); give its range, or make it type=\"fixed\"");
  EXPECT_NE(load_error([] {
              HandModel::from_urdf_string(
                  one_joint_hand("prismatic", R"(<limit lower="0.5" upper="0.5" effort="1" velocity="1"/>)"), "p.urdf");
            }).find("lower and upper limits are both 0.5"),
            std::string::npos);
}

TEST(HandModelErrors, CollisionSizesOutOfRange) {
  const auto hand = [](const std::string& geometry) {
    return one_joint_hand(
        "revolute", R"(<limit lower="-1" upper="1" effort="1" velocity="1"/>)",
        R"(<inertial><mass value="0.01"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial>)"
        "<collision><geometry>" + geometry + "</geometry></collision>");
  };
  EXPECT_EQ(load_error([&] { HandModel::from_urdf_string(hand(R"(<sphere radius="1e30"/>)"), "s.urdf"); }),
            "s.urdf:4:134: error: hand.link.tip.collision: collision sphere radius 1e+30 m is out of range; "
            "expected a size in (0, 10] m");
  EXPECT_EQ(load_error([&] { HandModel::from_urdf_string(hand(R"(<box size="0.1 20 0.1"/>)"), "b.urdf"); }),
            "b.urdf:4:134: error: hand.link.tip.collision: collision box side 20 m is out of range; expected a size "
            "in (0, 10] m");
  EXPECT_EQ(load_error([&] { HandModel::from_urdf_string(hand(R"(<cylinder radius="0.01" length="0"/>)"), "c.urdf"); }),
            "c.urdf:4:134: error: hand.link.tip.collision: collision cylinder length 0 m is out of range; expected "
            "a size in (0, 10] m");
  // 10 m itself is accepted
  EXPECT_EQ(load_error([&] { HandModel::from_urdf_string(hand(R"(<sphere radius="10"/>)"), "ok.urdf"); }), "");
}

}  // namespace
}  // namespace dexphase::control
