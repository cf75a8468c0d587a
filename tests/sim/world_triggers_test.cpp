// Phase-relative timing (`at`, docs/scene-format.md): a disturbance anchored on a phase
// starts in the same physics substep as the same disturbance scripted at the absolute
// time that phase began (the two runs are the same bit for bit), one whose anchor never
// happens never starts, and an obstacle anchored on a phase moves the same in the world
// and in the controller's geometry, and not before its start.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "dexphase/control/core/recorder.hpp"
#include "dexphase/control/model/geometry.hpp"
#include "dexphase/sim/simulation.hpp"
#include "support/sim_scene.hpp"

namespace dexphase::sim {
namespace {

using testing::load_scene;

// the object's position and velocity at the end of every tick
struct Trace {
  std::vector<Eigen::Vector3d> p, v;
  double hold_t = -1.0;  // when Hold was entered
};

Trace run(const std::vector<control::Override>& sets) {
  auto scene = load_scene("suites/lift.yaml", sets);
  Simulation sim(scene);
  Trace out;
  sim.on_tick([&](const Simulation& s) {
    out.p.push_back(s.ground_truth().objects[0].X_WO.translation());
    out.v.push_back(s.ground_truth().objects[0].v_W);
  });
  sim.run();
  const control::Task& task = sim.executive().task();
  for (const control::Record& r : sim.executive().recorder().records())
    if (r.kind == control::RecordKind::kCommit && r.phase_to.is_valid() &&
        task.phases()[static_cast<std::size_t>(static_cast<int>(r.phase_to))]->name() == "Hold" && out.hold_t < 0)
      out.hold_t = std::chrono::duration<double>(r.t).count();
  return out;
}

// a sideways knock on the held cube, mid-substep (4 kHz physics) so that no rounding can
// move it across a substep boundary
constexpr double kAfterS = 0.10012;
const std::string kKnock = "{name: knock, type: impulse, impulse: [0, 0.004, 0], ";

TEST(WorldTriggers, PhaseRelativeImpulseIsTheAbsoluteOneAtThePhasesStart) {
  const Trace plain = run({});
  ASSERT_GT(plain.hold_t, 1.0);
  const Trace rel = run({{"disturbances", "[" + kKnock + "at: {phase: Hold, after_s: " + std::to_string(kAfterS) + "}}]"}});
  char t[64];
  std::snprintf(t, sizeof t, "%.17g", plain.hold_t + kAfterS);
  const Trace abs = run({{"disturbances", "[" + kKnock + "t: " + t + "}]"}});
  std::printf("Hold entered at %.4f s; the knock at %.5f s\n", plain.hold_t, plain.hold_t + kAfterS);
  ASSERT_EQ(rel.p.size(), abs.p.size());
  for (std::size_t k = 0; k < rel.p.size(); ++k) {
    ASSERT_EQ(rel.p[k], abs.p[k]) << "tick " << k;
    ASSERT_EQ(rel.v[k], abs.v[k]) << "tick " << k;
  }
  // and the knock did act: the same as the plain run until it, different from then on
  const auto k0 = static_cast<std::size_t>((plain.hold_t + kAfterS) * 1000.0) - 1;
  ASSERT_LT(k0 + 5, plain.v.size());
  EXPECT_EQ(rel.v[k0 - 1], plain.v[k0 - 1]);
  EXPECT_GT(std::abs(rel.v[k0 + 2].y() - plain.v[k0 + 2].y()), 1e-3);
}

TEST(WorldTriggers, PartWhoseAnchorNeverHappensNeverStarts) {
  const Trace plain = run({});
  auto scene = load_scene("suites/lift.yaml", {{"disturbances", "[" + kKnock + "at: {phase: Blocked}}]"}});
  Simulation sim(scene);
  std::vector<Eigen::Vector3d> v;
  sim.on_tick([&](const Simulation& s) { v.push_back(s.ground_truth().objects[0].v_W); });
  sim.run();
  EXPECT_EQ(sim.world().triggers().seen(), 0u);
  EXPECT_EQ(sim.executive().marks(), 0u);
  ASSERT_EQ(v.size(), plain.v.size());
  for (std::size_t k = 0; k < v.size(); ++k) ASSERT_EQ(v[k], plain.v[k]) << "tick " << k;
}

TEST(WorldTriggers, AnchoredObstacleMovesAlikeInTheWorldAndTheGeometry) {
  auto scene = load_scene(
      "suites/lift.yaml",
      {{"obstacles.intruder.at", "{phase: Lift, after_s: 0.2}"},
       {"obstacles.intruder.waypoints", "[{t: 0, position: [-0.12, 0, 0.07]}, {t: 0.4, position: [-0.078, 0, 0.07]}]"}});
  Simulation sim(scene);
  const control::Geometry* g = sim.geometry();
  ASSERT_NE(g, nullptr);
  const int gi = g->obstacle_index("intruder");
  std::size_t wi = 0;
  while (scene.spec.obstacles[wi].name != "intruder") ++wi;
  double lift_t = -1.0, moved_t = -1.0, worst = 0.0;
  Eigen::Vector3d last_gt = Eigen::Vector3d::Constant(std::nan(""));
  sim.on_tick([&](const Simulation& s) {
    const double t = s.executive().data().t_s();  // this tick's time: the geometry's
    if (lift_t < 0 && s.executive().marks() & 1u) lift_t = t;
    // the world's pose at the end of the last tick is this tick's start
    if (std::isfinite(last_gt.x())) worst = std::max(worst, (g->X_WO(gi).translation() - last_gt).norm());
    last_gt = s.ground_truth().obstacles_X[wi].translation();
    if (moved_t < 0 && last_gt.x() > -0.12 + 1e-12) moved_t = s.ground_truth().t_s;
  });
  sim.run();
  std::printf("Lift at %.4f s, the intruder moved from %.4f s; world vs geometry %.3g m\n", lift_t, moved_t, worst);
  ASSERT_GT(lift_t, 0.5);
  EXPECT_NEAR(sim.world().triggers().anchor_t_s(0), lift_t, 1e-9);
  EXPECT_GT(moved_t, lift_t + 0.2);
  EXPECT_LE(moved_t, lift_t + 0.2 + 0.001 + 1e-9);
  EXPECT_LT(worst, 1e-12);
  EXPECT_NEAR(last_gt.x(), -0.078, 1e-12);
}

}  // namespace
}  // namespace dexphase::sim
