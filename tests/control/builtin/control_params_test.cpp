// Every Cartesian, force and object plugin refuses bad params with a message that names
// the element and says what was expected: unknown fingers, wrong vector sizes, negative
// gains, a part put on a law of the wrong space.
#include <gtest/gtest.h>

#include "dexphase/control/core/registry.hpp"
#include "support/task_builder.hpp"

namespace dexphase::testing {
namespace {

struct Case {
  const char* name;
  const char* kind;  // law, trajectory, alert, startup, feature
  std::vector<std::string> fingers;
  const char* law;   // the phase's law (for law cases: the law under test)
  const char* yaml;  // the part under test (unused for law cases)
  const char* path;
  const char* message;
};

// Builds the case's part; returns the diagnostics and whether a part was built.
std::pair<Diagnostics, bool> build(const Case& c) {
  const HandModel& hand = two_finger_hand();
  PhaseSpec phase;
  phase.name = "P";
  phase.fingers = c.fingers;
  phase.law = plugin(c.law, "task.phases.P.law");
  BuildContext ctx(hand);
  for (const auto& f : c.fingers) ctx.fingers.push_back(hand.finger_index(f));
  ctx.dofs = dofs_of(hand, ctx.fingers);
  ctx.phase = &phase;
  Diagnostics d;
  const Registry& reg = Registry::builtin();
  const std::string kind = c.kind;
  if (kind == "law") return {d, reg.make_law(phase.law, ctx, d) != nullptr};
  if (kind == "feature") {
    BuildContext fctx(hand);
    return {d, reg.make_feature(plugin(c.yaml, "task.features.x"), fctx, d) != nullptr};
  }
  auto law = reg.make_law(phase.law, ctx, d);
  if (!law) {
    ADD_FAILURE() << "the phase's law did not build: " << d.str();
    return {d, false};
  }
  ctx.law_motion_size = law->motion_size();
  ctx.law_force_size = law->force_size();
  if (kind == "trajectory") return {d, reg.make_trajectory(plugin(c.yaml, "task.phases.P.trajectory"), ctx, d) != nullptr};
  if (kind == "alert") return {d, reg.make_alert_action(plugin(c.yaml, "task.phases.P.alerts.e"), ctx, d) != nullptr};
  return {d, reg.make_startup_action(plugin(c.yaml, "task.phases.P.startup"), ctx, d) != nullptr};
}

const std::vector<std::string> L = {"left"};
const std::vector<std::string> LR = {"left", "right"};
constexpr const char* kCart = "{type: cartesian_impedance}";
constexpr const char* kForce = "{type: normal_force}";
constexpr const char* kObject = "{type: object_impedance}";
constexpr const char* kJoint = "{type: joint_impedance}";

const Case kCases[] = {
    // laws
    {"stiffness_size", "law", L, "{type: cartesian_impedance, stiffness: [1, 2]}", "", "task.phases.P.law.stiffness",
     "expected a list of 3 numbers, got 2"},
    {"negative_damping", "law", L, "{type: cartesian_impedance, damping: -1}", "", "task.phases.P.law.damping",
     "expected a number >= 0, got -1"},
    {"negative_stiffness_entry", "law", L, "{type: cartesian_impedance, stiffness: [100, -5, 100]}", "",
     "task.phases.P.law.stiffness", "expected numbers >= 0, got -5"},
    {"toward_unknown_finger", "law", L, "{type: normal_force, toward: thumb}", "", "task.phases.P.law.toward",
     "unknown finger `thumb`; the hand's fingers are left, right"},
    {"toward_own_finger", "law", L, "{type: normal_force, toward: left}", "", "task.phases.P.law.toward",
     "finger `left` is commanded by this phase; name another finger or `centroid`"},
    {"toward_centroid_one_finger", "law", L, "{type: normal_force, toward: centroid}", "", "task.phases.P.law.toward",
     "`toward: centroid` needs two or more fingers in the phase"},
    {"zero_normal", "law", L, "{type: normal_force, normal: [0, 0, 0]}", "", "task.phases.P.law.normal",
     "the normal must not be zero"},
    {"normal_word", "law", L, "{type: normal_force, normal: up}", "", "task.phases.P.law.normal",
     "expected `auto`, [x, y, z] or a map {finger: [x, y, z]}, got \"up\""},
    {"normal_map_missing_finger", "law", LR, "{type: normal_force, normal: {left: [1, 0, 0]}}", "",
     "task.phases.P.law.normal", "no normal for finger `right`"},
    {"negative_kf", "law", L, "{type: normal_force, kf: -1}", "", "task.phases.P.law.kf",
     "expected a number >= 0, got -1"},
    {"zero_max_force", "law", L, "{type: normal_force, max_force_n: 0}", "", "task.phases.P.law.max_force_n",
     "expected a number > 0, got 0"},
    {"object_one_finger", "law", L, kObject, "", "task.phases.P.law",
     "object_impedance needs two or more fingers holding the object; this phase has 1"},
    {"negative_squeeze", "law", LR, "{type: object_impedance, squeeze_n: -2}", "", "task.phases.P.law.squeeze_n",
     "expected a number >= 0, got -2"},
    {"negative_rot_stiffness", "law", LR, "{type: object_impedance, rot_stiffness: -0.1}", "",
     "task.phases.P.law.rot_stiffness", "expected a number >= 0, got -0.1"},
    {"misspelt_key", "law", LR, "{type: object_impedance, stifness: 100}", "", "task.phases.P.law.stifness",
     "unknown key `stifness`; did you mean `stiffness`?"},
    // trajectories
    {"target_unknown_finger", "trajectory", L, kCart, "{type: min_jerk_tip, duration_s: 1, target: {thumb: [0, 0, 0]}}",
     "task.phases.P.trajectory.target.thumb", "unknown finger `thumb`; the hand's fingers are left, right"},
    {"target_finger_not_owned", "trajectory", L, kCart,
     "{type: min_jerk_tip, duration_s: 1, target: {right: [0, 0, 0]}}", "task.phases.P.trajectory.target.right",
     "finger `right` is not commanded by this phase (its fingers: left)"},
    {"target_size", "trajectory", L, kCart, "{type: min_jerk_tip, duration_s: 1, target: {left: [0, 0]}}",
     "task.phases.P.trajectory.target.left", "expected a list of 3 numbers [x, y, z] (m), got 2 items"},
    {"tip_trajectory_on_joint_law", "trajectory", L, kJoint, "{type: min_jerk_tip, duration_s: 1, offset: [0, 0, 1]}",
     "task.phases.P.trajectory",
     "min_jerk_tip needs a fingertip law (cartesian_impedance, normal_force); this phase's law is `joint_impedance`"},
    {"target_and_offset", "trajectory", L, kCart,
     "{type: min_jerk_tip, duration_s: 1, target: {left: [0, 0, 0]}, offset: [0, 0, 1]}", "task.phases.P.trajectory",
     "give either `target` or `offset`, not both"},
    {"negative_duration", "trajectory", L, kCart, "{type: min_jerk_tip, duration_s: -1, offset: [0, 0, 1]}",
     "task.phases.P.trajectory.duration_s", "expected a number in (0, 86400], got -1"},
    {"object_offset_size", "trajectory", LR, kObject, "{type: object_min_jerk, duration_s: 1, offset: [0, 0]}",
     "task.phases.P.trajectory.offset", "expected a list of 3 numbers, got 2"},
    {"object_trajectory_on_tips", "trajectory", LR, kCart, "{type: object_min_jerk, duration_s: 1, offset: [0, 0, 1]}",
     "task.phases.P.trajectory",
     "object_min_jerk needs an object law (object_impedance); this phase's law is `cartesian_impedance`"},
    {"velocity_missing", "trajectory", LR, kObject, "{type: object_constant_velocity}", "task.phases.P.trajectory",
     "missing required key `velocity` (m/s, [vx, vy, vz])"},
    {"schedule_times", "trajectory", L, kCart,
     "{type: min_jerk_tip, duration_s: 1, offset: [0, 0, 1], gain_schedule: [{t: 0.1, scale: 1}, {t: 0.05, scale: 0.5}]}",
     "task.phases.P.trajectory.gain_schedule.1.t", "times must increase: t = 0.05 s follows t = 0.1 s"},
    {"schedule_negative_scale", "trajectory", L, kCart,
     "{type: min_jerk_tip, duration_s: 1, offset: [0, 0, 1], gain_schedule: [{t: 0, scale: -1}]}",
     "task.phases.P.trajectory.gain_schedule.0.scale", "expected a number >= 0, got -1"},
    {"schedule_unknown_key", "trajectory", L, kCart,
     "{type: hold_with_gains, gain_schedule: [{t: 0, scale: 1, gain: 2}]}", "task.phases.P.trajectory.gain_schedule.0.gain",
     "unknown key `gain`"},
    {"force_ramp_on_joint_law", "trajectory", L, kJoint, "{type: force_ramp, duration_s: 1, to_n: 2}",
     "task.phases.P.trajectory",
     "force_ramp ramps the law's force setpoint, and this phase's law (`joint_impedance`) has none; use "
     "normal_force, object_impedance or cartesian_impedance"},
    {"force_ramp_size", "trajectory", L, kForce, "{type: force_ramp, duration_s: 1, to_n: [1, 2]}",
     "task.phases.P.trajectory.to_n", "expected a list of 1 numbers, got 2"},
    {"force_ramp_missing_to", "trajectory", L, kForce, "{type: force_ramp, duration_s: 1}", "task.phases.P.trajectory",
     "missing required key `to_n` (N)"},
    // actions
    {"negative_speed", "alert", L, kCart, "{type: approach_velocity, speed_m_per_s: -0.1}",
     "task.phases.P.alerts.e.speed_m_per_s", "expected a number > 0, got -0.1"},
    {"missing_speed", "alert", L, kCart, "{type: approach_velocity}", "task.phases.P.alerts.e",
     "missing required key `speed_m_per_s` (a number > 0)"},
    {"approach_on_joint_law", "alert", L, kJoint, "{type: approach_velocity, speed_m_per_s: 0.01}",
     "task.phases.P.alerts.e",
     "approach_velocity needs a fingertip law (cartesian_impedance, normal_force) or an object law "
     "(object_impedance); this phase's law is `joint_impedance`"},
    {"approach_zero_direction", "alert", L, kCart,
     "{type: approach_velocity, speed_m_per_s: 0.01, direction: [0, 0, 0]}", "task.phases.P.alerts.e.direction",
     "the direction must not be zero"},
    {"halt_on_force_law", "startup", L, kForce, "{type: halt_inside, duration_s: 0.1, force_n: 1}",
     "task.phases.P.startup",
     "halt_inside moves an impedance setpoint; a normal_force phase ramps its force with the `force_ramp` startup "
     "instead"},
    {"halt_zero_direction", "startup", L, kCart, "{type: halt_inside, duration_s: 0.1, force_n: 1, direction: [0, 0, 0]}",
     "task.phases.P.startup.direction", "the direction must not be zero"},
    {"halt_direction_word", "startup", L, kCart, "{type: halt_inside, duration_s: 0.1, force_n: 1, direction: normal}",
     "task.phases.P.startup.direction", "expected one of auto, motion, got \"normal\""},
    {"halt_negative_stiffness", "startup", L, kCart,
     "{type: halt_inside, duration_s: 0.1, force_n: 1, stiffness: -5}", "task.phases.P.startup.stiffness",
     "expected a number > 0, got -5"},
    {"halt_negative_force", "startup", L, kCart, "{type: halt_inside, duration_s: 0.1, force_n: -1}",
     "task.phases.P.startup.force_n", "expected a number >= 0, got -1"},
    {"startup_ramp_on_joint_law", "startup", L, kJoint, "{type: force_ramp, duration_s: 0.1, to_n: 1}",
     "task.phases.P.startup",
     "force_ramp ramps the law's force setpoint, and this phase's law (`joint_impedance`) has none; use "
     "normal_force, object_impedance or cartesian_impedance"},
    // features
    {"feature_unknown_finger", "feature", {}, kCart, "{type: force_error, finger: thumb}", "task.features.x.finger",
     "unknown finger `thumb`; the hand's fingers are left, right"},
    {"feature_missing_finger", "feature", {}, kCart, "{type: position_error}", "task.features.x",
     "missing required key `finger`"},
    {"contact_threshold", "feature", {}, kCart, "{type: in_contact, finger: left, threshold_n: -1}",
     "task.features.x.threshold_n", "expected a number > 0, got -1"},
};

class BadParams : public ::testing::TestWithParam<Case> {};

TEST_P(BadParams, AreRefusedWithAClearMessage) {
  const Case& c = GetParam();
  const auto [d, built] = build(c);
  EXPECT_FALSE(built);
  bool found = false;
  for (const Diagnostic& item : d.items())
    found |= item.severity == Severity::kError && item.path == c.path && item.message == c.message;
  EXPECT_TRUE(found) << "expected: " << c.path << ": " << c.message << "\ngot:\n" << d.str();
}

INSTANTIATE_TEST_SUITE_P(Cartesian, BadParams, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<Case>& p) { return std::string(p.param.name); });

TEST(GoodParams, EveryNewTypeBuildsWithItsDefaults) {
  const Case ok[] = {
      {"cart", "law", L, kCart, "", "", ""},
      {"force", "law", L, kForce, "", "", ""},
      {"object", "law", LR, kObject, "", "", ""},
      {"mjt", "trajectory", L, kCart, "{type: min_jerk_tip, duration_s: 1, offset: [0, 0, 0.01]}", "", ""},
      {"omj", "trajectory", LR, kObject, "{type: object_min_jerk, duration_s: 1, target: [0, 0, -0.1]}", "", ""},
      {"cvt", "trajectory", L, kForce, "{type: constant_velocity_tip, velocity: [0, 0, 0.01]}", "", ""},
      {"ocv", "trajectory", LR, kObject, "{type: object_constant_velocity, velocity: [0, 0, 0.01]}", "", ""},
      {"ramp", "trajectory", LR, kObject, "{type: force_ramp, duration_s: 1, to_n: 2}", "", ""},
      {"hwg", "trajectory", L, kJoint, "{type: hold_with_gains, gain_schedule: [{t: 0, scale: 1}]}", "", ""},
      {"av", "alert", LR, kObject, "{type: approach_velocity, speed_m_per_s: 0.01, blend_s: 0.05}", "", ""},
      {"hi", "startup", L, kCart, "{type: halt_inside, duration_s: 0.1, force_n: 1, direction: motion}", "", ""},
      {"fr", "startup", L, kForce, "{type: force_ramp, duration_s: 0.1, from_n: 0, to_n: 1}", "", ""},
      {"cos", "feature", {}, kCart, "{type: commanded_object_speed}", "", ""},
      {"coa", "feature", {}, kCart, "{type: commanded_object_acceleration}", "", ""},
      {"ic", "feature", {}, kCart, "{type: in_contact, finger: right}", "", ""},
  };
  for (const Case& c : ok) {
    const auto [d, built] = build(c);
    EXPECT_TRUE(built) << c.name << ":\n" << d.str();
    EXPECT_FALSE(d.has_errors()) << c.name;
  }
}

}  // namespace
}  // namespace dexphase::testing
