// Reproducibility: the same scene and seed give the same run bit for bit; another seed
// gives other sensor noise; two simulations interleaved tick by tick in one process give
// exactly what each gives alone (the process-global Bullet settings do not couple them).
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "dexphase/sim/simulation.hpp"
#include "support/sim_scene.hpp"

namespace dexphase::sim {
namespace {

using testing::load_scene;

// every number a tick produces, true state and sensors, as raw doubles
struct Trace {
  std::vector<double> truth, sensed;
  void add(const Simulation& s) {
    const GroundTruth& gt = s.ground_truth();
    auto put = [](std::vector<double>& v, const double* p, Eigen::Index n) { v.insert(v.end(), p, p + n); };
    put(truth, gt.q.data(), gt.q.size());
    put(truth, gt.qd.data(), gt.qd.size());
    put(truth, gt.tau.data(), gt.tau.size());
    for (const ObjectState& o : gt.objects) {
      put(truth, o.X_WO.matrix().data(), 16);
      put(truth, o.v_W.data(), 3);
      put(truth, o.omega_W.data(), 3);
    }
    for (const Eigen::Isometry3d& X : gt.obstacles_X) put(truth, X.matrix().data(), 16);
    const control::SensorFrame& f = s.world().frame();
    put(sensed, f.q.data(), f.q.size());
    put(sensed, f.qd.data(), f.qd.size());
    put(sensed, f.tau.data(), f.tau.size());
    put(sensed, f.tip_force.data(), f.tip_force.size());
    put(sensed, f.skin_accel.data(), f.skin_accel.size());
    put(sensed, f.stress_rate.data(), f.stress_rate.size());
  }
};

bool bitwise_equal(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

Trace run_alone(const control::LoadedScene& scene, int ticks) {
  Simulation sim(scene);
  Trace t;
  for (int i = 0; i < ticks && sim.step(); ++i) t.add(sim);
  return t;
}

TEST(SimDeterminism, SameSceneAndSeedGiveTheSameRunBitForBit) {
  auto scene = load_scene("grasp_cube.yaml");
  const Trace a = run_alone(scene, 1500);
  const Trace b = run_alone(scene, 1500);
  ASSERT_GT(a.truth.size(), 0u);
  EXPECT_TRUE(bitwise_equal(a.truth, b.truth));
  EXPECT_TRUE(bitwise_equal(a.sensed, b.sensed));
}

TEST(SimDeterminism, AnotherSeedGivesOtherNoise) {
  const Trace a = run_alone(load_scene("grasp_cube.yaml"), 50);
  const Trace b = run_alone(load_scene("grasp_cube.yaml", {{"physics.seed", "2"}}), 50);
  ASSERT_EQ(a.sensed.size(), b.sensed.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.sensed.size(); ++i) differ += a.sensed[i] != b.sensed[i];
  // the noisy channels (encoders, torques, forces, skin, stress: 24 of the 28 values of a
  // tick; velocities carry no noise) differ
  EXPECT_GT(differ, a.sensed.size() * 24 / 28 - 1);
}

TEST(SimDeterminism, TwoSimulationsInterleavedGiveWhatEachGivesAlone) {
  auto grasp = load_scene("grasp_cube.yaml");
  auto obstacles = load_scene("obstacles.yaml", {{"physics.seed", "5"}});
  const int ticks = 1500;
  const Trace alone_a = run_alone(grasp, ticks);
  const Trace alone_b = run_alone(obstacles, ticks);
  Simulation a(grasp), b(obstacles);
  Trace ta, tb;
  for (int i = 0; i < ticks; ++i) {
    if (a.step()) ta.add(a);
    if (b.step()) tb.add(b);
  }
  EXPECT_TRUE(bitwise_equal(ta.truth, alone_a.truth));
  EXPECT_TRUE(bitwise_equal(ta.sensed, alone_a.sensed));
  EXPECT_TRUE(bitwise_equal(tb.truth, alone_b.truth));
  EXPECT_TRUE(bitwise_equal(tb.sensed, alone_b.sensed));
  // and the two runs are not the same run
  EXPECT_FALSE(bitwise_equal(ta.truth, tb.truth));
}

}  // namespace
}  // namespace dexphase::sim
