// control::make_executive: the executive every runner builds takes its control period,
// its gravity in the hand's base frame, its sensor layout and its workspace geometry from
// the scene.
#include "dexphase/control/setup/make_executive.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace dexphase::control {
namespace {

std::string scene_file(const char* name) { return std::string(DEXPHASE_SCENES_DIR) + "/" + name; }

LoadedScene load(const char* name, std::vector<Override> overrides = {}) {
  LoadOptions o;
  o.overrides = std::move(overrides);
  LoadedScene s = load_scene_file(scene_file(name), o);
  for (const Diagnostic& d : s.diagnostics.items())
    if (d.severity == Severity::kError) ADD_FAILURE() << d.str();
  return s;
}

TEST(MakeExecutive, ControlPeriodIsTheTasksRate) {
  LoadedScene s = load("grasp_cube.yaml", {{"task.control_rate_hz", "500"}});
  ASSERT_TRUE(s.ok());
  EXPECT_DOUBLE_EQ(control_period_s(s.spec), 0.002);
  const SceneExecutive e = make_executive(s);
  EXPECT_DOUBLE_EQ(e.control_period_s, 0.002);
  EXPECT_DOUBLE_EQ(e.executive->data().dt_s(), 0.002);
}

TEST(MakeExecutive, GravityIsRotatedIntoTheBaseFrame) {
  // the base rolled a quarter turn about x: the world's -z is the base frame's -y, and the
  // world's x stays the base frame's x
  LoadedScene s = load("grasp_cube.yaml", {{"hand.base.rpy", "[1.5707963267948966, 0, 0]"},
                                           {"physics.gravity", "[1, 0, -9.81]"}});
  ASSERT_TRUE(s.ok());
  const Eigen::Vector3d g = gravity_in_base(s.spec);
  EXPECT_NEAR(g.x(), 1.0, 1e-12);
  EXPECT_NEAR(g.y(), -9.81, 1e-12);
  EXPECT_NEAR(g.z(), 0.0, 1e-12);
  const SceneExecutive e = make_executive(s);
  EXPECT_TRUE(e.executive->data().gravity_B().isApprox(g, 1e-12));
}

TEST(MakeExecutive, LayoutFollowsTheHandAndTheSkinRate) {
  LoadedScene s = load("grasp_cube.yaml", {{"sensors.skin_accel.rate_hz", "8000"}});
  ASSERT_TRUE(s.ok());
  const SensorLayout l = sensor_layout(s.spec, *s.hand);
  EXPECT_EQ(l.dof, s.hand->dof());
  EXPECT_EQ(l.fingers, static_cast<int>(s.hand->fingers().size()));
  EXPECT_EQ(l.skin_samples_per_tick, 8);  // 8 kHz skin under a 1 kHz task
}

TEST(MakeExecutive, GeometryIsAttachedOnlyWhenTheTaskReadsIt) {
  // a link_clearance feature is what makes the task read the geometry
  LoadedScene with = load("obstacles.yaml", {{"task.features", "[{name: clear_right, type: link_clearance, finger: "
                                                                "right, obstacle: plate_front}]"}});
  ASSERT_TRUE(with.ok());
  const SceneExecutive e = make_executive(with);
  ASSERT_NE(e.geometry, nullptr);
  EXPECT_EQ(e.executive->data().geometry(), e.geometry.get());
  EXPECT_TRUE(e.executive->data().X_WB().isApprox(with.spec.hand.base.isometry()));

  LoadedScene without = load("grasp_cube.yaml");
  ASSERT_TRUE(without.ok());
  const SceneExecutive n = make_executive(without);
  EXPECT_EQ(n.geometry, nullptr);
  EXPECT_EQ(n.executive->data().geometry(), nullptr);
}

TEST(MakeExecutive, RefusesASceneWithoutItsHand) {
  LoadOptions o;
  o.load_hand = false;
  LoadedScene s = load_scene_file(scene_file("grasp_cube.yaml"), o);
  EXPECT_THROW(make_executive(s), std::invalid_argument);
}

}  // namespace
}  // namespace dexphase::control
