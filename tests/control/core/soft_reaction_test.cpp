// Soft-constraint reactions (the paper's Figure 3) in every part of an action phase: the
// trajectory, an alert action and the startup action; `back_off` at a rate in physical
// units, the same at every control rate; its load-time errors. Driven by a scripted hand
// as in executive_test.cpp: the joints stay at 0, so the measured state the back-off
// moves toward is q = 0.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "dexphase/control/spec/scene_loader.hpp"
#include "support/executive_harness.hpp"
#include "support/task_builder.hpp"

namespace dexphase::testing {
namespace {

// a constraint of phase A on a feature's value: violated above `soft`
ConstraintSpec feature_limit(const std::string& feature, double soft, const std::string& reaction,
                             std::optional<double> speed = std::nullopt,
                             std::optional<double> force_rate = std::nullopt) {
  ConstraintSpec c;
  c.name = "lim";
  c.impl = plugin("{type: feature, feature: " + feature + "}", "task.phases.A.constraints.lim");
  c.soft = soft;
  c.reaction = reaction;
  c.back_off_speed = speed;
  c.back_off_force_rate = force_rate;
  c.path = "task.phases.A.constraints.lim";
  return c;
}

// A: left_j1 at 1 rad/s (joint impedance, kp 2); `fr` (the right tip's force) is the
// constraint's quantity; `a` (the left tip's force) an event whose alert may slow A.
TaskBuilder moving_task(const ConstraintSpec& limit, double rate_hz = 1000.0) {
  TaskBuilder b;
  b.spec().control_rate_hz = rate_hz;
  b.feature("fl", "{type: force_magnitude, finger: left}");
  b.feature("fr", "{type: force_magnitude, finger: right}");
  b.event("a", 0.5, 0.95, 0.1, {term("fl", Cdf::ramp(0.0, 1.0))});
  b.manager("Top", {chain("main", "A", {"A", "Done"})});
  auto& A = b.action("A", {"left"});
  A.trajectory = plugin("{type: constant_velocity, velocity: {left_j1: 1.0}}");
  A.exits = {exit_to("a", to_phase("Done"))};
  A.constraints = {limit};
  b.action("Done", {"left"}).outcome = "success";
  return b;
}

// left_j1's commanded position at each tick of period dt (s) up to t_end; the right
// tip's force is 1 N (the constraint violated) over [on, off) s
std::vector<double> run(TaskBuilder& b, double dt, double t_end, double on, double off,
                        double (*left_force)(double) = [](double) { return 0.0; }) {
  Harness h(b.spec());
  h.backend.set_force(1, [on, off](double t) { return t >= on - 1e-9 && t < off - 1e-9 ? 1.0 : 0.0; });
  h.backend.set_force(0, left_force);
  const int j = two_finger_hand().dof_index("left_j1");
  std::vector<double> q;
  for (int i = 0; i * dt <= t_end + 1e-9; ++i) {
    const double t = i * dt;
    h.backend.advance(t);
    h.backend.read(h.frame);
    h.backend.write(h.exec.tick(std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(t * 1e9))), h.frame));
    q.push_back(h.backend.last_command().q_des[j]);
  }
  return q;
}

TEST(SoftReaction, BackOffMovesTowardTheMeasuredStateAtItsSpeedAtEveryControlRate) {
  // violated over [0.1, 0.2) s: the trajectory's clock stops for 0.1 s and the setpoint
  // backs off toward q = 0 at 0.2 rad/s (0.02 rad); then the trajectory goes on from there
  for (const double rate : {1000.0, 500.0, 250.0}) {
    const double dt = 1.0 / rate;
    TaskBuilder b = moving_task(feature_limit("fr", 0.5, "back_off", 0.2), rate);
    const std::vector<double> q = run(b, dt, 0.3, 0.1, 0.2);
    auto at_t = [&](double t) { return q[static_cast<std::size_t>(std::llround(t / dt))]; };
    // before: the trajectory, one period ahead of the tick's time at most
    EXPECT_NEAR(at_t(0.09), 0.09, dt + 1e-9) << rate;
    const double before = at_t(0.1 - dt);
    // backing off: 0.2 rad/s x dt per tick, toward 0
    EXPECT_NEAR(at_t(0.15) - at_t(0.15 - dt), -0.2 * dt, 1e-12) << rate;
    EXPECT_NEAR(at_t(0.2 - dt), before - 0.2 * 0.1, 1e-9) << rate;
    // after: the trajectory's velocity again, from where the back-off left it (no step)
    EXPECT_NEAR(at_t(0.25) - at_t(0.25 - dt), 1.0 * dt, 1e-12) << rate;
    EXPECT_NEAR(at_t(0.3), 0.3 - 0.1 - 0.02, 2 * dt) << rate;
  }
}

TEST(SoftReaction, BackOffForceRateIsTheImpedanceForceFallingPerSecond) {
  // 0.4 N m/s at kp 2 N m/rad: 0.2 rad/s, as the speed above
  TaskBuilder by_speed = moving_task(feature_limit("fr", 0.5, "back_off", 0.2));
  TaskBuilder by_rate = moving_task(feature_limit("fr", 0.5, "back_off", std::nullopt, 0.4));
  const std::vector<double> a = run(by_speed, 1e-3, 0.3, 0.1, 0.2);
  const std::vector<double> b = run(by_rate, 1e-3, 0.3, 0.1, 0.2);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-12) << "tick " << i;
  // the default (10 N m/s: 5 rad/s) reaches the measured state q = 0 within 0.1 s and stays
  TaskBuilder by_default = moving_task(feature_limit("fr", 0.5, "back_off"));
  const std::vector<double> d = run(by_default, 1e-3, 0.3, 0.1, 0.2);
  EXPECT_NEAR(d[150], 0.0, 1e-12);
  EXPECT_NEAR(d[199], 0.0, 1e-12);
  EXPECT_NEAR(d[300], 0.1 - 1e-3 - 0.1 + 0.1 + 1e-3, 2e-3);  // 0.1 s of trajectory after 0.2 s
}

TEST(SoftReaction, HoldAndNoneInTheTrajectory) {
  TaskBuilder hold = moving_task(feature_limit("fr", 0.5, "hold"));
  TaskBuilder none = moving_task(feature_limit("fr", 0.5, "none"));
  const std::vector<double> h = run(hold, 1e-3, 0.3, 0.1, 0.2);
  const std::vector<double> n = run(none, 1e-3, 0.3, 0.1, 0.2);
  EXPECT_NEAR(h[150], h[99], 1e-15);  // frozen
  EXPECT_NEAR(h[300], 0.3 - 0.1, 2e-3);
  EXPECT_NEAR(n[150], 0.15, 2e-3);  // unaffected
}

double alert_at_50ms(double t) { return t >= 0.0495 ? 0.6 : 0.0; }

TEST(SoftReaction, ActsWhileAnAlertDrivesTheSetpoint) {
  // the alert (tick 50) slows the motion to half; violated over [0.1, 0.15): the alert's
  // setpoint stops and backs off, then the alert goes on
  TaskBuilder b = moving_task(feature_limit("fr", 0.5, "back_off", 0.2));
  b.phase("A").alerts = {{"a", plugin("{type: slow_down, factor: 0.5}", "task.phases.A.alerts.a")}};
  const std::vector<double> q = run(b, 1e-3, 0.3, 0.1, 0.15, alert_at_50ms);
  EXPECT_NEAR(q[60] - q[59], 0.5e-3, 1e-12);   // slowed
  EXPECT_NEAR(q[120] - q[119], -0.2e-3, 1e-12);  // backing off
  EXPECT_NEAR(q[149], q[99] - 0.2 * 0.05, 1e-9);
  EXPECT_NEAR(q[160] - q[159], 0.5e-3, 1e-12);  // the alert again, from there
  // hold: the alert's setpoint stops
  TaskBuilder held = moving_task(feature_limit("fr", 0.5, "hold"));
  held.phase("A").alerts = {{"a", plugin("{type: slow_down, factor: 0.5}", "task.phases.A.alerts.a")}};
  const std::vector<double> hq = run(held, 1e-3, 0.3, 0.1, 0.15, alert_at_50ms);
  EXPECT_NEAR(hq[149], hq[99], 1e-15);
  EXPECT_NEAR(hq[160] - hq[159], 0.5e-3, 1e-12);
}

// A moves left_j1's setpoint to 0.1 rad (0.1 s) and hands over to B, whose startup ramps
// the gains from 0 to nominal in 0.2 s: the impedance force 2 x 0.1 rad grows to 0.2 N m.
// B's soft limit on it is 0.1 N m.
TaskBuilder startup_task(const std::string& reaction) {
  TaskBuilder b;
  b.manager("Top", {chain("main", "A", {"A", "B"})});
  auto& A = b.action("A", {"left"});
  A.trajectory = plugin("{type: constant_velocity, velocity: {left_j1: 1.0}, duration_s: 0.1}");
  A.exits = {exit_to("trajectory_done", to_phase("B"))};
  auto& B = b.action("B", {"left"});
  B.startup = plugin("{type: gain_ramp, duration_s: 0.2, from: 0.0}");
  B.trajectory = plugin("{type: hold}");
  B.timeout_s = 10.0;  // the task runs on over the test's 0.6 s
  B.exits = {exit_to("timeout", to_outcome("success"))};
  ConstraintSpec c;
  c.name = "lim";
  c.impl = plugin("{type: impedance_force}", "task.phases.B.constraints.lim");
  c.soft = 0.1;
  c.reaction = reaction;
  c.path = "task.phases.B.constraints.lim";
  B.constraints = {c};
  return b;
}

struct StartupTrace {
  double max_effort = 0.0;  // B's impedance force, largest
  double end_effort = 0.0;
  int startup_end_tick = -1;
};

StartupTrace run_startup(const std::string& reaction) {
  TaskBuilder b = startup_task(reaction);
  Harness h(b.spec());
  const int j1 = two_finger_hand().dof_index("left_j1");
  const int j2 = two_finger_hand().dof_index("left_j2");
  StartupTrace r;
  for (int i = 0; i < 600; ++i) {
    const HandCommand& c = h.step();
    if (h.exec.active_summary().find("Top/B") == std::string::npos) continue;
    const double effort = std::hypot(c.kp[j1] * c.q_des[j1], c.kp[j2] * c.q_des[j2]);
    r.max_effort = std::max(r.max_effort, effort);
    r.end_effort = effort;
  }
  const auto ends = h.of_kind(RecordKind::kStartupEnd);
  if (!ends.empty()) r.startup_end_tick = static_cast<int>(ends.back().t.count() / 1'000'000);
  return r;
}

TEST(SoftReaction, ActsWhileTheStartupDrivesTheSetpoint) {
  const StartupTrace none = run_startup("none");
  EXPECT_NEAR(none.max_effort, 0.2, 2e-3);
  const StartupTrace back_off = run_startup("back_off");
  // at the limit: at most one tick's ramp over it (0.1 / 0.2 s x 1 ms of the gain's 2)
  EXPECT_LT(back_off.max_effort, 0.1 + 2e-3);
  // the default rate (10 N m/s) takes up to 0.01 N m off in a tick: just under the limit
  EXPECT_GT(back_off.end_effort, 0.085);
  // the ramp's clock stopped on the violated ticks: the startup ends later
  ASSERT_EQ(none.startup_end_tick, 301);  // entered at tick 101, 0.2 s
  EXPECT_GT(back_off.startup_end_tick, none.startup_end_tick);
  const StartupTrace hold = run_startup("hold");
  EXPECT_LT(hold.max_effort, 0.1 + 2e-3);
  EXPECT_EQ(hold.startup_end_tick, -1);  // frozen at the limit for good
}

// --- load-time errors ---

std::string errors_of(const std::string& constraint) {
  const std::string yaml = R"(hand: {urdf: hands/two_finger.urdf}
task:
  root: Top
  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: A, phases: [A]}
    - name: A
      fingers: [left]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory: {type: hold}
      outcome: success
      constraints:
        - )" + constraint + "\n";
  const control::LoadedScene s = control::load_scene_string(yaml, "test.yaml", DEXPHASE_SCENES_DIR, {});
  return s.diagnostics.str();
}

TEST(SoftReaction, RatesAreCheckedAtLoad) {
  EXPECT_EQ(errors_of("{name: c, type: impedance_force, soft: 1.0, back_off_speed: 0.01}"), "");
  EXPECT_EQ(errors_of("{name: c, type: impedance_force, soft: 1.0, reaction: back_off, back_off_force_rate: 4}"), "");
  EXPECT_NE(errors_of("{name: c, type: impedance_force, soft: 1.0, back_off_speed: 0}")
                .find("test.yaml:15:71: error: task.phases.A.constraints.c.back_off_speed: expected a number > 0, got 0"),
            std::string::npos)
      << errors_of("{name: c, type: impedance_force, soft: 1.0, back_off_speed: 0}");
  EXPECT_NE(errors_of("{name: c, type: impedance_force, soft: 1.0, reaction: hold, back_off_speed: 0.01}")
                .find("task.phases.A.constraints.c.back_off_speed: `back_off_speed` is the rate of `reaction: "
                      "back_off`, but the reaction is `hold`"),
            std::string::npos)
      << errors_of("{name: c, type: impedance_force, soft: 1.0, reaction: hold, back_off_speed: 0.01}");
  EXPECT_NE(errors_of("{name: c, type: impedance_force, soft: 1.0, back_off_speed: 0.01, back_off_force_rate: 4}")
                .find("give one back-off rate"),
            std::string::npos);
}

}  // namespace
}  // namespace dexphase::testing
