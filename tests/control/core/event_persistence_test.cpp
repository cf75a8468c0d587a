// An event's persistence (the confidence held at or above commitment for a number of
// ticks before the exit fires) and alert cancellation (`cancel: resume`: the alert's
// action gives the setpoint back to the trajectory when the confidence falls back), driven
// by a scripted hand as in executive_test.cpp; and their load-time errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "dexphase/control/core/executive.hpp"
#include "dexphase/control/spec/scene_loader.hpp"
#include "support/alloc_counter.hpp"
#include "support/executive_harness.hpp"
#include "support/task_builder.hpp"

namespace dexphase::testing {
namespace {

using std::chrono::nanoseconds;


// Top -> A -(a)-> Done; a's confidence is the left tip force through ramp(0, 1).
TaskBuilder one_event_task(double persistence_s, double prep = 0.5, double commit = 0.9) {
  TaskBuilder b;
  b.feature("fl", "{type: force_magnitude, finger: left}");
  b.event("a", prep, commit, 0.1, {term("fl", Cdf::ramp(0.0, 1.0))});
  b.spec().events.back().persistence_s = persistence_s;
  b.manager("Top", {chain("main", "A", {"A", "Done"})});
  b.action("A", {"left"}).exits = {exit_to("a", to_phase("Done"))};
  b.action("Done", {"left"}).outcome = "success";
  return b;
}

// The tick of the (only) commit, -1 when none.
int commit_tick(Harness& h, int ticks) {
  h.run_to(ticks);
  const auto commits = h.of_kind(RecordKind::kCommit);
  if (commits.size() != 1u) return -1;
  return static_cast<int>(commits[0].t.count() / 1'000'000);
}

TEST(Event, PersistenceRoundsUpToWholeTicks) {
  EXPECT_EQ(Event::persistence_ticks_of(0.0, 1000.0), 0);
  EXPECT_EQ(Event::persistence_ticks_of(0.003, 1000.0), 3);  // 3.0000000000000004: still 3
  EXPECT_EQ(Event::persistence_ticks_of(0.0035, 1000.0), 4);
  EXPECT_EQ(Event::persistence_ticks_of(0.0004, 1000.0), 1);
  EXPECT_EQ(Event::persistence_ticks_of(0.02, 500.0), 10);
  EXPECT_EQ(Event::persistence_ticks_of(0.1, 30.0), 3);
  EXPECT_THROW(Event("e", 0.5, 0.9, 0.05, {}, {}, -1), std::invalid_argument);
}

TEST(Executive, PersistenceDelaysTheCommitByExactlyItsTicks) {
  // a reaches 0.9 first at tick 101 (t = 0.1005 s on the ramp) and stays over it
  auto ramp = [](double t) { return t < 0.0105 ? 0.0 : (t - 0.0105) * 10.0; };
  const std::vector<std::pair<double, int>> cases = {
      {0.0, 101}, {0.020, 121}, {0.003, 104}, {0.0035, 105}, {0.0004, 102}};
  for (const auto& [persistence, tick] : cases) {
    TaskBuilder b = one_event_task(persistence);
    Harness h(b.spec());
    h.backend.set_force(0, ramp);
    EXPECT_EQ(commit_tick(h, 400), tick) << "persistence_s " << persistence;
    // the record is the tick it fires, with that tick's confidence
    const auto commits = h.of_kind(RecordKind::kCommit);
    ASSERT_EQ(commits.size(), 1u);
    EXPECT_NEAR(commits[0].confidence, std::min(1.0, (tick * kDt - 0.0105) * 10.0), 1e-9);
  }
}

TEST(Executive, PersistenceCountRestartsAfterADip) {
  // confidence 1 from tick 10, 0.5 (below commitment) at tick 20 only, then 1 again
  auto dip = [](double t) {
    if (t < 0.0095) return 0.0;
    if (t >= 0.0195 && t < 0.0205) return 0.5;
    return 1.0;
  };
  {
    TaskBuilder b = one_event_task(0.015);
    Harness h(b.spec());
    h.backend.set_force(0, dip);
    // 15 ticks after the second crossing (tick 21), not after the first (tick 10 -> 25)
    EXPECT_EQ(commit_tick(h, 200), 36);
  }
  {
    // without the dip: 15 ticks after tick 10
    TaskBuilder b = one_event_task(0.015);
    Harness h(b.spec());
    h.backend.set_force(0, [](double t) { return t < 0.0095 ? 0.0 : 1.0; });
    EXPECT_EQ(commit_tick(h, 200), 25);
  }
  {
    // no persistence: the first tick at or above commits, the dip is never seen
    TaskBuilder b = one_event_task(0.0);
    Harness h(b.spec());
    h.backend.set_force(0, dip);
    EXPECT_EQ(commit_tick(h, 200), 10);
  }
}

TEST(Executive, PersistenceBeatsNoOtherExitToTheCommit) {
  // two exits over commitment in the same ticks: b (no persistence) commits at once, though
  // a is higher, since a's persistence is not met yet
  TaskBuilder b;
  b.feature("fl", "{type: force_magnitude, finger: left}");
  b.feature("fr", "{type: force_magnitude, finger: right}");
  b.event("a", 0.5, 0.9, 0.1, {term("fl", Cdf::ramp(0.0, 1.0))});
  b.spec().events.back().persistence_s = 0.010;
  b.event("b", 0.5, 0.9, 0.1, {term("fr", Cdf::ramp(0.0, 1.0))});
  b.manager("Top", {chain("main", "A", {"A", "B", "C"})});
  b.action("A", {"left"}).exits = {exit_to("a", to_phase("B")), exit_to("b", to_phase("C"))};
  b.action("B", {"left"}).outcome = "success";
  b.action("C", {"left"}).outcome = "success";
  Harness h(b.spec());
  h.backend.set_force(0, [](double t) { return t >= 0.0495 ? 1.0 : 0.0; });
  h.backend.set_force(1, [](double t) { return t >= 0.0495 ? 0.95 : 0.0; });
  h.run_to(200);
  const auto commits = h.of_kind(RecordKind::kCommit);
  ASSERT_EQ(commits.size(), 1u);
  EXPECT_EQ(h.exec.task().event_name(commits[0].event), "b");
  EXPECT_EQ(commits[0].t, at(50));
}

// A: constant velocity 0.1 rad/s on left_j1; alert on a slows it to a fifth.
TaskBuilder slowing_task(const std::string& alert) {
  TaskBuilder b = one_event_task(0.0, 0.5, 0.95);
  auto& A = b.phase("A");
  A.trajectory = plugin("{type: constant_velocity, velocity: {left_j1: 0.1}}");
  A.alerts = {{"a", plugin(alert, "task.phases.A.alerts.a")}};
  return b;
}

// confidence 0.6 (alert) over [0.05, 0.1) s, 0.3 (below 0.5 - 0.1) over [0.1, 0.15), then
// 0.6 again
double alert_script(double t) {
  if (t < 0.0495) return 0.0;
  if (t < 0.0995) return 0.6;
  if (t < 0.1495) return 0.3;
  return 0.6;
}

struct Trace {
  std::vector<double> q, qd;  // left_j1's command, per tick
  std::vector<Record> alerts, cancels;
  std::vector<std::string> cancelled;  // the cancels' events
};

Trace run_slowing(const std::string& alert) {
  TaskBuilder b = slowing_task(alert);
  Harness h(b.spec());
  h.backend.set_force(0, alert_script);
  const int j = two_finger_hand().dof_index("left_j1");
  Trace r;
  for (int i = 0; i < 200; ++i) {
    const HandCommand& c = h.step();
    r.q.push_back(c.q_des[j]);
    r.qd.push_back(c.qd_des[j]);
  }
  r.alerts = h.of_kind(RecordKind::kAlert);
  r.cancels = h.of_kind(RecordKind::kAlertCancel);
  for (const Record& c : r.cancels) r.cancelled.push_back(h.exec.task().event_name(c.event));
  return r;
}

TEST(Executive, CancelledAlertResumesTheTrajectoryAndMayFireAgain) {
  const Trace r = run_slowing("{type: slow_down, factor: 0.2, cancel: resume}");
  const double v = 0.1 * kDt;  // the trajectory's step per tick
  EXPECT_NEAR(r.q[49] - r.q[48], v, 1e-12);  // before the alert: the trajectory
  // the alert (tick 50) slows the setpoint to a fifth
  ASSERT_EQ(r.alerts.size(), 2u);
  EXPECT_EQ(r.alerts[0].t, at(50));
  EXPECT_NEAR(r.q[50] - r.q[49], 0.2 * v, 1e-12);
  EXPECT_NEAR(r.qd[99], 0.02, 1e-12);
  // cancelled at tick 100 (0.3 < 0.5 - 0.1): the trajectory's velocity again, from where
  // the setpoint was (no step)
  ASSERT_EQ(r.cancels.size(), 1u);
  EXPECT_EQ(r.cancels[0].t, at(100));
  EXPECT_EQ(r.cancelled, (std::vector<std::string>{"a"}));
  EXPECT_NEAR(r.cancels[0].confidence, 0.3, 1e-12);
  EXPECT_NEAR(r.q[100] - r.q[99], v, 1e-12);
  EXPECT_NEAR(r.qd[100], 0.1, 1e-12);
  EXPECT_NEAR(r.q[149] - r.q[148], v, 1e-12);
  // where it is: 49 ticks at v, 50 at v / 5, 50 at v
  EXPECT_NEAR(r.q[149] - r.q[0], 99 * v + 50 * 0.2 * v, 1e-12);
  // the alert fires again on the new crossing (tick 150): a fifth of the trajectory's speed
  EXPECT_EQ(r.alerts[1].t, at(150));
  EXPECT_NEAR(r.q[150] - r.q[149], 0.2 * v, 1e-12);
  EXPECT_NEAR(r.qd[160], 0.02, 1e-12);
}

TEST(Executive, AlertWithoutCancelKeepsItsActionWhenTheConfidenceFalls) {
  for (const char* alert : {"{type: slow_down, factor: 0.2}", "{type: slow_down, factor: 0.2, cancel: none}"}) {
    const Trace r = run_slowing(alert);
    const double v = 0.1 * kDt;
    EXPECT_TRUE(r.cancels.empty()) << alert;
    EXPECT_NEAR(r.q[100] - r.q[99], 0.2 * v, 1e-12) << alert;  // still slowed
    // re-armed all the same: the second alert slows the slowed setpoint again
    ASSERT_EQ(r.alerts.size(), 2u) << alert;
    EXPECT_NEAR(r.qd[160], 0.004, 1e-12) << alert;
  }
}

TEST(Executive, CancelledStopResumesFromWhereTheSetpointStopped) {
  const Trace r = run_slowing("{type: stop, cancel: resume}");
  const double v = 0.1 * kDt;
  EXPECT_NEAR(r.q[99], r.q[49], 1e-15);  // stopped over the alert
  EXPECT_NEAR(r.q[100] - r.q[99], v, 1e-12);
  EXPECT_NEAR(r.q[149] - r.q[0], 99 * v, 1e-12);
}

TEST(TickPath, PersistenceAndCancelAllocateNothing) {
  if (!AllocCounter::available())
    GTEST_SKIP() << "allocation counting interposes malloc, which AddressSanitizer owns; "
                    "this test runs in the default and debug presets";
  TaskBuilder b = slowing_task("{type: slow_down, factor: 0.2, cancel: resume}");
  b.spec().events.back().persistence_s = 0.5;
  Harness h(b.spec());
  // alert, cancel and a dip under commitment every 50 ms; over commitment too briefly to
  // commit
  h.backend.set_force(0, [](double t) {
    const double u = std::fmod(t, 0.050);
    return u < 0.0095 ? 0.0 : u < 0.0195 ? 0.6 : u < 0.0295 ? 0.3 : u < 0.0395 ? 0.99 : 0.6;
  });
  h.run_to(10);
  std::uint64_t allocations = 0;
  {
    CountAllocations counter;
    h.run_to(2010);
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_FALSE(h.exec.finished());
  EXPECT_GT(h.of_kind(RecordKind::kAlertCancel).size(), 30u);
  EXPECT_GT(h.of_kind(RecordKind::kAlert).size(), 30u);
}

// --- load-time errors ---

const std::string kScene = R"(hand: {urdf: ../hands/two_finger.urdf}
task:
  features:
    - {name: fl, type: force_magnitude, finger: left}
  events:
    - name: a
      persistence_s: PERSIST
      sensor:
        - {feature: fl, cdf: {type: ramp, from: 0, to: 1}}
  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: A, phases: [A, Done]}
    - name: A
      fingers: [left]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      TRAJECTORY
      timeout_s: 1
      alerts: {ALERTED: {type: slow_down, factor: 0.2, cancel: CANCEL}}
      exits: {a: Done, timeout: Done}
    - name: Done
      outcome: success
)";

std::string scene(const std::string& persist, const std::string& cancel, bool trajectory = true,
                  const std::string& alerted = "a") {
  std::string s = kScene;
  auto put = [&](const std::string& key, const std::string& value) { s.replace(s.find(key), key.size(), value); };
  put("PERSIST", persist);
  put("CANCEL", cancel);
  put("ALERTED", alerted);
  put("TRAJECTORY", trajectory ? "trajectory: {type: constant_velocity, velocity: {left_j1: 0.1}}" : "description: x");
  return s;
}

std::vector<std::string> errors_of(const std::string& text) {
  const std::string examples = std::string(DEXPHASE_SCENES_DIR) + "/examples";
  LoadOptions o;
  const LoadedScene s = load_scene_string(text, "test.yaml", examples, o);
  std::vector<std::string> out;
  for (const auto& item : s.diagnostics.items())
    if (item.severity == Severity::kError) out.push_back(item.str());
  return out;
}

TEST(SceneEvents, PersistenceAndCancelLoad) {
  EXPECT_TRUE(errors_of(scene("0.02", "resume")).empty());
  EXPECT_TRUE(errors_of(scene("0", "none")).empty());
}

TEST(SceneEvents, NegativePersistenceIsAnError) {
  EXPECT_EQ(errors_of(scene("-0.01", "none")),
            (std::vector<std::string>{"test.yaml:7:22: error: task.events.a.persistence_s: expected a number in "
                                      "[0, 86400], got -0.01"}));
}

TEST(SceneEvents, ATaskBuiltInCodeIsCheckedToo) {
  // the checker, not only the reader, refuses a negative persistence and a cancel with
  // nothing to resume
  TaskBuilder negative = one_event_task(-0.5);
  try {
    Harness h(negative.spec());
    ADD_FAILURE() << "a negative persistence compiled";
  } catch (const LoadError& e) {
    EXPECT_NE(std::string(e.what()).find("task.events.a.persistence_s: expected a persistence in [0, 86400] s, got "
                                         "-0.5"),
              std::string::npos)
        << e.what();
  }
  TaskBuilder no_trajectory = one_event_task(0.0);
  no_trajectory.phase("A").alerts = {{"a", plugin("{type: stop, cancel: resume}", "task.phases.A.alerts.a")}};
  try {
    Harness h(no_trajectory.spec());
    ADD_FAILURE() << "cancel: resume compiled without a trajectory";
  } catch (const LoadError& e) {
    EXPECT_NE(std::string(e.what()).find("task.phases.A.alerts.a.cancel: `cancel: resume` gives the setpoint back"),
              std::string::npos)
        << e.what();
  }
}

TEST(SceneEvents, CancelErrors) {
  // an unknown behaviour
  EXPECT_EQ(errors_of(scene("0", "undo")),
            (std::vector<std::string>{"test.yaml:20:58: error: task.phases.A.alerts.a.cancel: expected one of none, "
                                      "resume, got \"undo\""}));
  // nothing to resume
  EXPECT_EQ(errors_of(scene("0", "resume", false)),
            (std::vector<std::string>{"test.yaml:20:58: error: task.phases.A.alerts.a.cancel: `cancel: resume` gives "
                                      "the setpoint back to the phase's trajectory, and phase `A` has none (add a "
                                      "`trajectory` or drop `cancel`)"}));
  // a built-in event raises no alert to cancel
  const auto builtin = errors_of(scene("0", "resume", true, "timeout"));
  ASSERT_EQ(builtin.size(), 1u);
  EXPECT_NE(builtin[0].find("test.yaml:20:64: error: task.phases.A.alerts.timeout.cancel: `cancel: resume` on the alert of `timeout`, which "
                            "is not a declared event"),
            std::string::npos)
      << builtin[0];
}

}  // namespace
}  // namespace dexphase::testing
