// Cost of one control tick of the phase/event core: a task with 2 parallel chains,
// 6 phases, 4 monitored events of 5 features each (3 sensor, 2 context), against a
// scripted hand. Baseline in the same run: the data manager's update alone (kinematics
// and features), so the ratio isolates the cost of events, phases and control laws.
//
//   build/bin/tick_bench --benchmark_min_time=0.5
#include <benchmark/benchmark.h>

#include <cmath>

#include "dexphase/control/core/executive.hpp"
#include "support/task_builder.hpp"

namespace dexphase::testing {
namespace {

TaskSpec bench_task() {
  TaskBuilder b;
  for (const std::string f : {"left", "right"}) {
    b.feature("force_" + f, "{type: force_magnitude, finger: " + f + "}");
    b.feature("fz_" + f, "{type: force_component, finger: " + f + ", axis: z}");
    b.feature("speed_" + f, "{type: tip_speed, finger: " + f + "}");
    b.feature("stress_" + f, "{type: stress_rate, finger: " + f + "}");
    b.feature("skin_" + f, "{type: skin_accel_peak, finger: " + f + "}");
    b.feature("cmd_" + f, "{type: commanded_tip_speed, finger: " + f + "}");
  }
  auto events_for = [&](const std::string& f) {
    // 3 sensor features + 2 context features each
    for (const std::string e : {"contact_", "slip_"}) {
      b.event(e + f, 0.5, 0.9, 0.05,
              {term("force_" + f, Cdf::ramp(0.5, 2.0)), term("skin_" + f, Cdf::sigmoid(10.0, 2.0), 2.0),
               term("stress_" + f, Cdf::ramp(1.0, 5.0))},
              {term("cmd_" + f, Cdf::ramp(-1.0, 0.0)), term("time_in_phase", Cdf::step(0.01))});
    }
  };
  events_for("left");
  events_for("right");
  b.manager("Top", {chain("main", "Acquire", {"Acquire"})});
  b.manager("Acquire", {chain("l", "ExtendL", {"ExtendL", "PushL"}), chain("r", "ExtendR", {"ExtendR", "PushR"})});
  for (const std::string s : {"L", "R"}) {
    const std::string f = s == "L" ? "left" : "right";
    auto& e = b.action("Extend" + s, {f});
    e.trajectory = plugin("{type: min_jerk, duration_s: 100, target: {" + f + "_j1: 0.5, " + f + "_j2: 0.2}}");
    e.exits = {exit_to("contact_" + f, to_phase("Push" + s)), exit_to("slip_" + f, to_phase("Push" + s))};
    b.action("Push" + s, {f}).outcome = "success";
  }
  return b.spec();
}

struct Rig {
  Rig() : spec(bench_task()), backend(two_finger_hand()), exec(spec, two_finger_hand(), backend.layout()) {
    backend.activate(nullptr);
    backend.set_force(0, [](double t) { return 0.2 + 0.05 * std::sin(40 * t); });
    backend.set_force(1, [](double t) { return 0.2 + 0.05 * std::cos(40 * t); });
    frame.resize(backend.layout());
    backend.read(frame);
    exec.tick(std::chrono::nanoseconds(0), frame);
  }
  TaskSpec spec;
  ScriptedHand backend;
  Executive exec;
  SensorFrame frame;
};

void BM_Tick(benchmark::State& state) {
  Rig rig;
  std::int64_t i = 1;
  for (auto _ : state) {
    rig.frame.tip_force(2, 0) = 0.2 + 1e-6 * static_cast<double>(i & 1023);
    benchmark::DoNotOptimize(rig.exec.tick(std::chrono::milliseconds(i++), rig.frame));
  }
  if (rig.exec.finished()) state.SkipWithError("the task ended during the benchmark");
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Tick);

// Baseline: kinematics and features only.
void BM_DataManagerUpdate(benchmark::State& state) {
  Rig rig;
  DataManager& dm = const_cast<DataManager&>(rig.exec.data());
  std::int64_t i = 1;
  for (auto _ : state) {
    rig.frame.tip_force(2, 0) = 0.2 + 1e-6 * static_cast<double>(i & 1023);
    dm.update(std::chrono::milliseconds(i++), rig.frame);
    benchmark::DoNotOptimize(dm.feature_values().data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_DataManagerUpdate);

}  // namespace
}  // namespace dexphase::testing

BENCHMARK_MAIN();
