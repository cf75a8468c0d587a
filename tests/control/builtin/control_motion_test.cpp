// Cartesian trajectories, force ramps, gain schedules, the approach_velocity alert, the
// halt_inside and force_ramp startups, and the context features of the Cartesian and
// object laws (docs/control-laws.md).
#include <gtest/gtest.h>

#include <cmath>

#include "dexphase/control/core/executive.hpp"
#include "support/law_rig.hpp"

namespace dexphase::testing {
namespace {

// the rig's setpoint at the measured state, trajectory started from it
struct TrajRig : LawRig {
  using LawRig::LawRig;
  std::unique_ptr<Trajectory> traj;
  Eigen::VectorXd x0;
  void start(const std::string& yaml) {
    hold_here();
    x0 = sp.x;
    traj = trajectory(yaml);
    if (!traj) throw std::runtime_error(diags.str());
    traj->start(dm, sp);
  }
  void at(double t) { traj->sample(t, sp); }
};

TEST(MinJerkTip, BoundaryConditionsAndExactEndpoints) {
  TrajRig rig(two_finger_hand(), {"left", "right"}, "{type: cartesian_impedance}");
  rig.start("{type: min_jerk_tip, duration_s: 0.5, target: {left: [-0.03, 0.0, -0.11]}}");
  const Eigen::Vector3d goal(-0.03, 0.0, -0.11);
  // start: the setpoint itself, at rest
  rig.at(0.0);
  EXPECT_EQ(rig.sp.x, rig.x0);
  EXPECT_EQ(rig.sp.xd.norm(), 0.0);
  EXPECT_EQ(rig.sp.xdd.norm(), 0.0);
  // just after the start and just before the end: velocity and acceleration vanish
  rig.at(1e-6);
  EXPECT_LT(rig.sp.xd.norm(), 1e-9);
  EXPECT_LT(rig.sp.xdd.norm(), 1e-3);
  rig.at(0.5 - 1e-6);
  EXPECT_LT(rig.sp.xd.norm(), 1e-9);
  EXPECT_LT(rig.sp.xdd.norm(), 1e-3);
  // midway: the peak speed 1.875 |d| / T, no acceleration
  rig.at(0.25);
  const Eigen::Vector3d d = goal - rig.x0.segment<3>(0);
  EXPECT_LT((Eigen::Vector3d(rig.sp.xd.segment<3>(0)) - 1.875 * d / 0.5).norm(), 1e-12);
  EXPECT_LT(rig.sp.xdd.norm(), 1e-12);
  EXPECT_FALSE(rig.traj->done(0.25));
  // the end: exactly the target; the finger not named holds
  for (double t : {0.5, 0.7}) {
    rig.at(t);
    EXPECT_EQ(Eigen::Vector3d(rig.sp.x.segment<3>(0)), goal);
    EXPECT_EQ(Eigen::Vector3d(rig.sp.x.segment<3>(3)), Eigen::Vector3d(rig.x0.segment<3>(3)));
    EXPECT_EQ(rig.sp.xd.norm(), 0.0);
    EXPECT_EQ(rig.sp.xdd.norm(), 0.0);
    EXPECT_TRUE(rig.traj->done(t));
  }
}

TEST(MinJerkTip, OffsetsPerFingerOrForAll) {
  TrajRig rig(two_finger_hand(), {"left", "right"}, "{type: cartesian_impedance}");
  rig.start("{type: min_jerk_tip, duration_s: 0.2, offset: {right: [0, 0, 0.01]}}");
  rig.at(0.2);
  EXPECT_EQ(Eigen::Vector3d(rig.sp.x.segment<3>(3)), Eigen::Vector3d(rig.x0.segment<3>(3)) + Eigen::Vector3d(0, 0, 0.01));
  EXPECT_EQ(Eigen::Vector3d(rig.sp.x.segment<3>(0)), Eigen::Vector3d(rig.x0.segment<3>(0)));
  rig.start("{type: min_jerk_tip, duration_s: 0.2, offset: [0.001, 0, -0.002]}");
  rig.at(0.3);
  for (int f = 0; f < 2; ++f)
    EXPECT_EQ(Eigen::Vector3d(rig.sp.x.segment<3>(3 * f)),
              Eigen::Vector3d(rig.x0.segment<3>(3 * f)) + Eigen::Vector3d(0.001, 0, -0.002));
}

TEST(ObjectMinJerk, MovesThePositionAndHoldsTheOrientation) {
  TrajRig rig(two_finger_hand(), {"left", "right"}, "{type: object_impedance}");
  ASSERT_EQ(rig.sp.x.size(), 6);
  rig.start("{type: object_min_jerk, duration_s: 0.4, offset: [0, 0, 0.02]}");
  rig.at(0.2);
  EXPECT_NEAR(rig.sp.x[2], rig.x0[2] + 0.01, 1e-15);
  EXPECT_EQ(Eigen::Vector3d(rig.sp.x.tail<3>()), Eigen::Vector3d(rig.x0.tail<3>()));
  rig.at(0.4);
  EXPECT_EQ(rig.sp.x[2], rig.x0[2] + 0.02);
  rig.start("{type: object_min_jerk, duration_s: 0.4, target: [0.001, 0.0, -0.1]}");
  rig.at(0.4);
  EXPECT_EQ(Eigen::Vector3d(rig.sp.x.head<3>()), Eigen::Vector3d(0.001, 0.0, -0.1));
}

TEST(ConstantVelocity, TipsAndObject) {
  TrajRig tips(two_finger_hand(), {"left", "right"}, "{type: cartesian_impedance}");
  tips.start("{type: constant_velocity_tip, velocity: {left: [0, 0, -0.01]}, duration_s: 0.2}");
  tips.at(0.1);
  EXPECT_NEAR(tips.sp.x[2], tips.x0[2] - 0.001, 1e-15);
  EXPECT_EQ(tips.sp.x[5], tips.x0[5]);
  EXPECT_EQ(tips.sp.xd[2], -0.01);
  tips.at(0.3);  // stopped where the duration ended
  EXPECT_NEAR(tips.sp.x[2], tips.x0[2] - 0.002, 1e-15);
  EXPECT_EQ(tips.sp.xd[2], 0.0);
  EXPECT_TRUE(tips.traj->done(0.2));
  TrajRig obj(two_finger_hand(), {"left", "right"}, "{type: object_impedance, orientation: false}");
  obj.start("{type: object_constant_velocity, velocity: [0, 0, 0.03]}");
  obj.at(1.0);
  EXPECT_NEAR(obj.sp.x[2], obj.x0[2] + 0.03, 1e-15);
  EXPECT_FALSE(obj.traj->done(100.0));
}

TEST(ForceRamp, TrajectoryRampsTheForceSetpointAndHoldsMotion) {
  TrajRig rig(two_finger_hand(), {"left"}, "{type: normal_force, force_n: 1}");
  rig.start("{type: force_ramp, to_n: 3, duration_s: 0.2}");  // from the setpoint's 1 N
  rig.at(0.0);
  EXPECT_EQ(rig.sp.f[0], 1.0);
  rig.at(0.1);
  EXPECT_DOUBLE_EQ(rig.sp.f[0], 2.0);
  rig.at(0.25);
  EXPECT_EQ(rig.sp.f[0], 3.0);
  EXPECT_EQ(rig.sp.x, rig.x0);
  EXPECT_EQ(rig.sp.xd.norm(), 0.0);
  rig.start("{type: force_ramp, from_n: 0, to_n: 3, duration_s: 0.2, profile: smooth}");
  rig.at(0.1);
  EXPECT_DOUBLE_EQ(rig.sp.f[0], 1.5);
  rig.at(0.05);
  EXPECT_NEAR(rig.sp.f[0], 3.0 * (10 * std::pow(0.25, 3) - 15 * std::pow(0.25, 4) + 6 * std::pow(0.25, 5)), 1e-15);
}

TEST(GainSchedule, ScalesTheNominalGainsAlongTheTrajectory) {
  TrajRig rig(two_finger_hand(), {"left"}, "{type: cartesian_impedance, stiffness: 200, damping: 4}");
  rig.start("{type: min_jerk_tip, duration_s: 0.5, offset: [0, 0, 0.01], "
            "gain_schedule: [{t: 0, scale: 0.2}, {t: 0.1, scale: 1.0, kd_scale: 0.5}]}");
  const std::pair<double, double> expect[] = {{0.2, 0.2}, {0.6, 0.35}, {1.0, 0.5}, {1.0, 0.5}};
  const double times[] = {0.0, 0.05, 0.1, 0.4};
  for (int i = 0; i < 4; ++i) {
    rig.at(times[i]);
    EXPECT_NEAR(rig.sp.kp[2], 200 * expect[i].first, 1e-12) << times[i];
    EXPECT_NEAR(rig.sp.kd[0], 4 * expect[i].second, 1e-12) << times[i];
  }
  // any law: a hold with a schedule, here on joint impedance
  TrajRig joint(two_finger_hand(), {"left"}, "{type: joint_impedance, kp: 2, kd: 0.05}");
  joint.start("{type: hold_with_gains, gain_schedule: [{t: 0, scale: 1}, {t: 1, scale: 0}], duration_s: 1}");
  joint.at(0.25);
  EXPECT_DOUBLE_EQ(joint.sp.kp[0], 1.5);
  EXPECT_EQ(joint.sp.x, joint.x0);
  EXPECT_TRUE(joint.traj->done(1.0));
}

// --- alert: approach_velocity ---

TEST(ApproachVelocity, KeepsPositionContinuousAndReachesTheSpeedAlongThePriorDirection) {
  LawRig rig(two_finger_hand(), {"left", "right"}, "{type: cartesian_impedance}");
  rig.hold_here();
  const Eigen::Vector3d v0(0.05, 0.0, -0.05);
  rig.sp.xd.segment<3>(0) = v0;  // the left tip was moving; the right one was not
  auto alert = rig.alert("{type: approach_velocity, speed_m_per_s: 0.01, blend_s: 0.02, direction: [0, 0, -1]}");
  ASSERT_TRUE(alert) << rig.diags.str();
  const Eigen::VectorXd x0 = rig.sp.x;
  alert->start(rig.dm, rig.sp);
  const double dt = rig.dm.dt_s();
  Eigen::VectorXd prev = x0;
  for (int k = 0; k < 60; ++k) {
    alert->update(rig.dm, k * dt, rig.sp);
    // never a step: at most the larger of the two speeds times one period
    EXPECT_LE((rig.sp.x - prev).segment<3>(0).norm(), v0.norm() * dt + 1e-15) << k;
    prev = rig.sp.x;
  }
  const Eigen::Vector3d v1 = 0.01 * v0.normalized();
  EXPECT_LT((Eigen::Vector3d(rig.sp.xd.segment<3>(0)) - v1).norm(), 1e-15);
  EXPECT_EQ(Eigen::Vector3d(rig.sp.xd.segment<3>(3)), Eigen::Vector3d(0, 0, -0.01));
  EXPECT_EQ(rig.sp.xdd.norm(), 0.0);
  // after the blend, the position grows at the constant speed: x(tau) = x0 + (v0 + v1) b / 2 + v1 (tau - b)
  const double tau = 59 * dt + dt;
  const Eigen::Vector3d expect = x0.segment<3>(0) + (v0 + v1) * 0.02 / 2.0 + v1 * (tau - 0.02);
  EXPECT_LT((Eigen::Vector3d(rig.sp.x.segment<3>(0)) - expect).norm(), 1e-15);
}

TEST(ApproachVelocity, WithoutBlendTheSpeedIsImmediate) {
  LawRig rig(two_finger_hand(), {"left", "right"}, "{type: object_impedance}");
  rig.hold_here();
  rig.sp.xd.head<3>() << 0.0, 0.0, -0.05;
  auto alert = rig.alert("{type: approach_velocity, speed_m_per_s: 0.005}");
  ASSERT_TRUE(alert) << rig.diags.str();
  const Eigen::VectorXd x0 = rig.sp.x;
  alert->start(rig.dm, rig.sp);
  alert->update(rig.dm, 0.0, rig.sp);
  EXPECT_EQ(Eigen::Vector3d(rig.sp.xd.head<3>()), Eigen::Vector3d(0, 0, -0.005));
  EXPECT_NEAR(rig.sp.x[2], x0[2] - 0.005 * rig.dm.dt_s(), 1e-18);
  EXPECT_EQ(Eigen::Vector3d(rig.sp.x.tail<3>()), Eigen::Vector3d(x0.tail<3>()));  // orientation holds
}

// the paper's Figure 2 in an executive: the alert slows the approach, the setpoint never steps
TEST(ApproachVelocity, AlertInAPhaseSlowsTheApproachWithoutAStep) {
  TaskBuilder b;
  b.feature("fl", "{type: force_magnitude, finger: left}");
  b.event("contact", 0.3, 0.9, 0.05, {term("fl", Cdf::ramp(0.0, 1.0))});
  b.manager("Top", {chain("main", "Extend", {"Extend", "Push"})});
  auto& e = b.action("Extend", {"left"}, "{type: cartesian_impedance}");
  e.trajectory = plugin("{type: constant_velocity_tip, velocity: [0.04, 0, 0]}");
  e.alerts = {{"contact", plugin("{type: approach_velocity, speed_m_per_s: 0.01}")}};
  e.exits = {exit_to("contact", to_phase("Push"))};
  auto& p = b.action("Push", {"left"}, "{type: cartesian_impedance}");
  p.startup = plugin("{type: halt_inside, duration_s: 0.05, force_n: 1}");
  p.trajectory = plugin("{type: hold}");
  p.outcome = "success";
  ScriptedHand hand(two_finger_hand());
  hand.activate(nullptr);
  hand.set_force(0, [](double t) { return t < 0.05 ? 0.0 : (t - 0.05) * 10.0; });  // 0.3 at 80 ms, 0.9 at 140 ms
  Executive exec(b.spec(), two_finger_hand(), hand.layout());
  SensorFrame frame;
  frame.resize(hand.layout());
  const auto* extend = dynamic_cast<const ActionPhase*>(exec.task().find_phase("Extend"));
  Eigen::VectorXd prev;
  bool alerted = false;
  for (int i = 0; i < 120; ++i) {
    hand.advance(i * 1e-3);
    hand.read(frame);
    exec.tick(std::chrono::milliseconds(i), frame);
    const Eigen::VectorXd x = extend->setpoint().x;
    if (i > 0) {
      EXPECT_LE((x - prev).norm(), 0.04 * 1e-3 + 1e-15) << "tick " << i;
    }
    alerted |= extend->alert_override();
    prev = x;
  }
  ASSERT_TRUE(alerted);
  EXPECT_TRUE(extend->active());
  EXPECT_NEAR(extend->setpoint().xd[0], 0.01, 1e-15);
}

// --- startup: halt_inside and force_ramp ---

TEST(HaltInside, MovesTheSetpointAlongTheNormalByForceOverStiffness) {
  LawRig rig(two_finger_hand(), {"left"}, "{type: cartesian_impedance, stiffness: 200}");
  rig.frame.tip_force.col(0) = Eigen::Vector3d(-1.0, 0, 0);  // the object pushes the tip back along -x
  rig.tick();
  rig.hold_here();
  const Eigen::Vector3d contact = rig.dm.tip_position_B(0);
  rig.sp.x.segment<3>(0) += Eigen::Vector3d(0.002, 0.0, 0.0);  // already a little inside
  const Eigen::VectorXd s0 = rig.sp.x;
  auto halt = rig.startup("{type: halt_inside, duration_s: 0.1, force_n: 2}");
  ASSERT_TRUE(halt) << rig.diags.str();
  EXPECT_EQ(halt->duration_s(), 0.1);
  halt->start(rig.dm, rig.sp);
  const Eigen::Vector3d goal = contact + Eigen::Vector3d(2.0 / 200.0, 0, 0);
  EXPECT_TRUE(halt->update(rig.dm, 0.0, rig.sp));
  EXPECT_EQ(rig.sp.x, s0);  // no step on entry
  EXPECT_TRUE(halt->update(rig.dm, 0.05, rig.sp));
  EXPECT_LT((Eigen::Vector3d(rig.sp.x) - (Eigen::Vector3d(s0) + 0.5 * (goal - Eigen::Vector3d(s0)))).norm(), 1e-15);
  EXPECT_FALSE(halt->update(rig.dm, 0.1, rig.sp));
  EXPECT_EQ(Eigen::Vector3d(rig.sp.x), goal);
  EXPECT_EQ(rig.sp.xd.norm(), 0.0);
  // the impedance force at the goal, with the tip at the contact, is force_n
  EXPECT_DOUBLE_EQ(rig.law->effort(rig.dm, rig.sp), 2.0);
}

TEST(HaltInside, GivenStiffnessAndMotionDirection) {
  LawRig rig(two_finger_hand(), {"right"}, "{type: cartesian_impedance, stiffness: 200}");
  rig.hold_here();
  rig.sp.xd.segment<3>(0) << -0.03, 0.0, 0.0;  // the tip was moving along -x; no force yet
  const Eigen::Vector3d contact = rig.dm.tip_position_B(1);
  auto halt = rig.startup("{type: halt_inside, duration_s: 0.1, force_n: 2, stiffness: 400}");
  ASSERT_TRUE(halt) << rig.diags.str();
  halt->start(rig.dm, rig.sp);
  halt->update(rig.dm, 0.2, rig.sp);
  EXPECT_EQ(Eigen::Vector3d(rig.sp.x), contact + Eigen::Vector3d(-2.0 / 400.0, 0, 0));
}

TEST(HaltInside, ObjectSetpointGoesOnDownIntoTheSurface) {
  LawRig rig(two_finger_hand(), {"left", "right"}, "{type: object_impedance, stiffness: [300, 300, 250]}");
  rig.hold_here();
  rig.sp.xd.head<3>() << 0.0, 0.0, -0.01;  // the approach velocity of the alert
  const Eigen::VectorXd x0 = rig.sp.x;
  auto halt = rig.startup("{type: halt_inside, duration_s: 0.2, force_n: 2}");
  ASSERT_TRUE(halt) << rig.diags.str();
  halt->start(rig.dm, rig.sp);
  EXPECT_FALSE(halt->update(rig.dm, 0.2, rig.sp));
  EXPECT_NEAR(rig.sp.x[2], x0[2] - 2.0 / 250.0, 1e-15);
  EXPECT_EQ(rig.sp.x[0], x0[0]);
  EXPECT_EQ(Eigen::Vector3d(rig.sp.x.tail<3>()), Eigen::Vector3d(x0.tail<3>()));
}

TEST(HaltInside, OnEntryTheMotionIsTheOneTheLastLawCommanded) {
  LawRig rig(two_finger_hand(), {"left", "right"}, "{type: object_impedance, stiffness: 200}");
  rig.hold_here();  // entering: the phase zeroes the setpoint velocity
  CommandContext& cc = rig.dm.command_context();
  cc.object_velocity_B = Eigen::Vector3d(0.0, 0.0, 0.005);
  cc.object_tick = rig.dm.tick_count() - 1;  // the phase before moved the object up
  const Eigen::VectorXd x0 = rig.sp.x;
  auto halt = rig.startup("{type: halt_inside, duration_s: 0.1, force_n: 1}");
  ASSERT_TRUE(halt) << rig.diags.str();
  halt->start(rig.dm, rig.sp);
  halt->update(rig.dm, 0.1, rig.sp);
  EXPECT_NEAR(rig.sp.x[2], x0[2] + 1.0 / 200.0, 1e-15);
  // with nothing commanded before, an object goes on down (gravity)
  cc.object_tick = CommandContext::kNever;
  rig.hold_here();
  halt->start(rig.dm, rig.sp);
  halt->update(rig.dm, 0.1, rig.sp);
  EXPECT_NEAR(rig.sp.x[2], x0[2] - 1.0 / 200.0, 1e-15);
}

TEST(ForceRampStartup, RampsThenEnds) {
  LawRig rig(two_finger_hand(), {"left"}, "{type: normal_force, force_n: 1}");
  rig.hold_here();
  auto ramp = rig.startup("{type: force_ramp, duration_s: 0.1, to_n: 2}");
  ASSERT_TRUE(ramp) << rig.diags.str();
  EXPECT_EQ(ramp->duration_s(), 0.1);
  ramp->start(rig.dm, rig.sp);
  EXPECT_TRUE(ramp->update(rig.dm, 0.05, rig.sp));
  EXPECT_DOUBLE_EQ(rig.sp.f[0], 1.5);
  EXPECT_FALSE(ramp->update(rig.dm, 0.1, rig.sp));
  EXPECT_EQ(rig.sp.f[0], 2.0);
}

// --- context features ---

TEST(ContactFeatures, ReadWhatTheObjectLawCommandedOnTheTickBefore) {
  TaskBuilder b;
  b.feature("speed", "{type: commanded_object_speed}");
  b.feature("accel", "{type: commanded_object_acceleration}");
  b.feature("ferr", "{type: force_error, finger: left}");
  b.feature("perr", "{type: position_error, finger: left}");
  b.feature("touch", "{type: in_contact, finger: left, threshold_n: 0.5}");
  b.feature("touch_r", "{type: in_contact, finger: right, threshold_n: 0.5}");
  b.manager("Top", {chain("main", "Lift", {"Lift"})});
  auto& lift = b.action("Lift", {"left", "right"}, "{type: object_impedance, squeeze_n: 1, squeeze_gain: 0.5}");
  lift.trajectory = plugin("{type: object_constant_velocity, velocity: [0, 0, 0.03]}");
  lift.outcome = "success";
  ScriptedHand hand(two_finger_hand());
  hand.activate(nullptr);
  hand.set_force(0, [](double) { return 0.8; });  // along the left tip's z: tangential to the squeeze
  Executive exec(b.spec(), two_finger_hand(), hand.layout());
  SensorFrame frame;
  frame.resize(hand.layout());
  const DataManager& dm = exec.data();
  auto value = [&](const char* name) { return dm.feature(dm.feature_index(name)); };
  const auto* phase = dynamic_cast<const ActionPhase*>(exec.task().find_phase("Lift"));
  Eigen::VectorXd last_x;
  for (int i = 0; i < 5; ++i) {
    hand.advance(i * 1e-3);
    hand.read(frame);
    exec.tick(std::chrono::milliseconds(i), frame);
    if (i == 0) {
      // nothing was commanded before the first tick
      EXPECT_EQ(value("speed"), 0.0);
      EXPECT_EQ(value("perr"), 0.0);
      EXPECT_DOUBLE_EQ(value("ferr"), 0.8);  // no desired force: the measured one
    } else {
      EXPECT_DOUBLE_EQ(value("speed"), 0.03);
      EXPECT_EQ(value("accel"), 0.0);
      const Eigen::Vector3d c = (dm.tip_position_B(0) + dm.tip_position_B(1)) / 2.0;
      EXPECT_NEAR(value("perr"), (Eigen::Vector3d(last_x.head<3>()) - c).norm(), 1e-15);
      // desired squeeze 1 + 0.5 (1 - 0) = 1.5 N; the measured force has no normal part
      EXPECT_NEAR(value("ferr"), 1.5, 1e-12);
    }
    EXPECT_EQ(value("touch"), 1.0);
    EXPECT_EQ(value("touch_r"), 0.0);
    last_x = phase->setpoint().x;
  }
}

}  // namespace
}  // namespace dexphase::testing
