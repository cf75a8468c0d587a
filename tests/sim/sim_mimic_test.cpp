// sim::World with URDF mimic joints (tests/data/mimic_gripper.urdf): each follower is its
// own Bullet joint, held to multiplier * q_leader + offset by a gear constraint, while the
// leader is driven freely and while the fingers squeeze an obstacle; the model's
// kinematics agree with Bullet's at consistent configurations; sensors and actuators
// see the leader only.
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "dexphase/control/model/hand_model.hpp"
#include "dexphase/sim/world.hpp"
#include "support/alloc_counter.hpp"
#include "support/sim_scene.hpp"

namespace dexphase::sim {
namespace {

using control::HandModel;
using control::Joint;

const std::string kGripper = std::string(DEXPHASE_SOURCE_DIR) + "/tests/data/mimic_gripper.urdf";

// the gripper hangs at z = 0.3; between its fingers, 0.03 m wide in y, a fixed block that
// the inner faces reach at grip = 0.04 - 0.005 - 0.015 = 0.02 m
std::string gripper_scene(const std::string& hand_extra = "") {
  return "hand:\n  urdf: " + kGripper + "\n  base: {position: [0, 0, 0.3]}\n" + hand_extra + R"(
obstacles:
  - name: block
    shape: {type: box, size: [0.03, 0.03, 0.04]}
    pose: {position: [0, 0, 0.25]}
physics: {rate_hz: 4000}
)" + testing::kIdleTask;
}

double joint_pos(World& w, const Joint& j) {
  return w.bullet_hand().getJointPos(w.bullet_link(j.child_link));
}

// the largest |q_f - (m q_l + o)| over the followers, from Bullet's joint positions
double coupling_error(World& w, const HandModel& h) {
  double worst = 0.0;
  for (const Joint& j : h.joints()) {
    if (!j.is_follower()) continue;
    const double q_l = joint_pos(w, h.joints()[static_cast<std::size_t>(j.mimic_of)]);
    worst = std::max(worst, std::abs(joint_pos(w, j) - (j.mimic_multiplier * q_l + j.mimic_offset)));
  }
  return worst;
}

TEST(SimMimic, FollowersHoldTheirCouplingFreeAndSqueezing) {
  auto s = testing::load_test_scene(gripper_scene());
  ASSERT_TRUE(s.ok());
  const HandModel& h = *s.hand;
  World w(s.spec, h);
  ASSERT_EQ(h.dof(), 1);
  EXPECT_EQ(w.layout().dof, 1);
  EXPECT_LT(coupling_error(w, h), 1e-12);  // built consistent
  const Joint& grip = h.dof_joint(0);
  control::HandCommand c;
  c.resize(1);
  c.kp[0] = 800;  // N/m
  c.kd[0] = 15;   // N s/m

  // free: 1 s towards 0.01 m, short of the block
  c.q_des[0] = 0.01;
  double worst_free = 0.0;
  while (w.time_s() < 1.0) {
    w.step(c);
    worst_free = std::max(worst_free, coupling_error(w, h));
  }
  EXPECT_NEAR(joint_pos(w, grip), 0.01, 1e-3);
  EXPECT_EQ(w.ground_truth().q[0], joint_pos(w, grip));  // ground truth and encoders read the leader

  // squeezing: commanded to 0.03 m, the block stops the fingers near 0.02 m and the
  // right finger's push reaches the actuator only through the coupling
  c.q_des[0] = 0.03;
  double worst_squeeze = 0.0;
  while (w.time_s() < 2.0) {
    w.step(c);
    worst_squeeze = std::max(worst_squeeze, coupling_error(w, h));
  }
  const double q_l = joint_pos(w, grip);
  std::printf("coupling error: free %.3g, squeezing %.3g; grip at %.4f m, torque sensor %.3f N\n", worst_free,
              worst_squeeze, q_l, w.ground_truth().tau[0]);
  EXPECT_GT(q_l, 0.018);
  EXPECT_LT(q_l, 0.024);  // blocked: not at the commanded 0.03
  // the actuator pushes against the block: kp (q_des - q) at rest, about 800 * 0.01 N
  EXPECT_GT(w.ground_truth().tau[0], 5.0);
  EXPECT_LT(worst_free, 1e-3);
  EXPECT_LT(worst_squeeze, 1e-3);

  // the couplings on the tick path allocate nothing once the contacts are there
  if (!testing::AllocCounter::available()) {
    std::printf("allocation count skipped: no allocation counter under a sanitizer\n");
    return;
  }
  testing::CountAllocations count;
  for (int i = 0; i < 200; ++i) w.step(c);
  EXPECT_EQ(count.count(), 0u);
}

TEST(SimMimic, InitialLeaderPositionPlacesTheFollowers) {
  auto s = testing::load_test_scene(gripper_scene("  initial_q: {grip: 0.015}\n"));
  ASSERT_TRUE(s.ok());
  const HandModel& h = *s.hand;
  World w(s.spec, h);
  EXPECT_DOUBLE_EQ(joint_pos(w, h.dof_joint(0)), 0.015);
  const Joint& tilt = h.joints()[static_cast<std::size_t>(h.joint_index("left_tilt"))];
  EXPECT_DOUBLE_EQ(joint_pos(w, tilt), 5 * 0.015 + 0.05);
  EXPECT_LT(coupling_error(w, h), 1e-15);
}

TEST(SimMimic, KinematicsAgreeWithBulletAtConsistentConfigurations) {
  auto s = testing::load_test_scene(gripper_scene());
  ASSERT_TRUE(s.ok());
  const HandModel& h = *s.hand;
  control::SceneSpec spec = s.spec;
  spec.hand.base.position = Eigen::Vector3d(0.31, -0.17, 0.42);
  spec.hand.base.rpy = Eigen::Vector3d(0.3, -0.2, 0.7);
  spec.obstacles.clear();
  World w(spec, h);
  const Eigen::Isometry3d X_WB = w.X_WB();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(h.dof_joint(0).lower, h.dof_joint(0).upper), v(-0.2, 0.2);
  std::vector<Eigen::Isometry3d> X_BL;
  Eigen::Matrix<double, 3, Eigen::Dynamic> J_B;
  double worst_pos = 0, worst_rot = 0, worst_jac = 0, worst_vel = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = Eigen::VectorXd::Constant(1, u(rng)), qd = Eigen::VectorXd::Constant(1, v(rng));
    w.set_joint_state(q, qd);  // the followers with their leader
    EXPECT_LT(coupling_error(w, h), 1e-15);
    h.forward_kinematics(q, X_BL);
    for (std::size_t l = 0; l < h.links().size(); ++l) {
      const Eigen::Isometry3d X_WL = X_WB * X_BL[l];
      const Eigen::Isometry3d X_bt = w.link_pose_W(static_cast<int>(l));
      worst_pos = std::max(worst_pos, (X_WL.translation() - X_bt.translation()).cwiseAbs().maxCoeff());
      worst_rot = std::max(worst_rot, (X_WL.linear().transpose() * X_bt.linear() - Eigen::Matrix3d::Identity())
                                          .cwiseAbs()
                                          .maxCoeff());
      if (l == 0) continue;
      const Eigen::Vector3d p_L(0.003, -0.002, -0.01);
      h.point_jacobian(X_BL, static_cast<int>(l), p_L, J_B);
      const Eigen::Matrix<double, 3, Eigen::Dynamic> J_W = X_WB.linear() * J_B;
      worst_jac = std::max(worst_jac, (J_W - w.link_point_jacobian_W(static_cast<int>(l), p_L)).cwiseAbs().maxCoeff());
      worst_vel = std::max(worst_vel, (J_W * qd - w.link_point_velocity_W(static_cast<int>(l), p_L)).cwiseAbs().maxCoeff());
    }
  }
  std::printf("pos %.3g rot %.3g jac %.3g vel %.3g\n", worst_pos, worst_rot, worst_jac, worst_vel);
  EXPECT_LT(worst_pos, 1e-9);
  EXPECT_LT(worst_rot, 1e-9);
  EXPECT_LT(worst_jac, 1e-9);
  EXPECT_LT(worst_vel, 1e-9);
}

// the joint controllers' inertia counts the followers: a torque on the leader of a hand
// at rest, without gravity, accelerates the coupled hand by M^-1 tau
TEST(SimMimic, JointInertiaIsTheCoupledHands) {
  auto s = testing::load_test_scene(gripper_scene());
  ASSERT_TRUE(s.ok());
  const HandModel& h = *s.hand;
  control::SceneSpec spec = s.spec;
  spec.physics.gravity.setZero();
  spec.obstacles.clear();
  World w(spec, h);
  double worst = 0.0;
  for (const double q0 : {0.0, 0.01, 0.03}) {
    const Eigen::VectorXd q = Eigen::VectorXd::Constant(1, q0);
    const Eigen::MatrixXd M = w.joint_inertia(q);
    w.set_joint_state(q, Eigen::VectorXd::Zero(1));
    const Eigen::VectorXd tau = Eigen::VectorXd::Constant(1, 2.0);
    w.bare_substep(tau);
    const double qd = w.bullet_hand().getJointVel(w.bullet_link(h.dof_joint(0).child_link));
    worst = std::max(worst, std::abs(M(0, 0) * qd / w.physics_dt_s() - tau[0]) / tau[0]);
  }
  // Bullet solves the couplings iteratively (to its residual threshold, hence a torque
  // well above it): agreement to the solver's convergence, while the leader's links alone
  // would be half the inertia
  std::printf("inertia: worst relative torque error %.3g\n", worst);
  EXPECT_LT(worst, 1e-4);
}

}  // namespace
}  // namespace dexphase::sim
