// sim::World: rates, process-global Bullet settings, an object at rest on the table,
// disturbances (impulse, force profile, pull) and kinematic obstacles.
#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>
#include <BulletCollision/NarrowPhaseCollision/btPersistentManifold.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "dexphase/sim/bullet_globals.hpp"
#include "dexphase/sim/world.hpp"
#include "support/sim_scene.hpp"

namespace dexphase::sim {
namespace {

using testing::kIdleTask;
using testing::load_test_scene;

// the hand high above everything, fingers relaxed: nothing it does touches the objects
std::string scene_with(const std::string& body, const std::string& physics = "physics: {rate_hz: 4000}") {
  return R"(
hand:
  urdf: hands/two_finger.urdf
  base: {position: [0, 0, 0.6]}
)" + body + "\n" + physics + "\n" + kIdleTask;
}

control::HandCommand relaxed(const World& w) {
  control::HandCommand c;
  c.resize(w.hand().dof());
  return c;
}

// the loader refuses such scenes already; a SceneSpec built in code meets the World's own check
TEST(SimWorld, PhysicsRateMustBeAWholeMultipleOfTheControlRate) {
  auto s = load_test_scene(scene_with(""));
  control::SceneSpec spec = s.spec;
  spec.physics.rate_hz = 2500;
  try {
    World w(spec, *s.hand);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "sim::World: physics.rate_hz (2500.000000 Hz) must be a whole multiple of task.control_rate_hz "
              "(1000.000000 Hz)");
  }
  spec.physics.rate_hz = 3000;
  World w(spec, *s.hand);
  EXPECT_EQ(w.substeps_per_tick(), 3);
  EXPECT_DOUBLE_EQ(w.control_period_s(), 1e-3);
  EXPECT_DOUBLE_EQ(w.physics_dt_s(), 1.0 / 3000);
}

TEST(SimWorld, SkinRateMustBeAWholeMultipleOfTheControlRate) {
  auto s = load_test_scene(scene_with(""));
  control::SceneSpec spec = s.spec;
  spec.sensors.skin_accel_rate_hz = 4500;
  EXPECT_THROW(World(spec, *s.hand), std::invalid_argument);
  spec.sensors.skin_accel_rate_hz = 6000;
  World w(spec, *s.hand);
  EXPECT_EQ(w.layout().skin_samples_per_tick, 6);
  EXPECT_EQ(w.frame().skin_accel.cols(), 6);
}

// physics.solver_residual is the solver's early stop (Bullet's least-squares residual
// threshold); the loader keeps it in [0, 1] and the World checks a SceneSpec built in code
TEST(SimWorld, SolverResidualOutsideZeroToOneIsRefused) {
  auto s = load_test_scene(scene_with("", "physics: {rate_hz: 1000, solver_residual: 1.0e-7}"));
  ASSERT_EQ(s.spec.physics.solver_residual, 1e-7);
  control::SceneSpec spec = s.spec;
  for (double bad : {-1e-12, 2.0, std::nan("")}) {
    spec.physics.solver_residual = bad;
    try {
      World w(spec, *s.hand);
      FAIL() << "expected std::invalid_argument for " << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()), "sim::World: physics.solver_residual must be in [0, 1]");
    }
  }
  // 0: every iteration runs; the world steps as with any other value
  spec.physics.solver_residual = 0.0;
  World w(spec, *s.hand);
  w.step(relaxed(w));
  EXPECT_DOUBLE_EQ(w.time_s(), 1e-3);
}

TEST(SimWorld, BulletGlobalsAreSetOnceAndGuarded) {
  auto s = load_test_scene(scene_with(""));
  World w(s.spec, *s.hand);
  EXPECT_EQ(gContactBreakingThreshold, 0.005);
  EXPECT_EQ(gDbvtMargin, 0.005);
  // somebody else in the process changes one: the next world refuses to build
  gDbvtMargin = 0.05;
  EXPECT_THROW(World(s.spec, *s.hand), std::logic_error);
  gDbvtMargin = 0.005;
  EXPECT_NO_THROW(World(s.spec, *s.hand));
}

TEST(SimWorld, CommandOfTheWrongSizeIsRefused) {
  auto s = load_test_scene(scene_with(""));
  World w(s.spec, *s.hand);
  control::HandCommand c;
  c.resize(3);
  EXPECT_THROW(w.step(c), std::invalid_argument);
}

TEST(SimWorld, CubeRestingOnTheTableStaysPutForTenSeconds) {
  auto s = load_test_scene(scene_with(R"(
objects:
  - name: cube
    shape: {type: box, size: [0.04, 0.04, 0.04]}
    mass: 0.075
    pose: {position: [0.05, 0.02, 0.02]}
    friction: 0.8
table: {height: 0, size: [0.6, 0.6, 0.05]}
)"));
  World w(s.spec, *s.hand);
  const control::HandCommand c = relaxed(w);
  // let the contact settle (it starts exactly touching), then measure the drift
  for (int i = 0; i < 100; ++i) w.step(c);
  const Eigen::Isometry3d X0 = w.ground_truth().objects[0].X_WO;
  EXPECT_NEAR(X0.translation().z(), 0.02, 2e-4);
  double worst = 0.0;
  for (int i = 0; i < 10000; ++i) {
    w.step(c);
    worst = std::max(worst, (w.ground_truth().objects[0].X_WO.translation() - X0.translation()).norm());
  }
  EXPECT_NEAR(w.time_s(), 10.1, 1e-9);
  EXPECT_LT(worst, 1e-4);
  const Eigen::AngleAxisd turn(X0.linear().transpose() * w.ground_truth().objects[0].X_WO.linear());
  EXPECT_LT(std::abs(turn.angle()), 1e-3);
  // the table carries the cube's weight
  EXPECT_NEAR(w.ground_truth().objects[0].world_contact_force_W.z(), 0.075 * 9.81, 1e-3);
}

// a free-floating object without gravity: momentum changes only by the disturbances
std::string floating(const std::string& disturbances) {
  return scene_with(R"(
objects:
  - name: puck
    shape: {type: box, size: [0.04, 0.02, 0.03]}
    mass: 0.2
    pose: {position: [0.3, 0, 0.2]}
disturbances:
)" + disturbances,
                    "physics: {rate_hz: 4000, gravity: [0, 0, 0]}");
}

TEST(SimWorld, ImpulseChangesMomentumByTheImpulse) {
  auto s = load_test_scene(floating(
      "  - {name: kick, type: impulse, object: puck, t: 0.1, impulse: [0.01, -0.004, 0.002], point: [0, 0, 0.01]}"));
  World w(s.spec, *s.hand);
  const control::HandCommand c = relaxed(w);
  while (w.time_s() < 0.099) w.step(c);
  EXPECT_EQ(w.ground_truth().objects[0].v_W.norm(), 0.0);
  for (int i = 0; i < 5; ++i) w.step(c);
  const Eigen::Vector3d p = 0.2 * w.ground_truth().objects[0].v_W;
  EXPECT_NEAR(p.x(), 0.01, 1e-12);
  EXPECT_NEAR(p.y(), -0.004, 1e-12);
  EXPECT_NEAR(p.z(), 0.002, 1e-12);
  // off the centre: it spins too (r x J about the centre of mass)
  EXPECT_GT(w.ground_truth().objects[0].omega_W.norm(), 0.1);
  // and it coasts: the momentum is kept
  for (int i = 0; i < 100; ++i) w.step(c);
  EXPECT_NEAR((0.2 * w.ground_truth().objects[0].v_W - Eigen::Vector3d(0.01, -0.004, 0.002)).norm(), 0.0, 1e-12);
}

TEST(SimWorld, ForceProfileIsAHalfSineAndPullIsConstant) {
  auto s = load_test_scene(floating(R"(  - {name: shove, type: force_profile, object: puck, t: 0.05, duration: 0.1, force: [0.5, 0, 0]}
  - {name: tug, type: pull, object: puck, t: 0.2, duration: 0.05, force: [0, 0, 0.3]})"));
  World w(s.spec, *s.hand);
  const control::HandCommand c = relaxed(w);
  double v_mid = 0.0;
  while (w.time_s() < 0.1999) {
    w.step(c);
    if (std::abs(w.time_s() - 0.1) < 1e-9) v_mid = w.ground_truth().objects[0].v_W.x();
  }
  // half the half-sine's impulse by its middle, all of it (2 F T / pi) at its end
  const double full = 2.0 * 0.5 * 0.1 / std::numbers::pi;
  EXPECT_NEAR(0.2 * v_mid, 0.5 * full, 1e-4 * full);
  EXPECT_NEAR(0.2 * w.ground_truth().objects[0].v_W.x(), full, 1e-4 * full);
  EXPECT_EQ(w.ground_truth().objects[0].v_W.z(), 0.0);
  while (w.time_s() < 0.3) w.step(c);
  EXPECT_NEAR(0.2 * w.ground_truth().objects[0].v_W.z(), 0.3 * 0.05, 1e-12);
}

TEST(SimWorld, KinematicObstacleFollowsItsWaypointsAndPushes) {
  auto s = load_test_scene(scene_with(R"(
objects:
  - name: cube
    shape: {type: box, size: [0.04, 0.04, 0.04]}
    mass: 0.05
    pose: {position: [0.3, 0, 0.02]}
    friction: 0.3
table: {height: 0, size: [1.0, 1.0, 0.05], friction: 0.3}
obstacles:
  - name: still
    shape: {type: box, size: [0.02, 0.02, 0.02]}
    pose: {position: [-0.2, 0, 0.1]}
  - name: pusher
    shape: {type: box, size: [0.02, 0.1, 0.03]}
    pose: {position: [0.2, 0, 0.016], rpy: [0, 0, 0.2]}
    waypoints:
      - {t: 0.5, position: [0.2, 0, 0.016]}
      - {t: 1.5, position: [0.3, 0, 0.016]}
      - {t: 2.0, position: [0.3, 0.05, 0.016]}
)"));
  World w(s.spec, *s.hand);
  const control::HandCommand c = relaxed(w);
  auto expected = [](double t) {
    if (t <= 0.5) return Eigen::Vector3d(0.2, 0, 0.016);
    if (t <= 1.5) return Eigen::Vector3d(0.2 + 0.1 * (t - 0.5), 0, 0.016);
    if (t <= 2.0) return Eigen::Vector3d(0.3, 0.1 * (t - 1.5), 0.016);
    return Eigen::Vector3d(0.3, 0.05, 0.016);
  };
  double worst = 0.0;
  while (w.time_s() < 2.5) {
    w.step(c);
    const auto& X = w.ground_truth().obstacles_X[1];
    worst = std::max(worst, (X.translation() - expected(w.time_s())).norm());
    // the orientation of the pose stays
    EXPECT_NEAR(Eigen::AngleAxisd(X.linear()).angle(), 0.2, 1e-12);
    EXPECT_EQ(w.ground_truth().obstacles_X[0].translation(), Eigen::Vector3d(-0.2, 0, 0.1));
  }
  EXPECT_LT(worst, 1e-12);
  // the pusher's face reached x = 0.31 (rotated): the cube was pushed from 0.3
  EXPECT_GT(w.ground_truth().objects[0].X_WO.translation().x(), 0.315);
}

}  // namespace
}  // namespace dexphase::sim
