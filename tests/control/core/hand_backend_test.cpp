// The seam's plain structs: sizing, relaxing a command, state names.
#include "dexphase/control/core/hand_backend.hpp"

#include <gtest/gtest.h>

#include <string>

namespace dexphase::control {
namespace {

TEST(SensorFrame, ResizeSizesAndZeroesEverything) {
  SensorFrame f;
  f.sequence = 7;
  f.stamp = std::chrono::nanoseconds(5);
  f.q = Eigen::VectorXd::Ones(2);
  f.resize({4, 2, 3});
  EXPECT_EQ(f.sequence, 0u);
  EXPECT_EQ(f.stamp.count(), 0);
  EXPECT_EQ(f.q, Eigen::VectorXd::Zero(4));
  EXPECT_EQ(f.qd, Eigen::VectorXd::Zero(4));
  EXPECT_EQ(f.tau, Eigen::VectorXd::Zero(4));
  EXPECT_EQ(f.tip_force.cols(), 2);
  EXPECT_EQ(f.tip_force.norm(), 0.0);
  EXPECT_EQ(f.skin_accel.rows(), 2);
  EXPECT_EQ(f.skin_accel.cols(), 3);
  EXPECT_EQ(f.skin_accel.norm(), 0.0);
  EXPECT_EQ(f.stress_rate, Eigen::VectorXd::Zero(2));
}

TEST(HandCommand, ResizeThenRelaxKeepsTargets) {
  HandCommand c;
  c.resize(3);
  EXPECT_EQ(c.tau_ff, Eigen::VectorXd::Zero(3));
  EXPECT_EQ(c.q_des.size(), 3);
  EXPECT_EQ(c.qd_des.size(), 3);
  EXPECT_EQ(c.kp.size(), 3);
  EXPECT_EQ(c.kd.size(), 3);
  c.tau_ff.setConstant(1.0);
  c.kp.setConstant(2.0);
  c.kd.setConstant(3.0);
  c.q_des.setConstant(0.5);
  c.relax();
  EXPECT_EQ(c.tau_ff, Eigen::VectorXd::Zero(3));
  EXPECT_EQ(c.kp, Eigen::VectorXd::Zero(3));
  EXPECT_EQ(c.kd, Eigen::VectorXd::Zero(3));
  EXPECT_EQ(c.q_des, Eigen::VectorXd::Constant(3, 0.5));
}

TEST(HandState, Names) {
  EXPECT_EQ(std::string(to_string(HandState::kInactive)), "inactive");
  EXPECT_EQ(std::string(to_string(HandState::kActive)), "active");
  EXPECT_EQ(std::string(to_string(HandState::kStopping)), "stopping");
  EXPECT_EQ(std::string(to_string(HandState::kFault)), "fault");
}

}  // namespace
}  // namespace dexphase::control
