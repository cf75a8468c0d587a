// One benchmark iteration = one control tick of a Simulation (the closed loop: controller,
// sensors, world) and then the same world stepped bare, the tick's physics substeps
// without the controller, so that the ratio of the two compares costs measured in the
// same run on the same contacts. The benchmark's manual time is the closed loop's.
#pragma once

#include <benchmark/benchmark.h>

#include <chrono>

#include "dexphase/sim/simulation.hpp"

namespace dexphase::bench {

struct ClosedVsBare {
  double closed_s = 0.0, bare_s = 0.0;  // summed over the iterations
};

// Runs the benchmark loop on `sim`; sets closed_us, bare_us and ratio (closed / bare).
inline ClosedVsBare time_closed_vs_bare(benchmark::State& state, sim::Simulation& sim) {
  sim::World& world = sim.world();
  const int n = world.substeps_per_tick();
  using clock = std::chrono::steady_clock;
  ClosedVsBare t;
  for (auto _ : state) {
    const auto t0 = clock::now();
    sim.step();
    const auto t1 = clock::now();
    for (int s = 0; s < n; ++s) world.bare_substep();
    const auto t2 = clock::now();
    const double closed = std::chrono::duration<double>(t1 - t0).count();
    t.closed_s += closed;
    t.bare_s += std::chrono::duration<double>(t2 - t1).count();
    state.SetIterationTime(closed);
  }
  if (sim.finished()) state.SkipWithError("the task ended during the benchmark");
  const double iters = static_cast<double>(state.iterations());
  state.counters["closed_us"] = 1e6 * t.closed_s / iters;
  state.counters["bare_us"] = 1e6 * t.bare_s / iters;
  state.counters["ratio"] = t.closed_s / t.bare_s;
  return t;
}

}  // namespace dexphase::bench
