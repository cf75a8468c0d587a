// The controller's world model (`model:` of an obstacle and of the table,
// docs/scene-format.md "World model") and the roles of features in events ("Roles"):
// an unknown obstacle is absent from the controller's geometry (link_clearance reads as
// if it were not there), a displaced one reads the displaced distance, bad values are
// refused with FILE:LINE:COL diagnostics; a sensor term reading a context feature, or
// a context term reading a sensor feature, is an error naming both.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "dexphase/control/core/registry.hpp"
#include "dexphase/control/model/geometry.hpp"
#include "dexphase/control/spec/scene_loader.hpp"

namespace dexphase::control {
namespace {

using Strings = std::vector<std::string>;

// the two-finger hand above a block ahead of the right finger; `model` is the block's
// model line (empty: none), `features` and `events` the task's
std::string scene(const std::string& model, const std::string& table_model = "",
                  const std::string& features = "    - {name: clear, type: link_clearance, finger: right}\n",
                  const std::string& events = "") {
  return "hand:\n"
         "  urdf: hands/two_finger.urdf\n"
         "  base: {position: [0, 0, 0.14]}\n"
         "table: {height: -0.05" +
         (table_model.empty() ? std::string() : ", model: " + table_model) +
         "}\n"
         "obstacles:\n"
         "  - name: block\n"
         "    shape: {type: box, size: [0.01, 0.02, 0.02]}\n"
         "    pose: {position: [0.06, 0, 0.06]}\n" +
         (model.empty() ? std::string() : "    model: " + model + "\n") +
         "task:\n"
         "  features:\n" +
         features + "  events:\n" +
         (events.empty() ? std::string("    - name: near\n"
                                       "      context:\n"
                                       "        - {feature: clear, cdf: {type: step, at: 0.001, falling: true}}\n")
                         : events) +
         "  phases:\n"
         "    - name: Top\n"
         "      type: manager\n"
         "      chains:\n"
         "        - {name: main, entry: A, phases: [A]}\n"
         "    - {name: A, fingers: [left, right], law: {type: relax}, exits: {near: {outcome: success}}, timeout_s: 1, "
         "outcome: failure}\n";
}

LoadedScene load(const std::string& text, const Strings& sets = {}) {
  LoadOptions o;
  for (const std::string& s : sets) o.overrides.push_back(parse_override(s));
  return load_scene_string(text, "test.yaml", DEXPHASE_SCENES_DIR, o);
}

Strings errors(const LoadedScene& s) {
  Strings out;
  for (const auto& d : s.diagnostics.items())
    if (d.severity == Severity::kError) out.push_back(d.str());
  return out;
}

// the right finger's clearance to the controller's geometry at the hand's initial pose
double right_clearance(const LoadedScene& s) {
  EXPECT_TRUE(s.ok()) << s.diagnostics.str();
  EXPECT_TRUE(s.hand.has_value());
  const HandModel& hand = *s.hand;
  Geometry g(hand, s.spec);
  std::vector<Eigen::Isometry3d> X_BL(hand.links().size());
  hand.forward_kinematics(Eigen::VectorXd::Zero(hand.dof()), X_BL);
  g.update(s.spec.hand.base.isometry(), X_BL, 0.0);
  double d = std::numeric_limits<double>::infinity();
  for (int l : hand.fingers()[static_cast<std::size_t>(hand.finger_index("right"))].links)
    d = std::min(d, g.link_clearance(l));
  return d;
}

TEST(WorldModel, KnownByDefaultUnknownIsAbsentDisplacedReadsTheDisplacedDistance) {
  const LoadedScene known = load(scene(""));
  const double d_known = right_clearance(known);
  ASSERT_TRUE(std::isfinite(d_known));
  ASSERT_GT(d_known, 0.005);
  EXPECT_EQ(right_clearance(load(scene("known"))), d_known);

  // unknown: as if the block were not in the scene (the table is still known: it is far,
  // beyond the geometry's range, so nothing is near)
  const LoadedScene unknown = load(scene("unknown"));
  const double d_unknown = right_clearance(unknown);
  LoadedScene absent = load(scene(""));
  absent.spec.obstacles.clear();
  EXPECT_EQ(d_unknown, right_clearance(absent));
  EXPECT_NE(d_unknown, d_known);
  EXPECT_EQ(Geometry(*unknown.hand, unknown.spec).obstacle_names(), Strings{"table"});
  // the simulation's scene keeps the block
  ASSERT_EQ(unknown.spec.obstacles.size(), 1u);
  EXPECT_FALSE(unknown.spec.obstacles[0].model.known);

  // displaced 4 mm towards the hand (-x): the clearance of a block placed there
  const LoadedScene offset = load(scene("{offset: [-0.004, 0, 0]}"));
  LoadedScene moved = load(scene(""));
  moved.spec.obstacles[0].pose.position.x() -= 0.004;
  EXPECT_NEAR(right_clearance(offset), right_clearance(moved), 1e-12);
  EXPECT_LT(right_clearance(offset), d_known - 0.003);
  EXPECT_EQ(offset.spec.obstacles[0].pose.position.x(), 0.06);  // the truth is untouched

  // --set reaches it
  EXPECT_EQ(right_clearance(load(scene(""), {"obstacles.block.model=unknown"})), d_unknown);
}

TEST(WorldModel, TheTableMayBeUnknownOrDisplaced) {
  const LoadedScene s = load(scene("", "unknown"));
  EXPECT_EQ(Geometry(*s.hand, s.spec).obstacle_names(), Strings{"block"});
  const WorldModel m = world_model(load(scene("", "{offset: [0.01, 0, 0.002]}")).spec);
  ASSERT_TRUE(m.table.present);
  EXPECT_DOUBLE_EQ(m.table.height, -0.048);
  EXPECT_DOUBLE_EQ(m.table.center.x(), 0.01);
}

TEST(WorldModel, BadValuesAreRefusedWhereTheyAreWritten) {
  // the model line is line 9 of the scene, its value at column 12
  EXPECT_EQ(errors(load(scene("maybe"))),
            Strings{"test.yaml:9:12: error: obstacles.block.model: expected `known`, `unknown` or {offset: [dx, dy, "
                    "dz]} (m, the model's pose minus the true one), got `maybe`"});
  const Strings nan = errors(load(scene("{offset: [0, .nan, 0]}")));
  ASSERT_EQ(nan.size(), 1u);
  EXPECT_EQ(nan[0].substr(0, 51), "test.yaml:9:25: error: obstacles.block.model.offset");
  const Strings typo = errors(load(scene("{ofset: [0, 0, 0]}")));
  ASSERT_EQ(typo.size(), 2u) << typo[0];
  EXPECT_NE(typo[0].find("missing required key `offset`"), std::string::npos) << typo[0];
  EXPECT_NE(typo[1].find("obstacles.block.model.ofset: unknown key `ofset`"), std::string::npos) << typo[1];
  EXPECT_FALSE(errors(load(scene("{offset: [0, 0, 2000]}"))).empty());
  EXPECT_FALSE(errors(load(scene("[known]"))).empty());
}

TEST(WorldModel, AFeatureNamingAnObstacleTheModelDoesNotHoldIsAnError) {
  const std::string f = "    - {name: clear, type: link_clearance, finger: right, obstacle: block}\n";
  EXPECT_TRUE(errors(load(scene("known", "", f))).empty());
  const Strings e = errors(load(scene("unknown", "", f)));
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0],
            "test.yaml:12:68: error: task.features.clear.obstacle: obstacle `block` is `model: unknown`: the "
            "controller's world model does not hold it, so nothing the controller computes can measure a distance "
            "to it; the model holds table");
}

TEST(Roles, ASensorTermReadingAContextFeatureIsAnErrorNamingBoth) {
  const std::string f =
      "    - {name: clear, type: link_clearance, finger: right}\n"
      "    - {name: force, type: force_magnitude, finger: right}\n";
  const std::string clear_as_sensor =
      "    - name: near\n"
      "      sensor:\n"
      "        - {feature: clear, cdf: {type: step, at: 0.001, falling: true}}\n";
  EXPECT_EQ(errors(load(scene("", "", f, clear_as_sensor))),
            Strings{"test.yaml:16:11: error: task.events.near.sensor.clear: a sensor term of event `near` reads "
                    "feature `clear` (type `link_clearance`, declared at line 11), which is of kind context; give it "
                    "to the event's context terms, or use a sensor feature here"});
  const std::string force_as_context =
      "    - name: near\n"
      "      context:\n"
      "        - {feature: force, cdf: {type: step, at: 0.1}}\n";
  EXPECT_EQ(errors(load(scene("", "", f, force_as_context))),
            Strings{"test.yaml:16:11: error: task.events.near.context.force: a context term of event `near` reads "
                    "feature `force` (type `force_magnitude`, declared at line 12), which is of kind sensor; give it "
                    "to the event's sensor terms, or use a context feature here"});
  const std::string time_as_sensor =
      "    - name: near\n"
      "      sensor:\n"
      "        - {feature: time_in_phase, cdf: {type: step, at: 0.1}}\n";
  const Strings t = errors(load(scene("", "", f, time_as_sensor)));
  ASSERT_EQ(t.size(), 1u);
  EXPECT_NE(t[0].find("reads the built-in feature `time_in_phase`, which is of kind context"), std::string::npos)
      << t[0];
  // both in their roles: no error
  const std::string right =
      "    - name: near\n"
      "      sensor:\n"
      "        - {feature: force, cdf: {type: step, at: 0.1}}\n"
      "      context:\n"
      "        - {feature: clear, cdf: {type: step, at: 0.001, falling: true}}\n"
      "        - {feature: time_in_phase, cdf: {type: step, at: 0.1}}\n";
  EXPECT_TRUE(errors(load(scene("", "", f, right))).empty()) << load(scene("", "", f, right)).diagnostics.str();
}

TEST(Roles, EveryBuiltInFeatureDeclaresAKind) {
  const Registry& r = Registry::builtin();
  EXPECT_EQ(r.feature("link_clearance")->kind, FeatureKind::kContext);
  for (const char* sensor : {"force_energy", "skin_accel_energy", "stress_rate_energy", "torque_residual",
                             "position_error", "force_error", "stress_rate", "joint_torque"})
    EXPECT_EQ(r.feature(sensor)->kind, FeatureKind::kSensor) << sensor;
  for (const char* context : {"commanded_object_speed", "commanded_object_acceleration", "desired_force", "constant"})
    EXPECT_EQ(r.feature(context)->kind, FeatureKind::kContext) << context;
}

}  // namespace
}  // namespace dexphase::control
