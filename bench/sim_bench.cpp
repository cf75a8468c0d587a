// Cost of one control period of the simulated closed loop against a bare Bullet step
// loop of the same world, in the same run, for the 2-, 3- and 4-finger hands grasping a
// 40 mm cube on a table, with 0 and 20 static obstacles near the hand.
//
// Each iteration times, on one and the same World:
//   closed: Simulation::step(): SimHand read, Executive tick (data manager, events,
//           phases, laws, recorder), SimHand write, World::step (N physics substeps, each
//           with the joint controllers, kinematic obstacles, disturbances, contact
//           processing and sensor models; then the sensor sample)
//   bare:   N x World::bare_substep(): stepSimulation alone, holding the last torques
// The run first closes the grasp (1.2 s of simulated time), so both loops see the same
// contacts. Counters: closed_us and bare_us per control period, ratio = closed / bare
// (goal: <= 1.3), rtf = real-time factor of the closed loop (simulated / wall time).
//
//   build/bin/sim_bench --benchmark_min_time=2
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <sstream>
#include <string>

#include "dexphase/control/spec/scene_loader.hpp"
#include "closed_vs_bare.hpp"
#include "dexphase/sim/simulation.hpp"

namespace dexphase::sim {
namespace {

using bench::ClosedVsBare;
using bench::time_closed_vs_bare;

struct HandSetup {
  const char* urdf;
  double base_z;  // the cube (centre at z = 0.02) sits where the hand's README grasps it
  std::vector<std::pair<std::string, std::vector<double>>> fingers;  // finger, close target per joint
};

HandSetup hand_setup(int fingers) {
  if (fingers == 2) return {"two_finger.urdf", 0.14, {{"left", {0.1, 0.2}}, {"right", {0.1, 0.2}}}};
  if (fingers == 3)
    return {"three_finger.urdf", 0.12, {{"f1", {0.0, 0.1, 0.25}}, {"f2", {0.0, 0.1, 0.25}}, {"f3", {0.0, 0.1, 0.25}}}};
  return {"four_finger.urdf",
          0.12,
          {{"middle", {0.0, 0.1, 0.25}}, {"index", {0.0, 0.1, 0.25}}, {"thumb", {0.0, 0.1, 0.25}}, {"ring", {0.0, 0.1, 0.25}}}};
}

std::string bench_scene(int fingers, int obstacles) {
  const HandSetup h = hand_setup(fingers);
  const control::HandModel model = control::HandModel::from_urdf_file(std::string(DEXPHASE_SCENES_DIR) + "/hands/" + h.urdf);
  std::ostringstream y;
  y << "name: bench\nduration_s: 86400\n";
  y << "hand:\n  urdf: hands/" << h.urdf << "\n  base: {position: [0, 0, " << h.base_z << "]}\n";
  y << "  fingertip: {contact: {stiffness: 3000, damping: 1}}\n";
  y << "objects:\n  - {name: object, shape: {type: box, size: [0.04, 0.04, 0.04]}, mass: 0.075, pose: {position: [0, 0, 0.02]}, friction: 0.8}\n";
  y << "table: {height: 0, size: [0.6, 0.6, 0.05]}\n";
  if (obstacles > 0) {
    // a ring of small posts around the fingers, clear of their sweep
    y << "obstacles:\n";
    for (int i = 0; i < obstacles; ++i) {
      const double a = 2.0 * std::numbers::pi * (i + 0.5) / obstacles;
      const double r = 0.085 + 0.01 * (i % 2);
      const double z = 0.03 + 0.02 * (i % 3);
      y << "  - {name: post" << i << ", shape: {type: box, size: [0.01, 0.01, 0.02]}, pose: {position: [" << r * std::cos(a)
        << ", " << r * std::sin(a) << ", " << z << "]}}\n";
    }
  }
  y << "sensors: {encoder: {noise: 1e-5}, joint_torque: {noise: 0.001}, tip_force: {noise: 0.005}, "
       "skin_accel: {rate_hz: 4000, noise: 0.05}, stress_rate: {noise: 0.5}}\n";
  y << "physics: {rate_hz: 4000, solver_iterations: 50, seed: 1}\n";
  // the task: close every finger to its target, then hold (for ever)
  std::ostringstream target, names;
  for (std::size_t f = 0; f < h.fingers.size(); ++f) {
    names << (f ? ", " : "") << h.fingers[f].first;
    const control::Finger& fg = model.fingers()[static_cast<std::size_t>(model.finger_index(h.fingers[f].first))];
    for (std::size_t k = 0; k < fg.dofs.size(); ++k)
      target << (target.tellp() > 0 ? ", " : "") << model.dof_names()[static_cast<std::size_t>(fg.dofs[k])] << ": "
             << h.fingers[f].second[k];
  }
  y << "task:\n  root: Top\n  control_rate_hz: 1000\n  features:\n";
  for (const auto& f : h.fingers) y << "    - {name: force_" << f.first << ", type: force_magnitude, finger: " << f.first << "}\n";
  y << "  events:\n    - name: crushed\n      sensor:\n";
  for (const auto& f : h.fingers)
    y << "        - {feature: force_" << f.first << ", cdf: {type: ramp, from: 50, to: 60}}\n";
  y << "  phases:\n";
  y << "    - {name: Top, type: manager, chains: [{name: main, entry: Close, phases: [Close, Hold]}]}\n";
  y << "    - name: Close\n      fingers: [" << names.str() << "]\n      law: {type: joint_impedance, kp: 2.0, kd: 0.05}\n";
  y << "      trajectory: {type: min_jerk, duration_s: 0.5, target: {" << target.str() << "}}\n";
  y << "      exits: {trajectory_done: Hold}\n";
  y << "    - name: Hold\n      fingers: [" << names.str() << "]\n      law: {type: joint_impedance, kp: 2.0, kd: 0.05}\n";
  y << "      trajectory: {type: hold}\n      exits: {crushed: {outcome: failure}}\n";
  return y.str();
}

void BM_ClosedLoopVsBareBullet(benchmark::State& state) {
  const int fingers = static_cast<int>(state.range(0));
  const int obstacles = static_cast<int>(state.range(1));
  const control::LoadedScene scene =
      control::load_scene_string(bench_scene(fingers, obstacles), "bench.yaml", DEXPHASE_SCENES_DIR);
  if (!scene.ok()) {
    state.SkipWithError(scene.diagnostics.str().c_str());
    return;
  }
  Simulation sim(scene);
  for (int i = 0; i < 1200; ++i) sim.step();  // close the grasp
  const ClosedVsBare t = time_closed_vs_bare(state, sim);
  state.counters["rtf"] = sim.world().control_period_s() * static_cast<double>(state.iterations()) / t.closed_s;
  state.counters["contacts"] = static_cast<double>(sim.ground_truth().contacts.size());
  state.SetLabel(std::to_string(fingers) + " fingers, " + std::to_string(obstacles) + " obstacles");
}
BENCHMARK(BM_ClosedLoopVsBareBullet)
    ->ArgsProduct({{2, 3, 4}, {0, 20}})
    ->ArgNames({"fingers", "obstacles"})
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace dexphase::sim

BENCHMARK_MAIN();
