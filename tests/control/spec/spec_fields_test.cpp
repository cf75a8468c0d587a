// The scene format's keys as SceneSpec::visit declares them (spec/fields.hpp): the loader
// reads every declared struct through the declaration (unknown keys are errors with a
// suggestion), `--set` reaches every declared path, even in a map the file leaves out,
// and refuses a path the declaration does not know, naming the close one.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <iomanip>
#include <map>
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

// The list items AtPath walks into: by the list's declared path (`obstacles.*.waypoints`),
// the item's index (absent: the first).
using Items = std::map<std::string, std::size_t>;

// The value at declared path `target`, as YAML; with `change`, first changed to another
// valid value (strings: `text`). In a list it visits the item `items` names.
class AtPath {
 public:
  AtPath(std::string target, bool change, std::string text = "A", Items items = {})
      : target_(std::move(target)), change_(change), text_(std::move(text)), items_(std::move(items)) {}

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
  template <class T, class... Rest>
  void required(const std::string& key, T& field, const char* unit, Rest&&... range) {
    (*this)(key, field, unit, std::forward<Rest>(range)...);
  }
  template <class T>
  void optional(const std::string& key, std::optional<T>& member) {
    if (member) nested(key, *member);
  }
  template <class T>
  void list(const std::string& key, std::vector<T>& items) {
    const auto it = items_.find(join(key));
    const std::size_t i = it == items_.end() ? 0 : it->second;
    if (i < items.size()) nested(key + "." + FieldPaths::kItem, items[i]);
  }
  void section(const std::string&) {}

 private:
  std::string join(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  std::string target_, prefix_;
  bool change_;
  std::string text_;
  Items items_;
};

FieldPaths declared() {
  FieldPaths p;
  SceneSpec s;
  s.visit(p);
  return p;
}

TEST(SpecFields, DeclarationCoversTheSceneLevelStructs) {
  const FieldPaths p = declared();
  for (const char* path : {"duration_s", "hand.base.position", "hand.base.rpy", "hand.fingertip.friction", "hand.palm_link", "hand.default_density",
                           "hand.fingertip.spinning_friction", "sensors.encoder.resolution", "sensors.skin_accel.rate_hz",
                           "sensors.stress_rate.contact_area", "physics.rate_hz", "physics.gravity", "physics.seed",
                           "physics.command_delay_periods", "physics.solver_residual", "task.root", "task.safe_phase",
                           "task.control_rate_hz", "hand.mesh.max_hull_vertices", "dds.naming", "dds.namespace"})
    EXPECT_NE(std::find(p.fields.begin(), p.fields.end(), path), p.fields.end()) << path;
  for (const char* path :
       {"name", "hand.urdf", "hand.fingers", "hand.initial_q", "hand.package_path", "hand.collision", "hand.mesh.decomposition",
        "task.phases"})
    EXPECT_NE(std::find(p.sections.begin(), p.sections.end(), path), p.sections.end()) << path;
  EXPECT_EQ(p.fields.size(), 66u);
}

// the structs of objects, obstacles, disturbances, the table, the metrics and the contact
// models, whose paths need items or maps that kScene does not have
bool in_lists_or_optional_maps(const std::string& path) {
  for (const char* prefix : {"objects.", "obstacles.", "disturbances.", "table.", "metrics.", "hand.fingertip.contact."})
    if (path.rfind(prefix, 0) == 0) return true;
  return false;
}

TEST(SpecFields, DeclarationCoversTheListsAndTheirItems) {
  const FieldPaths p = declared();
  for (const char* path :
       {"objects.*.mass", "objects.*.pose.position", "objects.*.friction", "objects.*.spinning_friction",
        "objects.*.rolling_friction", "objects.*.restitution", "objects.*.contact.stiffness",
        "objects.*.contact.damping", "objects.*.texture.wavelength", "table.height", "table.friction",
        "table.contact.stiffness", "table.texture.amplitude", "obstacles.*.pose.rpy", "obstacles.*.friction",
        "obstacles.*.contact.damping", "obstacles.*.waypoints.*.t", "obstacles.*.waypoints.*.position",
        "disturbances.*.object", "disturbances.*.t", "disturbances.*.point", "disturbances.*.impulse",
        "disturbances.*.duration", "disturbances.*.force", "metrics.transition.phase", "metrics.transition.object",
        "metrics.transition.force_n", "metrics.transition.band", "hand.fingertip.contact.stiffness",
        "hand.fingertip.contact.damping"})
    EXPECT_NE(std::find(p.fields.begin(), p.fields.end(), path), p.fields.end()) << path;
  for (const char* path : {"objects.*.name", "objects.*.shape", "table.size", "table.center", "obstacles.*.name",
                           "obstacles.*.shape", "obstacles.*.at", "disturbances.*.name", "disturbances.*.type",
                           "disturbances.*.at"})
    EXPECT_NE(std::find(p.sections.begin(), p.sections.end(), path), p.sections.end()) << path;
  // a list is named by its items, not as a section
  for (const char* path : {"objects", "obstacles", "disturbances", "table", "metrics", "hand.fingertip.contact"})
    EXPECT_EQ(std::find(p.sections.begin(), p.sections.end(), path), p.sections.end()) << path;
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
    if (in_lists_or_optional_maps(path)) continue;  // FullSceneSetPathsRoundTrip
    SceneSpec want;
    // (dds.naming is one of two values)
    AtPath set(path, true, path == "task.root" ? "Main" : path == "dds.naming" ? "ros2" : "A");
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

// every key of the scene format (scenes/examples/full_scene.yaml), with a transition metric
std::string full_scene() {
  std::ifstream in(DEXPHASE_SCENES_DIR "/examples/full_scene.yaml");
  std::ostringstream os;
  os << in.rdbuf();
  return os.str() + "metrics:\n  transition: {phase: Push, object: object, force_n: 2.5, band: 0.1}\n";
}

// the item a round trip changes in each list: the pull for a pull's keys, the last waypoint
// (so that the times still increase)
Items items_for(const std::string& path) {
  Items items{{"obstacles.*.waypoints", 1}};
  for (const char* pull_key : {".duration", ".force"})
    if (path.size() > std::string(pull_key).size() &&
        path.compare(path.size() - std::string(pull_key).size(), std::string::npos, pull_key) == 0 &&
        path.rfind("disturbances.", 0) == 0)
      items["disturbances"] = 1;
  return items;
}

// `path` with each `*` replaced by the index `items` gives its list
std::string spelt_with(const std::string& path, const Items& items) {
  std::string out, pattern;
  std::istringstream in(path);
  for (std::string seg; std::getline(in, seg, '.');) {
    std::string spelt = seg;
    if (seg == FieldPaths::kItem) {
      const auto it = items.find(pattern);
      spelt = std::to_string(it == items.end() ? 0 : it->second);
    }
    pattern += (pattern.empty() ? "" : ".") + seg;
    out += (out.empty() ? "" : ".") + spelt;
  }
  return out;
}

TEST(SpecFields, FullSceneSetPathsRoundTrip) {
  const std::string text = full_scene();
  const LoadedScene base = load(text);
  ASSERT_EQ(errors(base), Strings{});
  int tried = 0;
  for (const std::string& path : declared().fields) {
    if (!in_lists_or_optional_maps(path)) continue;
    const Items items = items_for(path);
    const bool names_object = path.size() > 7 && path.compare(path.size() - 7, 7, ".object") == 0;
    SceneSpec want = base.spec;
    AtPath set(path, true, names_object ? "ball" : "Approach", items);
    want.visit(set);
    ASSERT_TRUE(set.found) << path;
    const std::string at = spelt_with(path, items);
    const LoadedScene s = load(text, {at + "=" + set.value});
    EXPECT_EQ(errors(s), Strings{}) << at << "=" << set.value;
    SceneSpec got = s.spec;
    AtPath get(path, false, "", items);
    got.visit(get);
    EXPECT_EQ(get.value, set.value) << at;
    SceneSpec def = base.spec;
    AtPath get_def(path, false, "", items);
    def.visit(get_def);
    EXPECT_NE(get.value, get_def.value) << at << ": the test value is the file's";
    ++tried;
  }
  EXPECT_EQ(tried, 36);
}

TEST(SpecFields, ListItemDefaultsAreTheInitialisers) {
  const LoadedScene s = load(kScene + R"(objects:
  - {name: o, shape: {type: sphere, radius: 0.02}, contact: {stiffness: 100}}
table: {contact: {stiffness: 200}}
obstacles:
  - name: post
    shape: {type: sphere, radius: 0.01}
    contact: {stiffness: 300}
    waypoints: [{t: 1, position: [0, 0, 1]}]
disturbances:
  - {name: kick, type: impulse, t: 1, impulse: [1, 0, 0], object: o}
  - {name: tug, type: pull, t: 2, duration: 1, force: [0, 1, 0], object: o}
metrics: {transition: {phase: A, object: o}}
)");
  ASSERT_EQ(errors(s), Strings{});
  // the initialisers, with the values the file must give
  SceneSpec want;
  want.objects.resize(1);
  want.objects[0].contact = ContactSpec{};
  want.objects[0].contact->stiffness = 100;
  want.table.contact = ContactSpec{};
  want.table.contact->stiffness = 200;
  want.obstacles.resize(1);
  want.obstacles[0].contact = ContactSpec{};
  want.obstacles[0].contact->stiffness = 300;
  want.obstacles[0].waypoints.resize(1);
  want.obstacles[0].waypoints[0].t = 1;
  want.obstacles[0].waypoints[0].position = {0, 0, 1};
  want.disturbances.resize(2);
  for (DisturbanceSpec& d : want.disturbances) d.object = "o";
  want.disturbances[0].t = 1;
  want.disturbances[0].impulse = {1, 0, 0};
  want.disturbances[1].t = 2;
  want.disturbances[1].duration = 1;
  want.disturbances[1].force = {0, 1, 0};
  want.metrics.transition.phase = "A";
  want.metrics.transition.object = "o";
  int compared = 0;
  for (const std::string& path : declared().fields) {
    if (!in_lists_or_optional_maps(path) || path.rfind("hand.", 0) == 0) continue;
    Items items = items_for(path);
    items["obstacles.*.waypoints"] = 0;
    SceneSpec got = s.spec;
    AtPath get(path, false, "", items);
    got.visit(get);
    AtPath get_want(path, false, "", items);
    want.visit(get_want);
    ASSERT_TRUE(get_want.found) << path;
    EXPECT_EQ(get.value, get_want.value) << path;
    ++compared;
  }
  EXPECT_EQ(compared, 34);
  EXPECT_TRUE(s.spec.table.present);
  EXPECT_TRUE(s.spec.metrics.transition.present);
}

TEST(SpecFields, UnknownKeysOfListItemsAndOptionalMapsNameTheElement) {
  const LoadedScene s = load(kScene + R"(objects:
  - {name: o, shape: {type: sphere, radius: 0.02}, mas: 1, contact: {stiffness: 100, dampin: 1}}
table: {heigth: 0.1, contact: {stiffness: 200, stifness: 2}}
obstacles:
  - name: post
    shape: {type: sphere, radius: 0.01}
    frictio: 0.1
    waypoints: [{t: 1, position: [0, 0, 1], positon: [0, 0, 1]}]
disturbances:
  - {name: kick, type: impulse, t: 1, impulse: [1, 0, 0], object: o, forse: [1, 0, 0]}
  - {name: tug, type: pull, t: 2, duration: 1, force: [0, 1, 0], object: o, impulse: [1, 0, 0]}
metrics: {transition: {phase: A, object: o, bandd: 0.1}, transitoin: {}}
)");
  EXPECT_EQ(errors(s),
            (Strings{"test.yaml:10:86: error: objects.o.contact.dampin: unknown key `dampin`; did you mean `damping`?",
                     "test.yaml:10:52: error: objects.o.mas: unknown key `mas`; did you mean `mass`?",
                     "test.yaml:11:48: error: table.contact.stifness: unknown key `stifness`; did you mean `stiffness`?",
                     "test.yaml:11:9: error: table.heigth: unknown key `heigth`; did you mean `height`?",
                     "test.yaml:16:45: error: obstacles.post.waypoints.0.positon: unknown key `positon`; did you mean "
                     "`position`?",
                     "test.yaml:15:5: error: obstacles.post.frictio: unknown key `frictio`; did you mean `friction`?",
                     // the keys of the other types of disturbance are not keys of this one
                     "test.yaml:18:70: error: disturbances.kick.forse: unknown key `forse`",
                     "test.yaml:19:77: error: disturbances.tug.impulse: unknown key `impulse`",
                     "test.yaml:20:45: error: metrics.transition.bandd: unknown key `bandd`; did you mean `band`?",
                     "test.yaml:20:58: error: metrics.transitoin: unknown key `transitoin`; did you mean `transition`?"}));
  // each key suggested is the declared one: the reader and `--set` know the same keys
  const FieldPaths p = declared();
  for (const char* path : {"objects.*.contact.damping", "objects.*.mass", "table.contact.stiffness", "table.height",
                           "obstacles.*.waypoints.*.position", "obstacles.*.friction", "metrics.transition.band"})
    EXPECT_NE(std::find(p.fields.begin(), p.fields.end(), path), p.fields.end()) << path;
}

TEST(SpecFields, SetOfAnUndeclaredPathInAListItemNamesTheCloseOne) {
  EXPECT_EQ(errors(load(kScene + "objects:\n  - {name: o, shape: {type: sphere, radius: 0.02}}\n",
                        {"objects.o.mas=1", "objects.0.contact.dampin=1", "table.heigth=1", "metrics.transition.bnd=1"})),
            (Strings{"<command line>:--set 1: error: objects.o.mas: unknown path: `objects.o.mas` is not an element of "
                     "the scene format; did you mean `objects.o.mass`?",
                     "<command line>:--set 2: error: objects.0.contact.dampin: unknown path: `objects.0.contact.dampin` "
                     "is not an element of the scene format; did you mean `objects.0.contact.damping`?",
                     "<command line>:--set 3: error: table.heigth: unknown path: `table.heigth` is not an element of the "
                     "scene format; did you mean `table.height`?",
                     "<command line>:--set 4: error: metrics.transition.bnd: unknown path: `metrics.transition.bnd` is "
                     "not an element of the scene format; did you mean `metrics.transition.band`?"}));
}

TEST(SpecFields, SetReachesADeclaredFieldOfAMissingTableContactOrTransition) {
  const LoadedScene s = load(kScene + "objects:\n  - {name: o, shape: {type: sphere, radius: 0.02}}\n",
                             {"table.height=0.25", "objects.o.contact.stiffness=500", "metrics.transition.phase=A",
                              "metrics.transition.object=o"});
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  EXPECT_TRUE(s.spec.table.present);
  EXPECT_EQ(s.spec.table.height, 0.25);
  ASSERT_TRUE(s.spec.objects[0].contact.has_value());
  EXPECT_EQ(s.spec.objects[0].contact->stiffness, 500.0);
  EXPECT_EQ(s.spec.objects[0].contact->damping, 0.0);
  EXPECT_TRUE(s.spec.metrics.transition.present);
  EXPECT_EQ(s.spec.metrics.transition.phase, "A");
  // a list item is not made: the object must exist
  EXPECT_EQ(errors(load(kScene, {"objects.o.mass=1"})),
            (Strings{"<command line>:--set 1: error: objects.o.mass: unknown path: `objects` does not exist; nearest "
                     "valid paths: task, task.phases, hand"}));
}

// A map of declared fields set whole (as the Figure 4 experiment gives its soft object
// a contact), where the file leaves it out, and a wrong key inside it refused by the reader.
TEST(SpecFields, SetOfAWholeMapOfDeclaredFields) {
  const std::string objects = "objects:\n  - {name: o, shape: {type: sphere, radius: 0.02}}\n";
  const LoadedScene s = load(kScene + objects, {"objects.o.contact={stiffness: 1500, damping: 1}",
                                                "table={height: 0.3}"});
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  ASSERT_TRUE(s.spec.objects[0].contact.has_value());
  EXPECT_EQ(s.spec.objects[0].contact->stiffness, 1500.0);
  EXPECT_EQ(s.spec.objects[0].contact->damping, 1.0);
  EXPECT_EQ(s.spec.table.height, 0.3);
  EXPECT_EQ(errors(load(kScene + objects, {"objects.o.contact={stifness: 1500}"})),
            (Strings{"<command line>:--set 1: error: objects.o.contact: missing required key `stiffness` (a number > 0)",
                     "<command line>:--set 1: error: objects.o.contact.stifness: unknown key `stifness`; did you mean "
                     "`stiffness`?"}));
  EXPECT_EQ(errors(load(kScene + objects, {"objects.o.contakt={stiffness: 1}"})).size(), 1u);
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
  EXPECT_EQ(s.spec.sensors.tip_force_noise, 0.5);
  EXPECT_EQ(s.spec.hand.fingertip_friction, 0.7);
  // a bad value there is still reported at the override
  EXPECT_EQ(errors(load(kScene, {"physics.solver_iterations=0"})),
            (Strings{"<command line>:--set 1: error: physics.solver_iterations: expected a number >= 1, got 0"}));
  // the solver's early stop: 1e-10 unless given, within [0, 1]
  EXPECT_EQ(s.spec.physics.solver_residual, 1e-10);
  const LoadedScene loose = load(kScene, {"physics.solver_residual=1e-7"});
  ASSERT_TRUE(loose.ok()) << loose.diagnostics.str();
  EXPECT_EQ(loose.spec.physics.solver_residual, 1e-7);
  EXPECT_EQ(errors(load(kScene, {"physics.solver_residual=2"})).size(), 1u);
}

}  // namespace
}  // namespace dexphase::control
