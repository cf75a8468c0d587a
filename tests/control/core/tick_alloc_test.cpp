// The tick path allocates nothing after warm-up (ARCHITECTURE.md, "One control tick").
// 10,000 ticks of a task with parallel chains that keep shifting (commits, alerts,
// startups, trajectories, constraints, retry budgets) must make no heap allocation.
#include <gtest/gtest.h>

#include <cmath>

#include "dexphase/control/core/executive.hpp"
#include "support/alloc_counter.hpp"
#include "support/task_builder.hpp"

namespace dexphase::testing {
namespace {

// Two finger chains under Acquire, each looping Extend -> Push -> Extend on contact and
// release events (budgets large enough for the run), inside Top.
TaskSpec looping_task() {
  TaskBuilder b;
  b.feature("fl", "{type: force_magnitude, finger: left}");
  b.feature("fr", "{type: force_magnitude, finger: right}");
  b.feature("sl", "{type: tip_speed, finger: left}");
  b.feature("ql", "{type: joint_position, joint: left_j1}");
  b.event("contact_l", 0.4, 0.8, 0.1, {term("fl", Cdf::ramp(0.1, 1.0)), term("sl", Cdf::ramp(1.0, 0.0), 0.5)},
          {term("time_in_phase", Cdf::step(0.005))});
  b.event("contact_r", 0.4, 0.8, 0.1, {term("fr", Cdf::sigmoid(0.5, 0.05))});
  b.event("release_l", 0.4, 0.8, 0.1, {term("fl", Cdf::ramp(0.5, 0.0))}, {term("time_in_phase", Cdf::step(0.01))});
  b.event("release_r", 0.4, 0.8, 0.1, {term("fr", Cdf::trapezoid(-1.0, -0.5, 0.1, 0.3))});
  // the loops never end on their own: Acquire's outcomes (failure only) end the task
  b.manager("Top", {chain("main", "Acquire", {"Acquire"})});
  b.manager("Acquire", {chain("left", "ExtendL", {"ExtendL", "PushL"}), chain("right", "ExtendR", {"ExtendR", "PushR"})});
  for (const std::string side : {"L", "R"}) {
    const std::string finger = side == "L" ? "left" : "right";
    const std::string j1 = finger + "_j1";
    auto& e = b.action("Extend" + side, {finger});
    e.trajectory = plugin("{type: min_jerk, duration_s: 0.2, target: {" + j1 + ": 0.3}}");
    e.startup = plugin("{type: gain_ramp, duration_s: 0.01, from: 0.2}");
    e.alerts = {{"contact_" + std::string(side == "L" ? "l" : "r"), plugin("{type: slow_down, factor: 0.3}")}};
    ConstraintSpec c;
    c.name = "lim";
    c.impl = plugin("{type: joint_position, joint: " + j1 + "}");
    c.soft = 1.0;
    c.hard = 1.5;
    c.event = "lim";
    e.constraints = {c};
    e.exits = {exit_to(side == "L" ? "contact_l" : "contact_r", to_phase("Push" + side), 100000, to_outcome("failure")),
               exit_to("lim", to_outcome("failure"))};
    auto& p = b.action("Push" + side, {finger});
    p.startup = plugin("{type: hold, duration_s: 0.005}");
    p.trajectory = plugin("{type: constant_velocity, velocity: {" + j1 + ": 0.01}, duration_s: 0.5}");
    ConstraintSpec imp;
    imp.name = "imp";
    imp.impl = plugin("{type: impedance_force}");
    imp.soft = 10.0;
    p.constraints = {imp};
    p.exits = {exit_to(side == "L" ? "release_l" : "release_r", to_phase("Extend" + side))};
  }
  return b.spec();
}

TEST(TickPath, NoHeapAllocationOver10000TicksWithParallelChains) {
  if (!AllocCounter::available())
    GTEST_SKIP() << "allocation counting interposes malloc, which AddressSanitizer owns; "
                    "this test runs in the default and debug presets";
  TaskSpec spec = looping_task();
  const HandModel& hand = two_finger_hand();
  ScriptedHand backend(hand);
  backend.activate(nullptr);
  // forces that make and break contact every 40 / 55 ms, out of phase
  backend.set_force(0, [](double t) { return std::fmod(t, 0.040) < 0.020 ? 1.2 : 0.0; });
  backend.set_force(1, [](double t) { return std::fmod(t + 0.013, 0.055) < 0.030 ? 0.9 : 0.05; });
  Executive exec(spec, hand, backend.layout());
  SensorFrame frame;
  frame.resize(backend.layout());

  auto tick = [&](int i) {
    backend.advance(i * 1e-3);
    backend.read(frame);
    backend.write(exec.tick(std::chrono::milliseconds(i), frame));
  };
  // warm-up: the first tick enters the tree
  for (int i = 0; i < 10; ++i) tick(i);

  std::uint64_t allocations = 0;
  {
    CountAllocations counter;
    for (int i = 10; i < 10010; ++i) tick(i);
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0u);

  // the run exercised what it claims to: many commits, alerts and startups
  std::size_t commits = 0, alerts = 0, startups = 0;
  for (const Record& r : exec.recorder().records()) {
    commits += r.kind == RecordKind::kCommit;
    alerts += r.kind == RecordKind::kAlert;
    startups += r.kind == RecordKind::kStartupEnd;
  }
  EXPECT_EQ(exec.status(), Executive::Status::kRunning);
  EXPECT_GT(commits, 400u);
  EXPECT_GT(alerts, 400u);
  EXPECT_GT(startups, 400u);
}

TEST(TickPath, CounterSeesAllocations) {
  // the counter itself must be able to fail the test above
  if (!AllocCounter::available()) GTEST_SKIP() << "AddressSanitizer owns malloc";
  std::uint64_t n = 0;
  {
    CountAllocations counter;
    // the empty asm keeps the compiler from eliding the allocations
    auto escape = [](void* p) { asm volatile("" : : "g"(p) : "memory"); };
    Eigen::VectorXd v(100);
    escape(v.data());
    auto* p = new std::vector<int>(64);
    escape(p->data());
    delete p;
    n = counter.count();
  }
  EXPECT_GE(n, 2u);
}

}  // namespace
}  // namespace dexphase::testing
