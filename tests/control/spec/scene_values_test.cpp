// Every number of a scene is finite and in range, wherever it sits (trajectory maps,
// per-finger maps, plugin params, rates and durations), and a value that a `--set` gave
// is reported at that `--set`. Each case runs the loader as `dexphase check` and `run` do,
// on the shipped scenes with the overrides a user would type.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "dexphase/control/core/data_manager.hpp"
#include "dexphase/control/core/executive.hpp"
#include "dexphase/control/core/registry.hpp"
#include "dexphase/control/spec/scene_loader.hpp"

namespace dexphase::control {
namespace {

using Strings = std::vector<std::string>;

std::string scene_path(const std::string& name) { return std::string(DEXPHASE_SCENES_DIR) + "/" + name; }

LoadedScene load(const std::string& scene, const Strings& sets) {
  LoadOptions o;
  for (const std::string& s : sets) o.overrides.push_back(parse_override(s));
  o.registry = &Registry::builtin();
  return load_scene_file(scene_path(scene), o);
}

Strings errors(const LoadedScene& s) {
  Strings out;
  for (const Diagnostic& d : s.diagnostics.items())
    if (d.severity == Severity::kError) out.push_back(d.str());
  return out;
}

std::string joined(const Strings& v) {
  std::string out;
  for (const auto& s : v) out += s + "\n";
  return out;
}

// the scene is refused, with an error that holds `text`
void expect_refused(const std::string& scene, const Strings& sets, const std::string& text) {
  const LoadedScene s = load(scene, sets);
  const Strings e = errors(s);
  EXPECT_FALSE(s.ok()) << "accepted: " << scene << " with " << joined(sets);
  bool found = false;
  for (const auto& x : e) found = found || x.find(text) != std::string::npos;
  EXPECT_TRUE(found) << "expected an error holding\n  " << text << "\ngot\n" << joined(e);
}

// --- non-finite numbers in maps that plugins read themselves ---

TEST(SceneValues, NanJointTrajectoryTargetIsRefused) {
  expect_refused("grasp_cube.yaml", {"task.phases.Close.trajectory.target.left_j1=.nan"},
                 "<command line>:--set 1: error: task.phases.Close.trajectory.target.left_j1: expected a number, got "
                 "\".nan\" (every number must be finite)");
}

TEST(SceneValues, InfJointTrajectoryTargetIsRefused) {
  expect_refused("grasp_cube.yaml", {"task.phases.Close.trajectory.target.right_j2=-.inf"},
                 "task.phases.Close.trajectory.target.right_j2: expected a number, got \"-.inf\" (every number must "
                 "be finite)");
}

TEST(SceneValues, NanConstantVelocityIsRefused) {
  expect_refused("grasp_cube.yaml",
                 {"task.phases.Close.trajectory={type: constant_velocity, velocity: {left_j1: .nan}}"},
                 "task.phases.Close.trajectory.velocity.left_j1: expected a number, got \".nan\" (every number must "
                 "be finite)");
}

TEST(SceneValues, NanFingertipOffsetIsRefused) {
  expect_refused("acquire_lift_replace.yaml", {"task.phases.Retract.trajectory.offset.left=[.nan,0,0.01]"},
                 "<command line>:--set 1: error: task.phases.Retract.trajectory.offset.left.0: expected a number (m), "
                 "got \".nan\" (every number must be finite)");
}

TEST(SceneValues, NanInitialJointPositionSaysFinite) {
  expect_refused("grasp_cube.yaml", {"hand.initial_q.left_j1=.nan"},
                 "hand.initial_q.left_j1: expected a joint position (rad or m), got \".nan\" (every number must be "
                 "finite)");
}

TEST(SceneValues, NanPluginParamSaysFinite) {
  expect_refused("grasp_cube.yaml", {"task.phases.Close.law.kp=.inf"},
                 "task.phases.Close.law.kp: expected a number >= 0, got \".inf\" (every number must be finite)");
}

TEST(SceneValues, NanListItemSaysFinite) {
  expect_refused("grasp_cube.yaml", {"objects.object.pose.position=[0, .nan, 0.02]"},
                 "objects.object.pose.position.1: expected a number, got \".nan\" (every number must be finite)");
}

// --- rates and durations ---

TEST(SceneValues, ControlRateTinyIsRefused) {
  expect_refused("grasp_cube.yaml", {"task.control_rate_hz=1e-300"},
                 "task.control_rate_hz: expected a number in [1, 100000], got 1e-300");
}

TEST(SceneValues, ControlRateBelowOneHertzIsRefused) {
  expect_refused("grasp_cube.yaml", {"task.control_rate_hz=0.001"},
                 "task.control_rate_hz: expected a number in [1, 100000], got 0.001");
}

TEST(SceneValues, ControlRateAboveRangeIsRefused) {
  expect_refused("grasp_cube.yaml", {"task.control_rate_hz=1e6", "physics.rate_hz=1e6"},
                 "task.control_rate_hz: expected a number in [1, 100000], got 1e+06");
}

TEST(SceneValues, PhysicsRateAboveRangeIsRefused) {
  expect_refused("grasp_cube.yaml", {"physics.rate_hz=1e9"}, "physics.rate_hz: expected a number in (0, 1e+06], got 1e+09");
}

TEST(SceneValues, SceneDurationIsBounded) {
  expect_refused("grasp_cube.yaml", {"duration_s=1e12"}, "duration_s: expected a number in (0, 86400], got 1e+12");
}

TEST(SceneValues, PhaseTimeoutIsBounded) {
  expect_refused("grasp_cube.yaml", {"task.phases.Hold.timeout_s=1e300"},
                 "task.phases.Hold.timeout_s: expected a number in (0, 86400], got 1e+300");
}

TEST(SceneValues, TrajectoryDurationIsBounded) {
  expect_refused("grasp_cube.yaml", {"task.phases.Close.trajectory.duration_s=1e300"},
                 "task.phases.Close.trajectory.duration_s: expected a number in (0, 86400], got 1e+300");
}

TEST(SceneValues, EnergyWindowIsBounded) {
  expect_refused("event_detection/carry.yaml", {"task.features.force_n_energy.window_s=1e12"},
                 "task.features.force_n_energy.window_s: expected a number in (0, 10], got 1e+12");
}

TEST(SceneValues, HugeShapeIsRefused) {
  expect_refused("grasp_cube.yaml", {"objects.object.shape={type: sphere, radius: 1e30}"},
                 "objects.object.shape.radius: expected a number in (0, 100], got 1e+30");
  expect_refused("grasp_cube.yaml", {"objects.object.shape.size=[0.04, 1e30, 0.04]"},
                 "objects.object.shape.size: expected 3 numbers > 0 and <= 100 m, got 1e+30");
}

TEST(SceneValues, ControlRateInsideRangeIsAccepted) {
  const LoadedScene s = load("grasp_cube.yaml", {"task.control_rate_hz=500", "physics.rate_hz=4000"});
  EXPECT_TRUE(s.ok()) << joined(errors(s));
}

// --- errors of several values together point at the `--set` that gave one of them ---

TEST(SceneValues, DegenerateRampFromSetPointsAtTheSet) {
  expect_refused("acquire_lift_replace.yaml", {"task.events.contact_left.sensor.force_left.cdf.to=0.03"},
                 "<command line>:--set 1: error: task.events.contact_left.sensor.force_left.cdf.to: a ramp's `from` "
                 "and `to` must differ, got 0.03 for both (a jump is a `step`)");
}

TEST(SceneValues, DegenerateRampFromSetOnFromPointsAtTheSet) {
  expect_refused("acquire_lift_replace.yaml", {"task.events.contact_left.sensor.force_left.cdf.from=0.2"},
                 "<command line>:--set 1: error: task.events.contact_left.sensor.force_left.cdf.from: a ramp's `from` "
                 "and `to` must differ, got 0.2 for both");
}

TEST(SceneValues, DegenerateRampInTheFileNamesItsLine) {
  std::ifstream in(scene_path("acquire_lift_replace.yaml"));
  std::stringstream text;
  text << in.rdbuf();
  std::string yaml = text.str();
  const std::string from = "{feature: force_left, cdf: {type: ramp, from: 0.03, to: 0.2}}";
  const std::size_t at = yaml.find(from);
  ASSERT_NE(at, std::string::npos);
  yaml.replace(at, from.size(), "{feature: force_left, cdf: {type: ramp, from: 0.2, to: 0.2}}");
  LoadOptions o;
  const LoadedScene s = load_scene_string(yaml, "alr.yaml", DEXPHASE_SCENES_DIR, o);
  const Strings e = errors(s);
  ASSERT_EQ(e.size(), 1u) << joined(e);
  const auto line = 1 + std::count(yaml.begin(), yaml.begin() + static_cast<std::ptrdiff_t>(at), '\n');
  EXPECT_EQ(e[0].rfind("alr.yaml:" + std::to_string(line) + ":", 0), 0u) << e[0];
  EXPECT_NE(e[0].find("cdf.to: a ramp's `from` and `to` must differ"), std::string::npos) << e[0];
}

// --- what only running the task used to refuse ---

TEST(SceneValues, MisspelledReactionIsRefused) {
  expect_refused("suites/constraints.yaml",
                 {"task.phases.Move.constraints.probe={name: imp, type: impedance_force, soft: 1.0, reaction: hodl}"},
                 "<command line>:--set 1: error: task.phases.Move.constraints.imp.reaction: expected one of none, "
                 "hold, back_off, got \"hodl\"");
}

TEST(SceneValues, UnknownObstacleIsRefused) {
  expect_refused("obstacles.yaml",
                 {"task.features=[{name: c, type: link_clearance, finger: left, obstacle: nope}]"},
                 "task.features.c.obstacle: unknown obstacle `nope`; the scene's obstacles are plate_front, plate_back, "
                 "post_left, post_right, bar, sweeper, table");
}

TEST(SceneValues, ObstacleNamedTableBesideTheTableIsRefused) {
  expect_refused("obstacles.yaml", {"obstacles.bar.name=table"},
                 "<command line>:--set 1: error: obstacles.table.name: the obstacle name `table` is taken by the scene's table; choose another name");
}

TEST(SceneValues, PhaseWithFingersAndNoLawIsRefused) {
  std::ifstream in(scene_path("grasp_cube.yaml"));
  std::stringstream text;
  text << in.rdbuf();
  std::string yaml = text.str();
  const std::string law = "      law: {type: relax}\n";
  const std::size_t at = yaml.find(law);
  ASSERT_NE(at, std::string::npos);
  yaml.erase(at, law.size());
  LoadOptions o;
  o.registry = &Registry::builtin();
  const LoadedScene s = load_scene_string(yaml, "grasp.yaml", DEXPHASE_SCENES_DIR, o);
  const Strings e = errors(s);
  ASSERT_EQ(e.size(), 1u) << joined(e);
  EXPECT_NE(e[0].find("task.phases.Relax.law: an action phase that commands fingers needs a control law"),
            std::string::npos)
      << e[0];
}

// a constraint on the built-in `time_in_phase` checks, and so it must compile
TEST(SceneValues, ConstraintOnTimeInPhaseCompiles) {
  const LoadedScene s = load("suites/constraints.yaml",
                             {"task.phases.Move.constraints.probe={name: slow, type: feature, feature: time_in_phase, "
                              "hard: 0.5, event: limit_hit}"});
  ASSERT_TRUE(s.ok()) << joined(errors(s));
  ASSERT_TRUE(s.hand);
  SensorLayout layout;
  layout.dof = s.hand->dof();
  layout.fingers = static_cast<int>(s.hand->fingers().size());
  try {
    Executive exec(s.spec.task, *s.hand, layout);
    SUCCEED();
  } catch (const LoadError& e) {
    ADD_FAILURE() << "check accepted, compile refused:\n" << e.diagnostics().str();
  }
}


// --- names become signals.csv columns, --set path segments and file names ---

TEST(SceneNames, ACommaInAnObjectNameIsRefused) {
  // a comma would split the object's signals.csv columns
  expect_refused("grasp_cube.yaml", {"objects.object.name=a,b"},
                 "objects.a,b.name: `a,b` cannot be a name (character 2 is `,`): expected 1 to 64 letters");
}

TEST(SceneNames, ADotInAPhaseNameIsRefused) {
  // a dot could not be addressed by --set task.phases.NAME...
  expect_refused("grasp_cube.yaml", {"task.phases.Close.name=Clo.se"}, "`Clo.se` cannot be a name (character 4 is `.`)");
}

TEST(SceneNames, PathLikeAndControlCharacterNamesAreRefused) {
  expect_refused("grasp_cube.yaml", {"name=.."}, "name: `..` cannot be a name (character 1 is `.`)");
  expect_refused("grasp_cube.yaml", {"name=a/b"}, "name: `a/b` cannot be a name (character 2 is `/`)");
  expect_refused("grasp_cube.yaml", {"name=\"a\\tb\""}, "name: `a?b` cannot be a name (character 2 is \\x09)");
  expect_refused("grasp_cube.yaml", {"name=" + std::string(65, 'x')}, "is 65 characters long, more than 64");
  expect_refused("grasp_cube.yaml", {"name=-a"}, "character 1 is `-`");
}

TEST(SceneNames, ShippedNamesAreAccepted) {
  EXPECT_EQ(name_problem("contact_left"), "");
  EXPECT_EQ(name_problem("Lift-2"), "");
  EXPECT_EQ(name_problem(std::string(64, 'a')), "");
}

}  // namespace
}  // namespace dexphase::control
