// A soft constraint's reaction acting while the startup drives the setpoint: the Place
// phase of scenes/acquire_lift_replace.yaml with a soft limit of 1 N on its impedance
// force, in the Bullet world. Its startup (`halt_inside`) ramps the force toward 2 N; the
// default reaction (back_off, the paper's Figure 3) keeps it at the soft limit, `none`
// lets it ramp, `hold` freezes the startup where the limit was crossed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>

#include "dexphase/control/core/action_phase.hpp"
#include "dexphase/sim/simulation.hpp"
#include "support/sim_scene.hpp"

namespace dexphase::sim {
namespace {

using control::Override;
using control::Record;
using control::RecordKind;

constexpr double kSoftN = 1.0;

struct PlaceRun {
  std::string task_outcome;
  double max_impedance_n = 0.0;     // Place's impedance force over the phase (the constraint's value)
  double max_startup_impedance_n = 0.0;  // ... while its startup ran
  double end_world_force_n = 0.0;   // object/world force on Place's last tick (ground truth)
  double startup_end_t = -1.0;      // when Place's startup ended (s)
  int violations = 0;               // soft onsets recorded
};

PlaceRun run_place(const std::string& constraint) {
  // the Place this test measures: the law carries the whole weight (mass 0.075), so that
  // its impedance force is the whole object/world force, and the startup ramps it to 2 N
  // (the scene's Place carries only part of the weight and presses the rest)
  control::LoadedScene scene = testing::load_scene(
      "acquire_lift_replace.yaml", {Override{"task.phases.Place.constraints", "[" + constraint + "]"},
                                    Override{"task.phases.Place.law.mass", "0.075"},
                                    Override{"task.phases.Place.startup.force_n", "2.0"}});
  PlaceRun r;
  if (!scene.ok()) return r;
  Simulation sim(scene);
  const control::Task& task = sim.executive().task();
  const auto* place = dynamic_cast<const control::ActionPhase*>(task.find_phase("Place"));
  if (place == nullptr) {
    ADD_FAILURE() << "no action phase Place";
    return r;
  }
  sim.on_tick([&](const Simulation& s) {
    if (!place->active()) return;
    const double f = place->law()->effort(s.executive().data(), place->setpoint());
    r.max_impedance_n = std::max(r.max_impedance_n, f);
    if (place->startup_running()) r.max_startup_impedance_n = std::max(r.max_startup_impedance_n, f);
    r.end_world_force_n = s.ground_truth().objects[0].world_contact_force_W.norm();
  });
  sim.run();
  r.task_outcome = sim.task_outcome();
  std::printf("%s: %s, impedance force max %.3f N (startup %.3f N), object/world force at the end %.3f N\n",
              constraint.c_str(), r.task_outcome.c_str(), r.max_impedance_n, r.max_startup_impedance_n,
              r.end_world_force_n);
  for (const Record& rec : sim.executive().recorder().records()) {
    if (rec.phase != place->index()) continue;
    if (rec.kind == RecordKind::kStartupEnd) r.startup_end_t = std::chrono::duration<double>(rec.t).count();
    if (rec.kind == RecordKind::kViolation && !rec.hard) ++r.violations;
  }
  return r;
}

TEST(SoftReactionPlace, BackOffKeepsTheImpedanceForceAtItsSoftLimitWhileTheStartupRamps) {
  // without a reaction the startup takes the force to its 2 N
  const PlaceRun none = run_place("{name: lim, type: impedance_force, soft: 1.0, reaction: none}");
  EXPECT_EQ(none.task_outcome, "success");
  EXPECT_GT(none.max_startup_impedance_n, 1.9);
  EXPECT_NEAR(none.end_world_force_n, 2.0, 0.1);

  // the default reaction backs off: the force stays at the limit (a tick's ramp over it at
  // most) and the object rests on the table with about 1 N
  const PlaceRun def = run_place("{name: lim, type: impedance_force, soft: 1.0}");
  EXPECT_EQ(def.task_outcome, "success");
  EXPECT_GT(def.violations, 0);
  EXPECT_LT(def.max_startup_impedance_n, kSoftN + 0.05);
  EXPECT_LT(def.max_impedance_n, kSoftN + 0.05);
  EXPECT_NEAR(def.end_world_force_n, kSoftN, 0.1);
  // the startup's clock stopped while the force was at the limit: it ends later
  EXPECT_GT(def.startup_end_t, none.startup_end_t);

  // back_off is the default
  const PlaceRun explicit_back_off = run_place("{name: lim, type: impedance_force, soft: 1.0, reaction: back_off}");
  EXPECT_DOUBLE_EQ(explicit_back_off.max_impedance_n, def.max_impedance_n);
  EXPECT_DOUBLE_EQ(explicit_back_off.end_world_force_n, def.end_world_force_n);
}

TEST(SoftReactionPlace, HoldFreezesTheStartupAtTheLimit) {
  // the force never falls back under the limit by itself: the startup stays frozen and the
  // Place phase never reaches its trajectory (the scene's duration ends the run)
  const PlaceRun hold = run_place("{name: lim, type: impedance_force, soft: 1.0, reaction: hold}");
  EXPECT_NE(hold.task_outcome, "success");
  EXPECT_LT(hold.startup_end_t, 0.0);
  EXPECT_LT(hold.max_impedance_n, kSoftN + 0.05);
}

}  // namespace
}  // namespace dexphase::sim
