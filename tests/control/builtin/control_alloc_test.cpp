// The Cartesian, force and object laws, their trajectories, actions and features
// allocate nothing on the tick path: 10,000 ticks of a chain that keeps cycling through a
// fingertip approach (alert: approach_velocity), a normal-force squeeze (startup:
// force_ramp), an object lift (gain schedule, alert) and an object placement (startup:
// halt_inside) make no heap allocation. This source holds the binary's allocation counter.
#include <gtest/gtest.h>

#include <cmath>

#include "dexphase/control/core/executive.hpp"
#include "support/alloc_counter.hpp"
#include "support/task_builder.hpp"

namespace dexphase::testing {
namespace {

TaskSpec cycling_task() {
  TaskBuilder b;
  b.feature("fl", "{type: force_magnitude, finger: left}");
  b.feature("speed", "{type: commanded_object_speed}");
  b.feature("accel", "{type: commanded_object_acceleration}");
  b.feature("ferr", "{type: force_error, finger: left}");
  b.feature("perr", "{type: position_error, finger: right}");
  b.feature("touch", "{type: in_contact, finger: left, threshold_n: 0.2}");
  // the left force ramps 0 -> 2 N every 40 ms: `hi` alerts at 0.6 N and commits at 1.6 N,
  // `lo` commits when the ramp starts again
  b.event("hi", 0.3, 0.8, 0.05,
          {term("fl", Cdf::ramp(0.0, 2.0), 0.98), term("ferr", Cdf::ramp(0.0, 100.0), 0.01),
           term("touch", Cdf::ramp(0.0, 1.0), 0.01)},
          {term("time_in_phase", Cdf::step(0.002))});
  b.event("lo", 0.3, 0.8, 0.05, {term("fl", Cdf::ramp(0.3, 0.0), 0.99), term("perr", Cdf::ramp(100.0, 0.0), 0.01)},
          {term("time_in_phase", Cdf::step(0.002)), term("speed", Cdf::ramp(-1.0, -0.5))});
  b.manager("Top", {chain("main", "Approach", {"Approach", "Squeeze", "Lift", "Place"})});
  const std::vector<std::string> both = {"left", "right"};
  auto& approach = b.action("Approach", both, "{type: cartesian_impedance, stiffness: [200, 200, 300]}");
  approach.trajectory = plugin("{type: min_jerk_tip, duration_s: 0.03, offset: {left: [0.005, 0, 0], right: [-0.005, 0, 0]}, "
                               "gain_schedule: [{t: 0, scale: 0.5}, {t: 0.01, scale: 1}]}");
  approach.alerts = {{"hi", plugin("{type: approach_velocity, speed_m_per_s: 0.01, blend_s: 0.005}")}};
  approach.exits = {exit_to("hi", to_phase("Squeeze"), 100000, to_outcome("failure"))};
  auto& squeeze = b.action("Squeeze", both, "{type: normal_force, toward: centroid, force_n: 1, ki: 5}");
  squeeze.startup = plugin("{type: force_ramp, duration_s: 0.005, from_n: 0, to_n: 1}");
  squeeze.trajectory = plugin("{type: force_ramp, duration_s: 0.02, to_n: [1.5, 1.2], profile: smooth}");
  squeeze.exits = {exit_to("lo", to_phase("Lift"))};
  auto& lift = b.action("Lift", both, "{type: object_impedance, mass: 0.05}");
  lift.trajectory = plugin("{type: object_min_jerk, duration_s: 0.03, offset: [0, 0, 0.01], "
                           "gain_schedule: [{t: 0, scale: 0.3, kd_scale: 0.5}, {t: 0.02, scale: 1}]}");
  lift.alerts = {{"hi", plugin("{type: approach_velocity, speed_m_per_s: 0.005}")}};
  ConstraintSpec imp;
  imp.name = "imp";
  imp.impl = plugin("{type: impedance_force}");
  imp.soft = 20.0;
  lift.constraints = {imp};
  lift.exits = {exit_to("hi", to_phase("Place"))};
  auto& place = b.action("Place", both, "{type: object_impedance, stiffness: [300, 300, 200], orientation: false}");
  place.startup = plugin("{type: halt_inside, duration_s: 0.004, force_n: 2}");
  place.trajectory = plugin("{type: hold_with_gains, gain_schedule: [{t: 0, scale: 1}, {t: 0.01, scale: 0.5}]}");
  place.exits = {exit_to("lo", to_phase("Approach"))};
  return b.spec();
}

TEST(CartesianTickPath, NoHeapAllocationOver10000TicksOfTipAndObjectPhases) {
  if (!AllocCounter::available())
    GTEST_SKIP() << "allocation counting interposes malloc, which AddressSanitizer owns";
  TaskSpec spec = cycling_task();
  const HandModel& hand = two_finger_hand();
  ScriptedHand backend(hand);
  backend.activate(nullptr);
  backend.set_force(0, [](double t) { return std::fmod(t, 0.040) / 0.040 * 2.0; });
  backend.set_force(1, [](double t) { return 0.5 + 0.3 * std::sin(60.0 * t); });
  Executive exec(spec, hand, backend.layout());
  SensorFrame frame;
  frame.resize(backend.layout());
  auto tick = [&](int i) {
    backend.advance(i * 1e-3);
    backend.read(frame);
    backend.write(exec.tick(std::chrono::milliseconds(i), frame));
  };
  for (int i = 0; i < 10; ++i) tick(i);
  std::uint64_t allocations = 0;
  {
    CountAllocations counter;
    for (int i = 10; i < 10010; ++i) tick(i);
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(exec.fault(), "");

  // the run went round the chain many times, through every phase, alerts and startups
  std::size_t commits = 0, alerts = 0, startups = 0;
  std::vector<int> entered(exec.task().phases().size(), 0);
  for (const Record& r : exec.recorder().records()) {
    commits += r.kind == RecordKind::kCommit;
    alerts += r.kind == RecordKind::kAlert;
    startups += r.kind == RecordKind::kStartupEnd;
    if (r.kind == RecordKind::kCommit && r.phase_to >= 0) ++entered[static_cast<std::size_t>(r.phase_to)];
  }
  EXPECT_EQ(exec.status(), Executive::Status::kRunning);
  EXPECT_GT(commits, 400u);
  EXPECT_GT(alerts, 200u);
  EXPECT_GT(startups, 200u);
  for (const char* name : {"Approach", "Squeeze", "Lift", "Place"})
    EXPECT_GT(entered[static_cast<std::size_t>(exec.task().find_phase(name)->index())], 100) << name;
}

TEST(CartesianTickPath, CounterSeesAllocationsInThisBinary) {
  // the counter above must be able to fail its test
  if (!AllocCounter::available()) GTEST_SKIP() << "AddressSanitizer owns malloc";
  std::uint64_t n = 0;
  {
    CountAllocations counter;
    auto escape = [](void* p) { asm volatile("" : : "g"(p) : "memory"); };
    Eigen::VectorXd v(64);
    escape(v.data());
    n = counter.count();
  }
  EXPECT_GE(n, 1u);
}

}  // namespace
}  // namespace dexphase::testing
