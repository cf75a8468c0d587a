// Cost of one control period of the simulated closed loop against a bare Bullet step
// loop of the same world, in the same run, for the four public hand models beside the
// project (DEXPHASE_SHARED_DIR/hands: allegro_simlab, franka_hand, leap_hand,
// robotiq_2f_85), each closing on a box on a table, with its collision geometry
//   hulls:      as published, each mesh one convex hull of at most 64 vertices (the
//               default hand.mesh.max_hull_vertices)
//   full_hulls: the same, every hull with all its vertices (max_hull_vertices: 10000)
//   boxes:      every mesh replaced by the box of its hull in the link frame
//               (hull_primitives.hpp, passed as the scene's hand.collision override)
// Allegro's URDF has boxes and spheres only: it runs once, as published (`primitives`).
//
// Each iteration times, on one and the same World (as sim_bench's BM_ClosedLoopVsBareBullet):
//   closed: Simulation::step(): SimHand read, Executive tick, SimHand write, World::step
//           (N physics substeps with the joint controllers, contact processing and sensor
//           models; then the sensor sample)
//   bare:   N x World::bare_substep(): stepSimulation alone, holding the last torques
// Each case first closes the hand (1.2 s of simulated time, once per case), so both loops
// see the same contacts. Counters: closed_us and bare_us per control period, ratio =
// closed / bare, rtf_closed and rtf_bare = real-time factors (simulated / wall time),
// contacts (contact points after the run), tips_on_object (fingertips touching the box),
// shapes (collision shapes of the hand), hulls (of which convex hulls), hull_verts (their
// vertices, as kept), full_hull_verts (before the cap).
//
//   build/bin/real_hands_bench --benchmark_min_time=2
//
// Without the shared folder it prints why and runs nothing.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "dexphase/control/spec/scene_loader.hpp"
#include "closed_vs_bare.hpp"
#include "dexphase/sim/simulation.hpp"
#include "hull_primitives.hpp"

namespace dexphase::sim {
namespace {

using bench::ClosedVsBare;
using bench::time_closed_vs_bare;

using JointValues = std::vector<std::pair<std::string, double>>;

// Where a hand sits and how it closes on the box: the box rests on the table (its
// centre at z = half its height) between the fingers.
struct HandSetup {
  std::string base;     // hand.base, a pose
  std::string fingers;  // hand.fingers ("" to detect them)
  std::vector<std::string> closing;  // the fingers the task drives (all of them: none hangs limp)
  JointValues initial_q;
  JointValues target;        // the Close phase's joint targets
  double kp = 2.0, kd = 0.05;  // joint_impedance gains
  std::string object;        // the box: `shape: ..., pose: ...`
  std::string joint_limits = {};  // hand.joint_limits ("" for none)
};

HandSetup hand_setup(const std::string& hand) {
  if (hand == "allegro_simlab")  // as scenes/real_hands/allegro_acquire_lift_replace.yaml
    return {"{position: [0, 0, 0.13], rpy: [0, 1.9198621771937625, 0]}",
            "[{name: index, tip_link: link_3.0_tip}, {name: middle, tip_link: link_7.0_tip}, "
            "{name: ring, tip_link: link_11.0_tip}, {name: thumb, tip_link: link_15.0_tip}]",
            {"index", "middle", "ring", "thumb"},
            {{"joint_0.0", 0.0}, {"joint_1.0", 0.25}, {"joint_2.0", 1.1}, {"joint_3.0", 0.8},
             {"joint_4.0", 0.0}, {"joint_5.0", 0.25}, {"joint_6.0", 1.1}, {"joint_7.0", 0.8},
             {"joint_8.0", 0.0}, {"joint_9.0", 0.25}, {"joint_10.0", 1.1}, {"joint_11.0", 0.8},
             {"joint_12.0", 1.396}, {"joint_13.0", 0.3}, {"joint_14.0", 0.5}, {"joint_15.0", 0.6}},
            {{"joint_0.0", 0.0}, {"joint_1.0", 0.55}, {"joint_2.0", 1.4}, {"joint_3.0", 1.0},
             {"joint_4.0", 0.0}, {"joint_5.0", 0.55}, {"joint_6.0", 1.4}, {"joint_7.0", 1.0},
             {"joint_8.0", 0.0}, {"joint_9.0", 0.55}, {"joint_10.0", 1.4}, {"joint_11.0", 1.0},
             {"joint_12.0", 1.396}, {"joint_13.0", 0.5}, {"joint_14.0", 0.9}, {"joint_15.0", 1.0}},
            2.0,
            0.05,
            "shape: {type: box, size: [0.045, 0.12, 0.06]}, pose: {position: [-0.0075, 0, 0.03]}"};
  if (hand == "franka_hand")  // fingers down, open 80 mm, closing on a 40 mm cube
    return {"{position: [0, 0, 0.12], rpy: [3.141592653589793, 0, 0]}",
            "",
            {"panda_leftfinger", "panda_rightfinger"},
            {{"panda_finger_joint1", 0.04}},
            {{"panda_finger_joint1", 0.0}},
            200.0,
            2.0,
            "shape: {type: box, size: [0.04, 0.04, 0.04]}, pose: {position: [0, 0, 0.02]}"};
  if (hand == "leap_hand")  // palm down (B's -z): three fingers curl down onto a block, the thumb stays open
    return {"{position: [-0.06, 0.037, 0.15]}",
            "",
            {"fingertip", "fingertip_2", "fingertip_3", "thumb_fingertip"},
            {},
            {{"1", 0.5}, {"2", 0.5}, {"3", 0.3}, {"5", 0.5}, {"6", 0.5}, {"7", 0.3}, {"9", 0.5}, {"10", 0.5}, {"11", 0.3}},
            2.0,
            0.05,
            "shape: {type: box, size: [0.05, 0.12, 0.04]}, pose: {position: [0, 0, 0.02]}"};
  // robotiq_2f_85: fingers down, closing on a 40 mm cube. The published ranges of three
  // followers contradict their multipliers (the simulator would hold finger_joint at 0):
  // hand.joint_limits gives them the ranges of
  // scenes/real_hands/robotiq_2f85_grasp_hold_release.yaml. Each side's four-bar linkage
  // is one finger (its links do not collide with each other).
  return {"{position: [0, 0, 0.17], rpy: [3.141592653589793, 0, 0]}",
          "[{name: left, tip_link: left_inner_finger, links: [left_outer_knuckle, left_outer_finger, left_inner_knuckle]}, "
          "{name: right, tip_link: right_inner_finger, links: [right_outer_knuckle, right_outer_finger, right_inner_knuckle]}]",
          {"left", "right"},
          {},
          {{"finger_joint", 0.8}},
          5.0,
          0.1,
          "shape: {type: box, size: [0.04, 0.04, 0.04]}, pose: {position: [0, 0, 0.02]}",
          "{left_inner_finger_joint: [-0.8757, 0], right_inner_knuckle_joint: [-0.8757, 0], "
          "right_outer_knuckle_joint: [-0.8757, 0]}"};
}

std::string joint_map(const JointValues& values) {
  std::ostringstream y;
  y << "{";
  for (std::size_t i = 0; i < values.size(); ++i) y << (i ? ", " : "") << "\"" << values[i].first << "\": " << values[i].second;
  y << "}";
  return y.str();
}

// the hand's collision geometry in a case
enum class Geometry { kHulls, kFullHulls, kBoxes };

std::string bench_scene(const bench::PublicHand& hand, const std::map<std::string, std::vector<control::Shape>>& collision,
                        int max_hull_vertices) {
  const HandSetup h = hand_setup(hand.name);
  const std::vector<std::string>& fingers = h.closing;
  std::ostringstream y;
  y << "name: bench\nduration_s: 86400\n";
  y << "hand:\n  urdf: " << hand.urdf << "\n  base: " << h.base << "\n";
  if (!h.fingers.empty()) y << "  fingers: " << h.fingers << "\n";
  if (!h.initial_q.empty()) y << "  initial_q: " << joint_map(h.initial_q) << "\n";
  if (!h.joint_limits.empty()) y << "  joint_limits: " << h.joint_limits << "\n";
  if (!hand.package_path.empty()) {
    y << "  package_path:\n";
    for (const std::string& p : hand.package_path) y << "    - " << p << "\n";
  }
  y << bench::collision_yaml(collision, 2);
  y << "  mesh: {max_hull_vertices: " << max_hull_vertices << "}\n";
  y << "  fingertip: {contact: {stiffness: 3000, damping: 1}}\n";
  y << "objects:\n  - {name: object, " << h.object << ", mass: 0.05, friction: 0.8}\n";
  y << "table: {height: 0, size: [0.6, 0.6, 0.05]}\n";
  y << "sensors: {encoder: {noise: 1e-5}, joint_torque: {noise: 0.001}, tip_force: {noise: 0.005}, "
       "skin_accel: {rate_hz: 4000, noise: 0.05}, stress_rate: {noise: 0.5}}\n";
  y << "physics: {rate_hz: 4000, solver_iterations: 50, seed: 1}\n";
  // the task: close to the targets, then hold (for ever)
  std::ostringstream names;
  for (std::size_t f = 0; f < fingers.size(); ++f) names << (f ? ", " : "") << fingers[f];
  y << "task:\n  root: Top\n  control_rate_hz: 1000\n  features:\n";
  for (const std::string& f : fingers) y << "    - {name: force_" << f << ", type: force_magnitude, finger: " << f << "}\n";
  y << "  events:\n    - name: crushed\n      sensor:\n";
  for (const std::string& f : fingers) y << "        - {feature: force_" << f << ", cdf: {type: ramp, from: 50, to: 60}}\n";
  y << "  phases:\n";
  y << "    - {name: Top, type: manager, chains: [{name: main, entry: Close, phases: [Close, Hold]}]}\n";
  y << "    - name: Close\n      fingers: [" << names.str() << "]\n      law: {type: joint_impedance, kp: " << h.kp
    << ", kd: " << h.kd << "}\n";
  y << "      trajectory: {type: min_jerk, duration_s: 0.5, target: " << joint_map(h.target) << "}\n";
  y << "      exits: {trajectory_done: Hold}\n";
  y << "    - name: Hold\n      fingers: [" << names.str() << "]\n      law: {type: joint_impedance, kp: " << h.kp
    << ", kd: " << h.kd << "}\n";
  y << "      trajectory: {type: hold}\n      exits: {crushed: {outcome: failure}}\n";
  return y.str();
}

// One case: a hand with one of its geometries, its simulation closed once and kept across
// the benchmark's repetitions.
struct Case {
  bench::PublicHand hand;
  Geometry geometry = Geometry::kHulls;
  std::string error;  // why the case cannot run
  std::unique_ptr<control::LoadedScene> scene;
  std::unique_ptr<Simulation> sim;
  bench::CollisionCount count;
  std::size_t full_hull_vertices = 0;
};

std::string load_case(Case& c) {
  control::Diagnostics warnings;
  control::HandLoadOptions options = bench::load_options(c.hand);
  options.warnings = &warnings;
  const control::HandModel published = control::HandModel::from_urdf_file(c.hand.urdf, options);
  const auto collision = c.geometry == Geometry::kBoxes ? bench::primitive_override(c.hand, published) : c.hand.collision;
  const int max_hull_vertices = c.geometry == Geometry::kFullHulls ? control::kMaxHullVertices : control::kDefaultMaxHullVertices;
  c.scene = std::make_unique<control::LoadedScene>(control::load_scene_string(
      bench_scene(c.hand, collision, max_hull_vertices), "bench.yaml", DEXPHASE_SCENES_DIR));
  if (!c.scene->ok()) return c.scene->diagnostics.str();
  c.count = bench::count_collision(*c.scene->hand);
  for (const control::Link& link : c.scene->hand->links())
    for (const control::Shape& s : link.collisions)
      if (s.mesh) c.full_hull_vertices += s.mesh->hull_vertices;
  c.sim = std::make_unique<Simulation>(*c.scene);
  for (int i = 0; i < 1200; ++i) c.sim->step();  // close on the box
  return "";
}

void BM_ClosedLoopVsBareBullet(benchmark::State& state, Case* c) {
  if (!c->sim && c->error.empty()) {
    try {
      c->error = load_case(*c);
    } catch (const std::exception& e) {
      c->error = e.what();
    }
  }
  if (!c->error.empty()) {
    state.SkipWithError(c->error.c_str());
    return;
  }
  Simulation& sim = *c->sim;
  const World& world = sim.world();
  const ClosedVsBare t = time_closed_vs_bare(state, sim);
  const double iters = static_cast<double>(state.iterations());
  state.counters["rtf_closed"] = world.control_period_s() * iters / t.closed_s;
  state.counters["rtf_bare"] = world.control_period_s() * iters / t.bare_s;
  state.counters["contacts"] = static_cast<double>(sim.ground_truth().contacts.size());
  int tips_on_object = 0;
  for (const TipContact& tip : sim.ground_truth().tips)
    if (tip.touching && tip.other.kind == BodyRef::Kind::kObject) ++tips_on_object;
  state.counters["tips_on_object"] = tips_on_object;
  state.counters["shapes"] = static_cast<double>(c->count.shapes);
  state.counters["hulls"] = static_cast<double>(c->count.mesh_shapes);
  state.counters["hull_verts"] = static_cast<double>(c->count.hull_vertices);
  state.counters["full_hull_verts"] = static_cast<double>(c->full_hull_vertices);
}

}  // namespace
}  // namespace dexphase::sim

int main(int argc, char** argv) {
  using dexphase::sim::Case;
  using dexphase::sim::Geometry;
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  const std::string hands_dir = std::string(DEXPHASE_SHARED_DIR) + "/hands";
  if (!std::filesystem::is_directory(hands_dir)) {
    std::printf("real_hands_bench: the public hand models are not at %s (set the CMake cache variable "
                "DEXPHASE_SHARED_DIR to the folder holding hands/); nothing to run\n",
                hands_dir.c_str());
    return 0;
  }
  std::vector<std::unique_ptr<Case>> cases;  // the benchmarks point at them
  const std::vector<std::pair<Geometry, std::string>> meshes{
      {Geometry::kHulls, "hulls"}, {Geometry::kFullHulls, "full_hulls"}, {Geometry::kBoxes, "boxes"}};
  const std::vector<std::pair<Geometry, std::string>> primitives{{Geometry::kHulls, "primitives"}};
  for (const dexphase::bench::PublicHand& hand : dexphase::bench::public_hands(hands_dir))
    for (const auto& [geometry, label] : hand.name == "allegro_simlab" ? primitives : meshes) {
      cases.push_back(std::make_unique<Case>());
      cases.back()->hand = hand;
      cases.back()->geometry = geometry;
      benchmark::RegisterBenchmark(("BM_ClosedLoopVsBareBullet/" + hand.name + "/" + label).c_str(),
                                   dexphase::sim::BM_ClosedLoopVsBareBullet, cases.back().get())
          ->UseManualTime()
          ->Unit(benchmark::kMicrosecond);
    }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
