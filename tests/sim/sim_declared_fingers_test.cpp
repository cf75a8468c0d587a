// The simulator with fingers a scene declares: the tip force sensor reads a pad declared
// on a link fixed to the fingertip (one rigid body with it), the skin axis is the declared
// pad normal, the tips start at the loader's clamped joint positions; and SimLab's
// Allegro hand (masses assumed from its collision boxes) held under gravity stays finite
// and within its limits.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "dexphase/sim/world.hpp"
#include "support/shared_hands.hpp"
#include "support/sim_scene.hpp"

namespace dexphase::sim {
namespace {

using testing::kIdleTask;
using testing::load_test_scene;

// the two-finger hand with a massless, shapeless `left_pad` link fixed 5 cm below the
// left tip link (at its sphere centre), written to a temporary file
std::string padded_hand_file() {
  std::ifstream in(std::string(DEXPHASE_SCENES_DIR) + "/hands/two_finger.urdf");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const std::size_t end = text.rfind("</robot>");
  text.insert(end, R"(  <link name="left_pad"/>
  <joint name="left_pad_fixed" type="fixed">
    <parent link="left_tip"/><child link="left_pad"/><origin xyz="0 0 -0.05"/>
  </joint>
)");
  const std::string path = (std::filesystem::temp_directory_path() / "dexphase_padded_two_finger.urdf").string();
  std::ofstream(path) << text;
  return path;
}

// hold every joint at its starting position, gravity compensated, and push the chosen
// tips with a force in B
control::HandCommand hold_and_push(const World& w, const Eigen::VectorXd& q_hold, const std::vector<Eigen::Vector3d>& push_B) {
  const control::HandModel& hand = w.hand();
  std::vector<Eigen::Isometry3d> X_BL;
  Eigen::VectorXd tau_g;
  Eigen::Matrix<double, 3, Eigen::Dynamic> J;
  hand.forward_kinematics(w.ground_truth().q, X_BL);
  hand.gravity_torques(X_BL, w.X_WB().linear().transpose() * w.scene().physics.gravity, tau_g);
  control::HandCommand cmd;
  cmd.resize(hand.dof());
  cmd.tau_ff = tau_g;
  cmd.q_des = q_hold;
  cmd.kd.setConstant(0.02);
  for (std::size_t f = 0; f < hand.fingers().size(); ++f) {
    const control::Finger& fg = hand.fingers()[f];
    if (f >= push_B.size() || push_B[f].isZero()) {
      for (int d : fg.dofs) cmd.kp[d] = 2.0;
      continue;
    }
    hand.point_jacobian(X_BL, fg.tip_link, fg.p_tip_L, J);
    cmd.tau_ff += J.transpose() * push_B[f];
  }
  return cmd;
}

TEST(SimDeclaredFingers, TheTipSensorReadsAPadOnALinkFixedToTheTip) {
  auto s = load_test_scene("hand:\n  urdf: " + padded_hand_file() + R"(
  base: {position: [0, 0, 0.3]}
  fingers:
    - {name: left, tip_link: left_pad, tip_point: [0, 0, 0], pad_normal: [0, 0, -2]}
    - {name: right, tip_link: right_tip}
  initial_q: {left_j1: 0.0, left_j2: 0.1, right_j1: 0.0, right_j2: 0.1}
obstacles:
  - name: block
    shape: {type: box, size: [0.04, 0.04, 0.04]}
    pose: {position: [0, 0, 0.176]}
sensors: {tip_force: {bandwidth_hz: 200, noise: 0}}
)" + kIdleTask);
  ASSERT_TRUE(s.hand);
  World w(s.spec, *s.hand);
  // the declared pad normal is the skin's axis; the undeclared one faces the other finger
  EXPECT_EQ(w.skin_axis_L(0), Eigen::Vector3d(0, 0, -1));
  EXPECT_NEAR((w.skin_axis_L(1) - Eigen::Vector3d(-1, 0, 0)).norm(), 0.0, 1e-12);
  const Eigen::VectorXd q_hold = w.ground_truth().q;
  for (int i = 0; i < 1000; ++i) w.step(hold_and_push(w, q_hold, {Eigen::Vector3d(2, 0, 0), Eigen::Vector3d(-2, 0, 0)}));
  const int pad = s.hand->fingers()[0].tip_link;
  const Eigen::Vector3d f_W = w.link_pose_W(pad).linear() * w.frame().tip_force.col(0);
  std::printf("left pad sensed [%.5f %.5f %.5f] N\n", f_W.x(), f_W.y(), f_W.z());
  // the block touches left_tip's sphere; left_pad is one body with it, so the pad feels it
  EXPECT_LT((f_W - Eigen::Vector3d(-2.0, 0, 0)).norm(), 0.04);
  EXPECT_TRUE(w.ground_truth().tips[0].touching);
  EXPECT_NEAR(w.ground_truth().tips[0].normal_force_n, 2.0, 0.04);
}

TEST(SimDeclaredFingers, AllegroHeldUnderGravityStaysFiniteAndWithinItsLimits) {
  DEXPHASE_REQUIRE_SHARED_HANDS();
  auto s = load_test_scene("hand:\n  urdf: " + test::shared_hand("allegro_simlab/allegro_hand_description_right.urdf") +
                           R"(
  base: {position: [0, 0, 0.3], rpy: [3.14159, 0, 0]}
  fingers:
    - {name: left, tip_link: link_3.0_tip}
    - {name: middle, tip_link: link_7.0_tip}
    - {name: ring, tip_link: link_11.0_tip}
    - {name: right, tip_link: link_15.0_tip}
physics: {gravity: [0, 0, -9.81]}
)" + kIdleTask);
  ASSERT_TRUE(s.hand);
  World w(s.spec, *s.hand);
  const control::HandModel& hand = *s.hand;
  // the thumb's first joint cannot start at 0: the loader started it at its lower limit
  EXPECT_NEAR(w.ground_truth().q[hand.dof_index("joint_12.0")], 0.263, 1e-9);
  const Eigen::VectorXd q_hold = w.ground_truth().q;
  for (int i = 0; i < 500; ++i) {
    w.step(hold_and_push(w, q_hold, {}));
    const Eigen::VectorXd& q = w.ground_truth().q;
    ASSERT_TRUE(q.allFinite() && w.ground_truth().qd.allFinite()) << "tick " << i;
    for (int d = 0; d < hand.dof(); ++d) {
      const control::Joint& j = hand.dof_joint(d);
      ASSERT_GE(q[d], j.lower - 0.02) << j.name << " tick " << i;
      ASSERT_LE(q[d], j.upper + 0.02) << j.name << " tick " << i;
    }
  }
  EXPECT_NEAR(w.time_s(), 0.5, 1e-9);
}

}  // namespace
}  // namespace dexphase::sim
