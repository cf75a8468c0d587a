// Plugin type manifests: the one declaration of a type's parameters. Loading and `check`
// reject a key the manifest does not declare and a missing required one; the keys common
// to a kind (a constraint's `reaction`) are declared once; the geometry capability finds
// the parts that read the geometry; --list-types and docs/scene-format.md print the same
// manifests.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "dexphase/control/core/registry.hpp"
#include "dexphase/control/model/geometry_check.hpp"
#include "dexphase/control/spec/scene_loader.hpp"
#include "dexphase/control/spec/task_check.hpp"

namespace dexphase::control {
namespace {

using Strings = std::vector<std::string>;
const std::string kExamples = std::string(DEXPHASE_SCENES_DIR) + "/examples";

class Zero final : public Feature {
 public:
  double update(const DataManager&) override { return 0.0; }
};

// A registry with `probe`: a feature whose factory reads none of its params (so only the
// manifest can know `gain`), counting its calls.
struct Probe {
  Registry registry = Registry::builtin();
  int built = 0;
  Probe() {
    Manifest m{{param::required_number("gain", "N", Range::positive_only(), "a gain"),
                param::number("offset", "N", Range::any(), "0", "an offset")}};
    registry.add_feature("probe", {FeatureKind::kSensor,
                                   [this](YamlReader&, const BuildContext&) -> std::unique_ptr<Feature> {
                                     ++built;
                                     return std::make_unique<Zero>();
                                   },
                                   "a test feature", m});
  }
};

// A scene with the hand whose task has one feature, written on line 4 of "test.yaml".
LoadedScene load_feature(const std::string& feature, const Registry& registry) {
  LoadOptions o;
  o.registry = &registry;
  const std::string task = "hand: {urdf: ../hands/two_finger.urdf}\ntask:\n  features:\n    - " + feature + R"(
  events:
    - {name: e, sensor: [{feature: f, cdf: {type: step, at: 1}}]}
  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: A, phases: [A, B]}
    - name: A
      exits: {e: B}
    - name: B
      outcome: success
)";
  return load_scene_string(task, "test.yaml", kExamples, o);
}

Strings errors(const Diagnostics& d) {
  Strings out;
  for (const auto& item : d.items())
    if (item.severity == Severity::kError) out.push_back(item.str());
  return out;
}

TEST(Manifest, AKeyTheManifestDoesNotDeclareIsRejectedWithTheNearestDeclaredOne) {
  Probe p;
  const LoadedScene s = load_feature("{name: f, type: probe, gain: 2, ofset: 1}", p.registry);
  EXPECT_EQ(errors(s.diagnostics),
            (Strings{"test.yaml:4:39: error: task.features.f.ofset: unknown key `ofset`; did you mean `offset`?"}));
}

TEST(Manifest, DeclaredKeysAreAcceptedThoughTheFactoryDoesNotReadThem) {
  Probe p;
  const LoadedScene s = load_feature("{name: f, type: probe, gain: 2, offset: 1}", p.registry);
  EXPECT_TRUE(errors(s.diagnostics).empty()) << s.diagnostics.str();
  EXPECT_GE(p.built, 1);
}

TEST(Manifest, AMissingRequiredKeyIsAnErrorAndTheFactoryIsNotCalled) {
  Probe p;
  const LoadedScene s = load_feature("{name: f, type: probe, offset: 1}", p.registry);
  EXPECT_EQ(errors(s.diagnostics),
            (Strings{"test.yaml:4:7: error: task.features.f: missing required key `gain` (a number > 0)"}));
  EXPECT_EQ(p.built, 0);
}

TEST(Manifest, ABuiltInTypesUndeclaredKeyNamesTheKeyAndSuggestsTheParam) {
  const LoadedScene s = load_feature("{name: f, type: force_component, finger: left, axsi: x}", Registry::builtin());
  EXPECT_EQ(errors(s.diagnostics),
            (Strings{"test.yaml:4:54: error: task.features.f.axsi: unknown key `axsi`; did you mean `axis`?"}));
}

template <class Type>
bool has_manifest(const Type* t) {
  return t != nullptr && t->manifest.has_value();
}

TEST(Manifest, EveryBuiltInTypeHasAManifest) {
  const Registry& r = Registry::builtin();
  for (const auto& t : r.feature_types()) EXPECT_TRUE(has_manifest(r.feature(t))) << "feature " << t;
  for (const auto& t : r.law_types()) EXPECT_TRUE(has_manifest(r.law(t))) << "law " << t;
  for (const auto& t : r.trajectory_types()) EXPECT_TRUE(has_manifest(r.trajectory(t))) << "trajectory " << t;
  for (const auto& t : r.alert_action_types()) EXPECT_TRUE(has_manifest(r.alert_action(t))) << "alert " << t;
  for (const auto& t : r.startup_action_types()) EXPECT_TRUE(has_manifest(r.startup_action(t))) << "startup " << t;
  for (const auto& t : r.constraint_types()) EXPECT_TRUE(has_manifest(r.constraint(t))) << "constraint " << t;
}

// A constraint's `reaction` is declared once, with the keys every constraint takes; the
// task checker checks a task built in code against it (the reader is not there to).
TEST(Manifest, ABadReactionFailsTheCheckOfATaskBuiltInCode) {
  const ParamDecl* reaction = Registry::constraint_common().param("reaction");
  ASSERT_NE(reaction, nullptr);
  EXPECT_EQ(reaction->choices, (Strings{"none", "hold", "back_off"}));
  EXPECT_EQ(reaction->def, "back_off");

  LoadOptions o;
  o.load_hand = false;
  const LoadedScene s = load_scene_string(R"(hand: {urdf: ../hands/two_finger.urdf}
task:
  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: A, phases: [A, B]}
    - name: A
      timeout_s: 1
      exits: {timeout: B}
      constraints:
        - {name: c, type: impedance_force, soft: 1.0}
    - name: B
      outcome: success
)",
                                          "test.yaml", kExamples, o);
  ASSERT_TRUE(errors(s.diagnostics).empty()) << s.diagnostics.str();
  TaskSpec task = s.spec.task;
  task.phases[1].constraints[0].reaction = "back-off";
  Diagnostics d;
  check_task(task, nullptr, nullptr, d);
  ASSERT_EQ(errors(d).size(), 1u) << d.str();
  EXPECT_NE(errors(d)[0].find("task.phases.A.constraints.c.reaction: expected one of none, hold, back_off, got "
                              "\"back-off\""),
            std::string::npos)
      << errors(d)[0];
}

TEST(Manifest, ABadReactionInTheSceneFailsTheCheck) {
  LoadOptions o;
  const LoadedScene s = load_scene_string(R"(hand: {urdf: ../hands/two_finger.urdf}
task:
  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: A, phases: [A, B]}
    - name: A
      fingers: [left]
      law: {type: joint_impedance}
      timeout_s: 1
      exits: {timeout: B}
      constraints:
        - {name: c, type: impedance_force, soft: 1.0, reaction: freeze}
    - name: B
      outcome: success
)",
                                          "test.yaml", kExamples, o);
  EXPECT_FALSE(s.ok());
  bool named = false;
  for (const std::string& e : errors(s.diagnostics))
    named |= e.find("test.yaml:14:") == 0 && e.find(".reaction: expected one of none, hold, back_off") != std::string::npos;
  EXPECT_TRUE(named) << s.diagnostics.str();
}

TEST(Manifest, TheGeometryCapabilityFindsThePartsThatReadTheGeometry) {
  Probe p;
  TaskSpec task;
  FeatureSpec f;
  f.name = "f";
  f.impl.type = "probe";
  task.features.push_back(f);
  EXPECT_FALSE(task_uses_geometry(task, p.registry));

  Manifest reads;
  reads.reads_geometry = true;
  p.registry.add_feature("my_distance", {FeatureKind::kSensor,
                                         [](YamlReader&, const BuildContext&) -> std::unique_ptr<Feature> {
                                           return std::make_unique<Zero>();
                                         },
                                         "a user's geometric feature", reads});
  task.features[0].impl.type = "my_distance";
  EXPECT_TRUE(task_uses_geometry(task, p.registry)) << "a user's type is recognised by its manifest";
  EXPECT_FALSE(task_uses_geometry(task)) << "the built-in registry has no `my_distance`";
  task.features[0].impl.type = "link_clearance";
  EXPECT_TRUE(task_uses_geometry(task));
}

TEST(Manifest, ListTypesPrintsAKnownTypesParams) {
  const std::string text = Registry::builtin().describe_types(Registry::ListFormat::kText);
  EXPECT_NE(text.find("Features:\n"), std::string::npos) << text;
  EXPECT_NE(text.find("  force_component (sensor, per finger): one axis of a fingertip force, tip frame (N)\n"
                      "    finger: a finger of the hand; required; the finger it reads\n"
                      "    axis: one of x, y, z; default z; the axis of the tip frame\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("    reaction: one of none, hold, back_off; default back_off;"), std::string::npos) << text;
  EXPECT_NE(text.find("  link_clearance (per finger, reads the geometry): "), std::string::npos) << text;
  EXPECT_NE(text.find("    duration_s: a number in (0, 86400], s; required;"), std::string::npos) << text;
}

// docs/scene-format.md's table of plugin types is `dexphase check --list-types --format
// markdown`: this fails when the doc and the manifests differ (regenerate the doc's block
// with that command).
TEST(Manifest, TheSceneFormatDocsTypeTablesAreTheManifests) {
  const std::string path = std::string(DEXPHASE_SOURCE_DIR) + "/docs/scene-format.md";
  std::ifstream in(path);
  ASSERT_TRUE(in) << path;
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  const std::string begin = "<!-- BEGIN plugin types: dexphase check --list-types --format markdown -->\n";
  const std::string end = "<!-- END plugin types -->";
  const std::size_t b = doc.find(begin), e = doc.find(end);
  ASSERT_NE(b, std::string::npos) << path << " has no `" << begin << "`";
  ASSERT_NE(e, std::string::npos) << path << " has no `" << end << "`";
  ASSERT_LT(b, e);
  const std::string block = doc.substr(b + begin.size(), e - b - begin.size());
  const std::string expected = Registry::builtin().describe_types(Registry::ListFormat::kMarkdown);
  EXPECT_EQ(block, expected) << "regenerate the block of " << path
                             << " with `dexphase check --list-types --format markdown`";
}

}  // namespace
}  // namespace dexphase::control
