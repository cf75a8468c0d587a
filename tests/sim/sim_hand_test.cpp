// sim::SimHand: the HandBackend seam over a World. Lifecycle (commands refused while
// inactive, relaxed hand), frames read once, commands stored for the next step.
#include <gtest/gtest.h>

#include <string>

#include "dexphase/sim/sim_hand.hpp"
#include "support/sim_scene.hpp"

namespace dexphase::sim {
namespace {

using control::HandState;
using testing::kIdleTask;
using testing::load_test_scene;

control::LoadedScene two_finger_scene() {
  return load_test_scene(R"(
hand:
  urdf: hands/two_finger.urdf
  base: {position: [0, 0, 0.3]}
sensors: {skin_accel: {rate_hz: 8000}}
physics: {rate_hz: 4000}
)" + std::string(kIdleTask));
}

control::HandCommand push_command(int dof) {
  control::HandCommand c;
  c.resize(dof);
  c.tau_ff.setConstant(0.05);
  c.kp.setConstant(1.0);
  c.q_des.setConstant(0.2);
  c.kd.setConstant(0.02);
  return c;
}

TEST(SimHand, LayoutComesFromTheModelAndTheRates) {
  auto s = two_finger_scene();
  World w(s.spec, *s.hand);
  SimHand hand(w);
  const control::SensorLayout l = hand.layout();
  EXPECT_EQ(l.dof, 4);
  EXPECT_EQ(l.fingers, 2);
  EXPECT_EQ(l.skin_samples_per_tick, 8);
}

TEST(SimHand, InactiveHandRefusesCommandsAndHoldsNothing) {
  auto s = two_finger_scene();
  World w(s.spec, *s.hand);
  SimHand hand(w);
  EXPECT_EQ(hand.state(), HandState::kInactive);
  EXPECT_FALSE(hand.write(push_command(4)));
  // the command the world applies is relaxed: zero torque, zero gains
  EXPECT_EQ(hand.command().tau_ff.norm(), 0.0);
  EXPECT_EQ(hand.command().kp.norm(), 0.0);
  EXPECT_EQ(hand.command().kd.norm(), 0.0);
  for (int i = 0; i < 20; ++i) w.step(hand.command());
  EXPECT_EQ(w.ground_truth().tau.norm(), 0.0);
  // sensors flow while inactive
  control::SensorFrame f;
  f.resize(hand.layout());
  EXPECT_TRUE(hand.read(f));
  EXPECT_EQ(f.stamp, std::chrono::milliseconds(20));
}

TEST(SimHand, ActiveHandStoresCommandsForTheNextStep) {
  auto s = two_finger_scene();
  World w(s.spec, *s.hand);
  SimHand hand(w);
  std::string why;
  ASSERT_TRUE(hand.activate(&why));
  EXPECT_EQ(hand.state(), HandState::kActive);
  EXPECT_EQ(hand.command().kp.norm(), 0.0);  // relaxed until the first write
  control::HandCommand c = push_command(4);
  c.sequence = 7;
  ASSERT_TRUE(hand.write(c));
  EXPECT_EQ(hand.command().sequence, 7u);
  EXPECT_EQ(hand.command().q_des, c.q_des);
  w.step(hand.command());
  EXPECT_GT(w.ground_truth().tau.cwiseAbs().minCoeff(), 0.0);
  // a command of the wrong size is refused and changes nothing
  control::HandCommand wrong;
  wrong.resize(3);
  EXPECT_FALSE(hand.write(wrong));
  EXPECT_EQ(hand.command().sequence, 7u);
  // deactivating relaxes the hand and refuses further commands
  hand.deactivate();
  EXPECT_EQ(hand.state(), HandState::kInactive);
  EXPECT_EQ(hand.command().kp.norm(), 0.0);
  EXPECT_EQ(hand.command().tau_ff.norm(), 0.0);
  EXPECT_FALSE(hand.write(c));
  w.step(hand.command());
  EXPECT_EQ(w.ground_truth().tau.norm(), 0.0);
}

TEST(SimHand, CommandDelayAppliesEachCommandThatManyWritesLater) {
  auto s = two_finger_scene();
  s.spec.physics.command_delay_periods = 2;
  World w(s.spec, *s.hand);
  SimHand hand(w);
  EXPECT_EQ(hand.command_delay_periods(), 2);
  std::string why;
  ASSERT_TRUE(hand.activate(&why));
  control::HandCommand c = push_command(4);
  auto write = [&](std::uint64_t seq) {
    c.sequence = seq;
    c.q_des.setConstant(0.01 * static_cast<double>(seq));
    return hand.write(c);
  };
  // the first two writes: the hand keeps the relaxed command
  ASSERT_TRUE(write(1));
  EXPECT_EQ(hand.command().kp.norm(), 0.0);
  ASSERT_TRUE(write(2));
  EXPECT_EQ(hand.command().kp.norm(), 0.0);
  EXPECT_EQ(hand.command().sequence, 0u);
  // from the third on, the one written two writes before, whole
  ASSERT_TRUE(write(3));
  EXPECT_EQ(hand.command().sequence, 1u);
  EXPECT_DOUBLE_EQ(hand.command().q_des[0], 0.01);
  EXPECT_EQ(hand.command().kp, c.kp);
  // a refused command does not enter the queue
  control::HandCommand wrong;
  wrong.resize(3);
  EXPECT_FALSE(hand.write(wrong));
  ASSERT_TRUE(write(4));
  EXPECT_EQ(hand.command().sequence, 2u);
  ASSERT_TRUE(write(5));
  EXPECT_EQ(hand.command().sequence, 3u);
  EXPECT_DOUBLE_EQ(hand.command().q_des[3], 0.03);
  // deactivation drops what is pending: a new activation starts relaxed again
  hand.deactivate();
  ASSERT_TRUE(hand.activate(&why));
  ASSERT_TRUE(write(6));
  ASSERT_TRUE(write(7));
  EXPECT_EQ(hand.command().kp.norm(), 0.0);
  ASSERT_TRUE(write(8));
  EXPECT_EQ(hand.command().sequence, 6u);
}

TEST(SimHand, EachFrameIsReadOnce) {
  auto s = two_finger_scene();
  World w(s.spec, *s.hand);
  SimHand hand(w);
  control::SensorFrame f;
  f.resize(hand.layout());
  ASSERT_TRUE(hand.read(f));  // the frame sampled at t = 0
  EXPECT_EQ(f.sequence, 1u);
  EXPECT_EQ(f.stamp.count(), 0);
  EXPECT_FALSE(hand.read(f));
  w.step(hand.command());
  w.step(hand.command());
  ASSERT_TRUE(hand.read(f));
  EXPECT_EQ(f.sequence, 3u);
  EXPECT_EQ(f.stamp, std::chrono::milliseconds(2));
  EXPECT_EQ(f.q, w.frame().q);
  EXPECT_EQ(f.skin_accel.cols(), 8);
  EXPECT_FALSE(hand.read(f));
}

}  // namespace
}  // namespace dexphase::sim
