// The scene format's keys as SceneSpec::visit declares them (spec/fields.hpp): the loader
// reads every declared struct through the declaration (unknown keys are errors with a
// suggestion), `--set` reaches every declared path, even in a map the file leaves out,
// and refuses a path the declaration does not know, naming the close one.
#include <gtest/gtest.h>

#include <algorithm>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

#include "dexphase/control/spec/fields.hpp"
#include "dexphase/control/spec/scene_loader.hpp"

namespace dexphase::control {
namespace {

using Strings = std::vector<std::string>;

// 9 lines, no physics, sensors or table
const std::string kScene = R"(hand: {urdf: ../hands/two_finger.urdf}
task:
  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: A, phases: [A]}
    - {name: A, fingers: [left], law: {type: relax}, outcome: success}
)";

// two managers, either of which may be the root (the other is then left out of the task)
const std::string kTwoRoots = kScene + R"(    - name: Main
      type: manager
      chains:
        - {name: other, entry: B, phases: [B]}
    - {name: B, fingers: [left], law: {type: relax}, outcome: success}
)";

LoadedScene load(const std::string& text, const Strings& sets = {}) {
  LoadOptions o;
  o.load_hand = false;
  for (const auto& s : sets) o.overrides.push_back(parse_override(s));
  return load_scene_string(text, "test.yaml", DEXPHASE_SCENES_DIR "/examples", o);
}

Strings errors(const LoadedScene& s) {
  Strings out;
  for (const auto& d : s.diagnostics.items())
    if (d.severity == Severity::kError) out.push_back(d.str());
  return out;
}

std::string yaml_of(double v) {
  std::ostringstream os;
  os << std::setprecision(17) << v;
  return os.str();
}
std::string yaml_of(int v) { return std::to_string(v); }
std::string yaml_of(std::uint64_t v) { return std::to_string(v); }
std::string yaml_of(const std::string& v) { return v; }
std::string yaml_of(const Eigen::Vector3d& v) {
  return "[" + yaml_of(v[0]) + ", " + yaml_of(v[1]) + ", " + yaml_of(v[2]) + "]";
}

// a value other than `v` that its range admits
double changed(double v, const Range& r) {
  double out = v != 0.0 ? 2.0 * v : 0.25;
  if (r.max && out > *r.max) out = *r.max;
  return out;
}
int changed(int v, const Range& r) {
  int out = v + 3;
  if (r.max && out > *r.max) out = static_cast<int>(*r.max);
  return out;
}
std::uint64_t changed(std::uint64_t v, const Range&) { return v + 7; }
Eigen::Vector3d changed(const Eigen::Vector3d& v, const Range&) { return v + Eigen::Vector3d(0.5, 0.25, -0.125); }

// The value at declared path `target`, as YAML; with `change`, first changed to another
// valid value (strings: `text`).
class AtPath {
 public:
  AtPath(std::string target, bool change, std::string text = "A")
      : target_(std::move(target)), change_(change), text_(std::move(text)) {}

  std::string value;
  bool found = false;

  template <class T>
  void operator()(const std::string& key, T& field, const char*, Range range = {}) {
    if (join(key) != target_) return;
    if (change_) field = changed(field, range);
    value = yaml_of(field);
    found = true;
  }
  void operator()(const std::string& key, std::string& field, const char*) {
    if (join(key) != target_) return;
    if (change_) field = text_;
    value = yaml_of(field);
    found = true;
  }
  template <class F>
  void group(const std::string& key, F&& declare) {
    const std::string saved = prefix_;
    prefix_ = join(key);
    declare(*this);
    prefix_ = saved;
  }
  template <class T>
  void nested(const std::string& key, T& member) {
    group(key, [&](AtPath& g) { member.visit(g); });
  }
  void section(const std::string&) {}

 private:
  std::string join(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  std::string target_, prefix_;
  bool change_;
  std::string text_;
};

FieldPaths declared() {
  FieldPaths p;
  SceneSpec s;
  s.visit(p);
  return p;
}

TEST(SpecFields, DeclarationCoversTheSceneLevelStructs) {
  const FieldPaths p = declared();
  for (const char* path : {"duration_s", "hand.base.position", "hand.base.rpy", "hand.fingertip.friction",
                           "hand.fingertip.spinning_friction", "sensors.encoder.resolution", "sensors.skin_accel.rate_hz",
                           "sensors.stress_rate.contact_area", "physics.rate_hz", "physics.gravity", "physics.seed",
                           "physics.command_delay_periods", "task.root", "task.safe_phase", "task.control_rate_hz"})
    EXPECT_NE(std::find(p.fields.begin(), p.fields.end(), path), p.fields.end()) << path;
  for (const char* path : {"name", "hand.urdf", "hand.fingers", "hand.initial_q", "hand.fingertip.contact", "objects",
                           "table", "task.phases"})
    EXPECT_NE(std::find(p.sections.begin(), p.sections.end(), path), p.sections.end()) << path;
  EXPECT_EQ(p.fields.size(), 24u);
}

// the diagnostics a --set is blamed for
Strings at_override(const LoadedScene& s) {
  Strings out;
  for (const auto& d : s.diagnostics.items())
    if (d.loc.file.rfind("<command line>", 0) == 0) out.push_back(d.str());
  return out;
}

TEST(SpecFields, EverySetPathRoundTrips) {
  for (const std::string& path : declared().fields) {
    SceneSpec want;
    AtPath set(path, true, path == "task.root" ? "Main" : "A");
    want.visit(set);
    ASSERT_TRUE(set.found) << path;
    const LoadedScene s = load(kTwoRoots, {path + "=" + set.value});
    EXPECT_EQ(at_override(s), Strings{}) << path << "=" << set.value;
    SceneSpec got = s.spec;
    AtPath get(path, false);
    got.visit(get);
    EXPECT_EQ(get.value, set.value) << path;
    SceneSpec def;
    AtPath get_def(path, false);
    def.visit(get_def);
    EXPECT_NE(get.value, get_def.value) << path << ": the test value is the default";
  }
}

TEST(SpecFields, UnknownKeysOfDeclaredStructsSuggestTheKey) {
  const LoadedScene s = load(kScene + R"(physics: {rate_hz: 2000, solver_iteration: 5}
sensors:
  encoder: {resolutin: 1.0e-5}
  skin_accel: {rate_hz: 4000, gian: 2}
  tip_forc: {noise: 0.1}
)");
  EXPECT_EQ(errors(s),
            (Strings{"test.yaml:11:13: error: sensors.encoder.resolutin: unknown key `resolutin`; did you mean "
                     "`resolution`?",
                     "test.yaml:12:31: error: sensors.skin_accel.gian: unknown key `gian`; did you mean `gain`?",
                     "test.yaml:13:3: error: sensors.tip_forc: unknown key `tip_forc`; did you mean `tip_force`?",
                     "test.yaml:9:26: error: physics.solver_iteration: unknown key `solver_iteration`; did you mean "
                     "`solver_iterations`?"}));
  const std::string hand = R"(hand: {urdf: ../hands/two_finger.urdf, fingertip: {frictoin: 1}, bse: {position: [0, 0, 1]}}
)";
  EXPECT_EQ(errors(load(hand + kScene.substr(kScene.find('\n') + 1) + "  control_rate: 500\n")),
            (Strings{"test.yaml:1:52: error: hand.fingertip.frictoin: unknown key `frictoin`; did you mean `friction`?",
                     "test.yaml:1:66: error: hand.bse: unknown key `bse`; did you mean `base`?",
                     "test.yaml:9:3: error: task.control_rate: unknown key `control_rate`; did you mean "
                     "`control_rate_hz`?"}));
}

TEST(SpecFields, SetOfAnUndeclaredPathNamesTheCloseOne) {
  EXPECT_EQ(errors(load(kScene, {"physics.rate_hzz=2000", "hand.urdff=x.urdf", "sensors.encodr.noise=1",
                                 "task.control_rate=500", "durations=3"})),
            (Strings{"<command line>:--set 1: error: physics.rate_hzz: unknown path: `physics.rate_hzz` is not an "
                     "element of the scene format; did you mean `physics.rate_hz`?",
                     "<command line>:--set 2: error: hand.urdff: unknown path: `hand.urdff` is not an element of the "
                     "scene format; did you mean `hand.urdf`?",
                     "<command line>:--set 3: error: sensors.encodr.noise: unknown path: `sensors.encodr.noise` is "
                     "not an element of the scene format; did you mean `sensors.encoder.noise`?",
                     "<command line>:--set 4: error: task.control_rate: unknown path: `task.control_rate` is not an "
                     "element of the scene format; did you mean `task.control_rate_hz`?",
                     "<command line>:--set 5: error: durations: unknown path: `durations` is not an element of the "
                     "scene format; did you mean `duration_s`?"}));
}

TEST(SpecFields, SetReachesADeclaredFieldInAMapTheFileLeavesOut) {
  const LoadedScene s = load(kScene, {"physics.seed=42", "sensors.tip_force.noise=0.5", "hand.fingertip.friction=0.7"});
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  EXPECT_EQ(s.spec.physics.seed, 42u);
  EXPECT_EQ(s.spec.sensors.tip_force_noise_n, 0.5);
  EXPECT_EQ(s.spec.hand.fingertip_friction, 0.7);
  // a bad value there is still reported at the override
  EXPECT_EQ(errors(load(kScene, {"physics.solver_iterations=0"})),
            (Strings{"<command line>:--set 1: error: physics.solver_iterations: expected a number >= 1, got 0"}));
}

}  // namespace
}  // namespace dexphase::control
