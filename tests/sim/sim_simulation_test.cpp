// sim::Simulation: the closed loop over the scenes of scenes/: the grasp of the cube
// ends in success with the cube held between the fingertips, the obstacle scene too,
// the per-tick callback, and the duration limit.
#include <gtest/gtest.h>

#include <cstdio>

#include "dexphase/sim/simulation.hpp"
#include "support/sim_scene.hpp"

namespace dexphase::sim {
namespace {

using testing::load_scene;

TEST(SimSimulation, GraspCubeClosesHoldsAndSucceeds) {
  auto scene = load_scene("grasp_cube.yaml");
  Simulation sim(scene);
  std::uint64_t calls = 0;
  double min_force_hold = 1e9, max_force_hold = 0.0;
  double first_touch_t = -1.0;
  sim.on_tick([&](const Simulation& s) {
    ++calls;
    const GroundTruth& gt = s.ground_truth();
    if (first_touch_t < 0 && gt.tips[0].touching && gt.tips[1].touching) first_touch_t = gt.t_s;
    if (gt.t_s > 1.5) {
      for (const TipContact& tc : gt.tips) {
        min_force_hold = std::min(min_force_hold, tc.normal_force_n);
        max_force_hold = std::max(max_force_hold, tc.normal_force_n);
      }
    }
  });
  const Eigen::Vector3d p0 = sim.ground_truth().objects[0].X_WO.translation();
  EXPECT_EQ(sim.run(), Outcome::kSuccess);
  EXPECT_EQ(sim.task_outcome(), "success");
  EXPECT_EQ(calls, sim.ticks());
  // close 1 s, hold 1 s: the task ends at the hold's timeout
  EXPECT_NEAR(sim.time_s(), 2.0, 0.01);
  std::printf("first touch %.4f s, hold force %.3f..%.3f N\n", first_touch_t, min_force_hold, max_force_hold);
  EXPECT_GT(first_touch_t, 0.2);
  EXPECT_LT(first_touch_t, 1.0);
  // both fingertips squeeze the cube in the hold, on the object, and the cube has not left
  EXPECT_GT(min_force_hold, 0.5);
  EXPECT_LT(max_force_hold, 10.0);
  for (const TipContact& tc : sim.ground_truth().tips) {
    EXPECT_EQ(tc.other.kind, BodyRef::Kind::kObject);
    EXPECT_LT(tc.slip_speed_m_per_s, 1e-3);
  }
  const Eigen::Vector3d p1 = sim.ground_truth().objects[0].X_WO.translation();
  EXPECT_LT((p1 - p0).head<2>().norm(), 2e-3);
  // the sensed tip forces agree with the ground truth's normal forces
  for (int f = 0; f < 2; ++f)
    EXPECT_NEAR(sim.frame().tip_force.col(f).norm(), sim.ground_truth().tips[static_cast<std::size_t>(f)].normal_force_n,
                0.2);
}

TEST(SimSimulation, ObstacleSceneSucceedsWithoutDeepPenetration) {
  auto scene = load_scene("obstacles.yaml");
  Simulation sim(scene);
  double deepest = 0.0;
  sim.on_tick([&](const Simulation& s) {
    const GroundTruth& gt = s.ground_truth();
    for (Eigen::Index l = 0; l < gt.link_obstacle_distance_m.rows(); ++l)
      for (Eigen::Index c = 0; c < gt.link_obstacle_distance_m.cols(); ++c)
        deepest = std::max(deepest, gt.penetration_m(static_cast<int>(l), static_cast<int>(c)));
  });
  EXPECT_EQ(sim.run(), Outcome::kSuccess);
  std::printf("deepest link penetration %.6f m\n", deepest);
  EXPECT_LT(deepest, 1e-3);
}

TEST(SimSimulation, DurationPassingFirstIsAborted) {
  auto scene = load_scene("grasp_cube.yaml");
  Simulation sim(scene);
  EXPECT_EQ(sim.run(0.25), Outcome::kAborted);
  EXPECT_NEAR(sim.time_s(), 0.25, 1e-9);
  EXPECT_EQ(sim.ticks(), 250u);
  EXPECT_EQ(sim.task_outcome(), "running");
  EXPECT_FALSE(sim.step());
  // a longer duration lets the run go on to its end
  EXPECT_EQ(sim.run(5.0), Outcome::kSuccess);
}

TEST(SimSimulation, SceneWithErrorsIsRefused) {
  control::LoadedScene bad;
  bad.diagnostics.error({}, "task", "broken");
  EXPECT_THROW(Simulation{bad}, std::invalid_argument);
}

// A stalled plant (SimulationOptions::plant_stalls): the world waits its periods while the
// controller ticks on with the same frame; the task's clock then runs ahead of the world's
// by the stall.
TEST(SimSimulation, PlantStallHoldsTheWorldAndRepeatsTheFrame) {
  auto scene = load_scene("grasp_cube.yaml");
  ASSERT_TRUE(scene.ok());
  SimulationOptions o;
  o.plant_stalls.push_back({0.05, 7});
  Simulation sim(scene, o);
  const double dt = 1.0 / scene.spec.task.control_rate_hz;
  int repeated = 0;
  double last_world = -1.0;
  sim.on_tick([&](const Simulation& s) {
    if (s.time_s() == last_world) ++repeated;
    last_world = s.time_s();
  });
  for (int i = 0; i < 200; ++i) ASSERT_TRUE(sim.step());
  EXPECT_EQ(repeated, 7);
  EXPECT_EQ(sim.ticks(), 200u);
  EXPECT_NEAR(sim.time_s(), (200 - 7) * dt, 1e-9);
  EXPECT_NEAR(sim.task_lead_s(), 7 * dt, 1e-9);
  EXPECT_NEAR(sim.executive().data().t_s(), 199 * dt, 1e-9) << "the task's clock: every tick";
}

}  // namespace
}  // namespace dexphase::sim
