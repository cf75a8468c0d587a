// `dexphase check` and `dexphase run` accept the same scenes. Seeded mutations of the
// shipped scenes (numbers made non-finite, huge, negative or zero; words and enum values
// replaced by wrong ones; names that others refer to renamed) go through the loader as
// `check` runs it; every variant it accepts must then build everything `run` builds
// before it simulates (the Bullet world, the executive, the geometry) and take its first
// ticks without a part throwing.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <random>
#include <set>
#include <string>
#include <vector>

#include "dexphase/control/model/geometry.hpp"
#include "dexphase/control/model/geometry_check.hpp"
#include "dexphase/control/core/registry.hpp"
#include "dexphase/control/spec/scene_loader.hpp"
#include "dexphase/sim/simulation.hpp"

namespace dexphase {
namespace {

const char* const kScenes[] = {
    "grasp_cube.yaml",          "acquire_lift_replace.yaml",     "obstacles.yaml",           "event_detection/carry.yaml",
    "examples/two_finger_grasp.yaml", "examples/full_scene.yaml", "suites/constraints.yaml", "suites/lift.yaml",
    "regrasp/three_hold_one_regrasps.yaml",
};

// one scalar of a scene, by the path `--set` takes
struct Leaf {
  std::string path;
  std::string value;
};

// list items by name (or feature), as the loader addresses them, else by index
std::string item_segment(const YAML::Node& item, std::size_t i) {
  if (item.IsMap()) {
    for (const char* key : {"name", "feature"}) {
      const YAML::Node k = item[key];
      if (k.IsDefined() && k.IsScalar() && !k.Scalar().empty()) return k.Scalar();
    }
  }
  return std::to_string(i);
}

bool is_number(const std::string& s) {
  try {
    YAML::Load(s).as<double>();
    return true;
  } catch (const YAML::Exception&) {
    return false;
  }
}

// every scalar as a leaf, every word among them, and the maps that name a plugin `type`
struct Tree {
  std::vector<Leaf> leaves;
  std::set<std::string> words;
  std::vector<std::string> plugins;
};

void collect(const YAML::Node& node, const std::string& path, Tree& t) {
  auto join = [&](const std::string& s) { return path.empty() ? s : path + "." + s; };
  if (node.IsMap()) {
    if (node["type"] && !path.empty()) t.plugins.push_back(path);
    for (auto it = node.begin(); it != node.end(); ++it) collect(it->second, join(it->first.Scalar()), t);
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) collect(node[i], join(item_segment(node[i], i)), t);
  } else if (node.IsScalar()) {
    t.leaves.push_back({path, node.Scalar()});
    if (!is_number(node.Scalar())) t.words.insert(node.Scalar());
  }
}

// the seeded mutator: one override per variant, now and then two
class Mutator {
 public:
  Mutator(const std::string& file, unsigned seed) : rng_(seed) {
    collect(YAML::LoadFile(file), "", tree_);
    pool_.assign(tree_.words.begin(), tree_.words.end());
  }

  std::vector<control::Override> variant() {
    std::vector<control::Override> out;
    const int n = rng_() % 4 == 0 ? 2 : 1;
    for (int k = 0; k < n; ++k) out.push_back(one());
    return out;
  }

 private:
  control::Override one() {
    const Leaf& leaf = tree_.leaves[rng_() % tree_.leaves.size()];
    static const char* const kNumbers[] = {".nan", ".inf", "-.inf", "1e300", "-1e300", "1e-300", "-1", "0",
                                           "1e9",  "-0.5", "3",     "1e6",   "0.001",  "2.5e4"};
    static const char* const kWords[] = {"hodl", "nope", "true", "[1, 2]", "{a: 1}", "back_of", "step"};
    // now and then a key a plugin does not have yet: a constraint's reaction, the obstacle
    // of a clearance, right or wrong
    if (rng_() % 6 == 0 && !tree_.plugins.empty()) {
      static const char* const kKeys[] = {"reaction", "obstacle"};
      static const char* const kValues[] = {"hodl", "nope", "none", "back_off", "table", "wall"};
      return {tree_.plugins[rng_() % tree_.plugins.size()] + "." + kKeys[rng_() % 2], kValues[rng_() % 6]};
    }
    std::string value;
    if (is_number(leaf.value)) {
      value = kNumbers[rng_() % (sizeof kNumbers / sizeof *kNumbers)];
    } else if (rng_() % 2 == 0 && !pool_.empty()) {
      value = pool_[rng_() % pool_.size()];  // another of the scene's names: a renamed reference
    } else {
      value = kWords[rng_() % (sizeof kWords / sizeof *kWords)];
    }
    return {leaf.path, value};
  }

  std::mt19937 rng_;
  Tree tree_;
  std::vector<std::string> pool_;
};

std::string describe(const std::string& scene, const std::vector<control::Override>& o) {
  std::string out = scene;
  for (const auto& x : o) out += " --set " + x.path + "=" + x.value;
  return out;
}

// what `dexphase run` builds before it simulates, and its first ticks; "" when all went well
std::string run_start(const control::LoadedScene& scene) {
  try {
    sim::Simulation s(scene);
    std::unique_ptr<control::Geometry> geometry;
    if (control::task_uses_geometry(scene.spec.task)) {
      geometry = std::make_unique<control::Geometry>(s.world().hand(), s.world().scene());
      s.executive().data().set_geometry(geometry.get(), s.world().X_WB());
    }
    for (int i = 0; i < 3 && s.step(); ++i) {
    }
    if (!s.executive().fault().empty()) return "a part threw on the tick path: " + s.executive().fault();
  } catch (const control::LoadError& e) {
    return "LoadError:\n" + e.diagnostics().str();
  } catch (const std::exception& e) {
    return std::string("exception: ") + e.what();
  }
  return {};
}

TEST(CheckRunAgree, EveryVariantThatChecksAlsoStartsToRun) {
  constexpr int kVariantsPerScene = 150;
  int accepted = 0, refused = 0;
  std::vector<std::string> disagreements;
  unsigned seed = 20261220;
  for (const char* name : kScenes) {
    const std::string file = std::string(DEXPHASE_SCENES_DIR) + "/" + name;
    Mutator mutator(file, seed++);
    for (int v = 0; v < kVariantsPerScene; ++v) {
      control::LoadOptions options;
      options.overrides = mutator.variant();
      options.registry = &control::Registry::builtin();
      const control::LoadedScene scene = control::load_scene_file(file, options);
      if (!scene.ok()) {
        ++refused;
        continue;
      }
      ++accepted;
      const std::string why = run_start(scene);
      if (!why.empty()) disagreements.push_back(describe(name, options.overrides) + "\n  " + why);
    }
  }
  std::string all;
  for (const auto& d : disagreements) all += d + "\n";
  EXPECT_TRUE(disagreements.empty()) << disagreements.size() << " variants passed check but not the run's start:\n"
                                     << all;
  // the mutator must produce both kinds, or the test proves nothing
  EXPECT_GT(accepted, 200);
  EXPECT_GT(refused, 200);
  std::printf("%d variants accepted by check and started, %d refused by check\n", accepted, refused);
}

// the known cases: refused by check itself, with the message `run` used to give later
TEST(CheckRunAgree, KnownCasesAreRefusedByCheck) {
  struct Case {
    const char* scene;
    std::vector<control::Override> sets;
    const char* text;
  };
  const std::vector<Case> cases = {
      {"suites/constraints.yaml",
       {{"task.phases.Move.constraints.probe", "{name: imp, type: impedance_force, soft: 1.0, reaction: hodl}"}},
       "task.phases.Move.constraints.imp.reaction: expected one of none, hold, back_off, got \"hodl\""},
      {"obstacles.yaml",
       {{"task.features", "[{name: c, type: link_clearance, finger: left, obstacle: nope}]"}},
       "task.features.c.obstacle: unknown obstacle `nope`"},
      {"grasp_cube.yaml", {{"task.phases.Close.trajectory.target.left_j1", ".nan"}},
       "task.phases.Close.trajectory.target.left_j1: expected a number, got \".nan\" (every number must be finite)"},
      {"grasp_cube.yaml", {{"task.control_rate_hz", "1e-300"}},
       "task.control_rate_hz: expected a number in [1, 100000], got 1e-300"},
  };
  for (const Case& c : cases) {
    control::LoadOptions options;
    options.overrides = c.sets;
    options.registry = &control::Registry::builtin();
    const control::LoadedScene scene = control::load_scene_file(std::string(DEXPHASE_SCENES_DIR) + "/" + c.scene, options);
    EXPECT_FALSE(scene.ok()) << describe(c.scene, c.sets);
    EXPECT_NE(scene.diagnostics.str().find(c.text), std::string::npos)
        << describe(c.scene, c.sets) << "\nexpected: " << c.text << "\ngot:\n" << scene.diagnostics.str();
  }
}

}  // namespace
}  // namespace dexphase
