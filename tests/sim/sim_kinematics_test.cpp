// The controller's kinematics (HandModel: forward kinematics, point Jacobians) against
// Bullet's multibody built from the same model, over random configurations of every
// hand in scenes/hands and of the four public hand models beside the project
// (DEXPHASE_SHARED_DIR/hands: mesh hulls, mimic followers, no inertials), with the base
// placed away from the origin and rotated.
#include <BulletCollision/NarrowPhaseCollision/btPersistentManifold.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "dexphase/control/model/hand_model.hpp"
#include "dexphase/control/spec/scene_spec.hpp"
#include "dexphase/sim/world.hpp"
#include "support/shared_hands.hpp"

namespace dexphase::sim {
namespace {

using control::HandModel;

// one hand to check: its URDF and the options a scene would load it with
struct HandCase {
  std::string name;
  std::string urdf;
  control::HandLoadOptions options;
  bool shared = false;  // one of the public models beside the project
};

std::ostream& operator<<(std::ostream& os, const HandCase& c) { return os << c.urdf; }

std::vector<HandCase> hand_files() {
  std::vector<HandCase> out;
  for (const auto& e : std::filesystem::directory_iterator(std::string(DEXPHASE_SCENES_DIR) + "/hands"))
    if (e.path().extension() == ".urdf") out.push_back({e.path().stem().string(), e.path().string(), {}, false});
  std::sort(out.begin(), out.end(), [](const HandCase& a, const HandCase& b) { return a.name < b.name; });
  return out;
}

// the public hands, as scenes/real_hands loads them (package paths; LEAP's missing palm
// mesh replaced by a box; the Robotiq's follower ranges corrected)
std::vector<HandCase> public_hands() {
  using test::shared_hand;
  std::vector<HandCase> out;
  control::HandLoadOptions allegro, franka, leap, robotiq;
  franka.package_path = {shared_hand("franka_hand")};
  robotiq.package_path = {shared_hand("robotiq_2f_85")};
  for (const char* j : {"left_inner_finger_joint", "right_inner_knuckle_joint", "right_outer_knuckle_joint"})
    robotiq.joint_limits[j] = {-0.8757, 0.0};  // the ranges its multipliers give them
  control::Shape palm;
  palm.type = control::Shape::Type::kBox;
  palm.size = Eigen::Vector3d(0.09, 0.1, 0.04);
  leap.collision["palm_lower"] = {palm};
  out.push_back({"allegro_simlab", shared_hand("allegro_simlab/allegro_hand_description_right.urdf"), allegro, true});
  out.push_back({"franka_hand", shared_hand("franka_hand/hand.urdf"), franka, true});
  out.push_back({"leap_hand", shared_hand("leap_hand/robot.urdf"), leap, true});
  out.push_back({"robotiq_2f_85", shared_hand("robotiq_2f_85/robotiq_arg85_description.URDF"), robotiq, true});
  return out;
}

control::SceneSpec bare_scene(const std::string& urdf) {
  control::SceneSpec s;
  s.hand.urdf = urdf;
  s.hand.base.position = Eigen::Vector3d(0.31, -0.17, 0.42);
  s.hand.base.rpy = Eigen::Vector3d(0.3, -0.2, 0.7);
  s.task.control_rate_hz = 1000;
  return s;
}

double rotation_error(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return (a.transpose() * b - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
}

TEST(SimKinematics, EveryHandInScenesIsChecked) { EXPECT_GE(hand_files().size(), 3u); }

class HandKinematics : public ::testing::TestWithParam<HandCase> {
 protected:
  void SetUp() override {
    if (GetParam().shared) DEXPHASE_REQUIRE_SHARED_HANDS();
  }
};

TEST_P(HandKinematics, ForwardKinematicsAndJacobiansAgreeWithBullet) {
  const HandModel hand = HandModel::from_urdf_file(GetParam().urdf, GetParam().options);
  World world(bare_scene(GetParam().urdf), hand);
  const Eigen::Isometry3d X_WB = world.X_WB();

  std::mt19937_64 rng(7);
  std::vector<Eigen::Isometry3d> X_BL;
  Eigen::Matrix<double, 3, Eigen::Dynamic> J_B;
  double worst_pos = 0, worst_rot = 0, worst_jac = 0, worst_vel = 0, worst_fd = 0, worst_cache = 0;
  for (int trial = 0; trial < 40; ++trial) {
    Eigen::VectorXd q(hand.dof()), qd(hand.dof());
    for (int d = 0; d < hand.dof(); ++d) {
      const control::Joint& j = hand.dof_joint(d);
      std::uniform_real_distribution<double> u(std::max(j.lower, -3.0), std::min(j.upper, 3.0));
      std::uniform_real_distribution<double> v(-2.0, 2.0);
      q[d] = u(rng);
      qd[d] = v(rng);
    }
    world.set_joint_state(q, qd);
    hand.forward_kinematics(q, X_BL);
    for (std::size_t l = 0; l < hand.links().size(); ++l) {
      const int link = static_cast<int>(l);
      const Eigen::Isometry3d X_WL = X_WB * X_BL[l];
      const Eigen::Isometry3d X_WL_bt = world.link_pose_W(link);
      worst_pos = std::max(worst_pos, (X_WL.translation() - X_WL_bt.translation()).cwiseAbs().maxCoeff());
      worst_rot = std::max(worst_rot, rotation_error(X_WL.linear(), X_WL_bt.linear()));
      // Bullet's own cached link transform: its origin is the link's centre of mass
      const int bl = world.bullet_link(link);
      if (bl >= 0) {
        const btVector3 o = world.bullet_hand().getLink(bl).m_cachedWorldTransform.getOrigin();
        const Eigen::Vector3d com_W = X_WL * hand.links()[l].inertial.X_LC.translation();
        worst_cache = std::max(worst_cache, (Eigen::Vector3d(o.x(), o.y(), o.z()) - com_W).cwiseAbs().maxCoeff());
      }
      if (l == 0) continue;
      // the Jacobian of the link's CoM and, for fingertips, of the contact point
      std::vector<Eigen::Vector3d> points{hand.links()[l].inertial.X_LC.translation()};
      for (const auto& f : hand.fingers())
        if (f.tip_link == link) points.push_back(f.p_tip_L);
      for (const Eigen::Vector3d& p_L : points) {
        hand.point_jacobian(X_BL, link, p_L, J_B);
        const Eigen::Matrix<double, 3, Eigen::Dynamic> J_W = X_WB.linear() * J_B;
        worst_jac = std::max(worst_jac, (J_W - world.link_point_jacobian_W(link, p_L)).cwiseAbs().maxCoeff());
        worst_vel = std::max(worst_vel, (J_W * qd - world.link_point_velocity_W(link, p_L)).cwiseAbs().maxCoeff());
      }
    }
    // finite differences of Bullet's own forward kinematics against its Jacobian, fingertips
    const double h = 1e-6;
    for (const auto& f : hand.fingers()) {
      world.set_joint_state(q, qd);
      const auto J_W = world.link_point_jacobian_W(f.tip_link, f.p_tip_L);
      for (int d = 0; d < hand.dof(); ++d) {
        Eigen::VectorXd qp = q, qm = q;
        qp[d] += h;
        qm[d] -= h;
        world.set_joint_state(qp, qd);
        const Eigen::Vector3d pp = world.link_pose_W(f.tip_link) * f.p_tip_L;
        world.set_joint_state(qm, qd);
        const Eigen::Vector3d pm = world.link_pose_W(f.tip_link) * f.p_tip_L;
        worst_fd = std::max(worst_fd, ((pp - pm) / (2 * h) - J_W.col(d)).cwiseAbs().maxCoeff());
      }
    }
  }
  std::printf("pos %.3g rot %.3g cache %.3g jac %.3g vel %.3g fd %.3g\n", worst_pos, worst_rot, worst_cache, worst_jac, worst_vel, worst_fd);
  EXPECT_LT(worst_pos, 1e-9) << GetParam();
  EXPECT_LT(worst_rot, 1e-9) << GetParam();
  EXPECT_LT(worst_cache, 1e-9) << GetParam();
  EXPECT_LT(worst_jac, 1e-9) << GetParam();
  EXPECT_LT(worst_vel, 1e-9) << GetParam();
  EXPECT_LT(worst_fd, 1e-8) << GetParam();
}

// the joint controllers' joint-space inertia (from the HandModel) is Bullet's: a unit
// torque on a hand at rest, without gravity, accelerates it by M^-1 e_i
TEST_P(HandKinematics, JointInertiaAgreesWithBulletsResponseToTorque) {
  const HandModel hand = HandModel::from_urdf_file(GetParam().urdf, GetParam().options);
  for (const control::Joint& j : hand.joints())
    if (j.is_follower())
      GTEST_SKIP() << GetParam().name << " has mimic followers: one substep of a small torque is resolved by the "
                      "gear constraints' solver only to its residual (sim_mimic_test checks the coupled inertia "
                      "under a load the solver resolves)";
  control::SceneSpec spec = bare_scene(GetParam().urdf);
  spec.physics.gravity.setZero();
  World world(spec, hand);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  // the penetrating contact points Bullet finds at the state just set (between the hand's
  // links: the bare scene holds nothing within their reach)
  auto penetrating_points = [&world]() {
    btMultiBodyDynamicsWorld& bw = world.bullet_world();
    bw.performDiscreteCollisionDetection();
    int n = 0;
    for (int m = 0; m < bw.getDispatcher()->getNumManifolds(); ++m) {
      const btPersistentManifold* man = bw.getDispatcher()->getManifoldByIndexInternal(m);
      for (int c = 0; c < man->getNumContacts(); ++c) n += man->getContactPoint(c).getDistance() < 0.0 ? 1 : 0;
    }
    return n;
  };
  double worst = 0.0;
  int overlapping = 0;
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd q(hand.dof());
    // within 0.3 of zero, inside the joint's range (a joint at its limit feels the limit's
    // constraint, not its inertia), and with no two links overlapping: there Bullet's
    // penetration recovery, not the inertia, moves the hand (LEAP's neighbouring fingers'
    // hulls overlap by up to 7.5 mm at some abductions within 0.3 rad, and the response to
    // 1e-3 N m was then 1e4 times too large whichever joint was pushed)
    for (int attempt = 0;; ++attempt) {
      for (int d = 0; d < hand.dof(); ++d) {
        const control::Joint& j = hand.dof_joint(d);
        const double lo = std::max(j.lower + 0.05, -0.3), hi = std::min(j.upper - 0.05, 0.3);
        q[d] = lo < hi ? lo + (hi - lo) * (u(rng) + 0.3) / 0.6 : 0.5 * (j.lower + j.upper);
      }
      world.set_joint_state(q, Eigen::VectorXd::Zero(hand.dof()));
      if (penetrating_points() == 0) break;
      ++overlapping;
      ASSERT_LT(attempt, 100) << GetParam().name << ": no configuration without overlapping links";
    }
    const Eigen::MatrixXd M = world.joint_inertia(q);
    EXPECT_LT((M - M.transpose()).cwiseAbs().maxCoeff(), 1e-15);
    for (int i = 0; i < hand.dof(); ++i) {
      world.set_joint_state(q, Eigen::VectorXd::Zero(hand.dof()));
      Eigen::VectorXd tau = Eigen::VectorXd::Zero(hand.dof());
      tau[i] = 1e-3;
      world.bare_substep(tau);
      Eigen::VectorXd qd(hand.dof());
      for (int d = 0; d < hand.dof(); ++d) qd[d] = world.bullet_hand().getJointVel(world.bullet_link(hand.dof_joint(d).child_link));
      const Eigen::VectorXd tau_back = M * qd / world.physics_dt_s();
      worst = std::max(worst, (tau_back - tau).cwiseAbs().maxCoeff() / 1e-3);
    }
  }
  std::printf("inertia: worst relative torque error %.3g (%d configurations with overlapping links redrawn)\n", worst,
              overlapping);
  EXPECT_LT(worst, 1e-9) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(ScenesHands, HandKinematics, ::testing::ValuesIn(hand_files()),
                         [](const ::testing::TestParamInfo<HandCase>& p) { return p.param.name; });
INSTANTIATE_TEST_SUITE_P(PublicHands, HandKinematics, ::testing::ValuesIn(public_hands()),
                         [](const ::testing::TestParamInfo<HandCase>& p) { return p.param.name; });

}  // namespace
}  // namespace dexphase::sim
