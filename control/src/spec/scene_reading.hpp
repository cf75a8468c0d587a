// Internal helpers shared by the scene loader's files (scene_loader.cpp, task_reader.cpp,
// scene_override.cpp): element paths, list items, plugins, names seen twice.
// Not a public header.
#pragma once

#include <yaml-cpp/yaml.h>

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "dexphase/control/spec/diagnostics.hpp"
#include "dexphase/control/spec/scene_loader.hpp"
#include "dexphase/control/spec/task_spec.hpp"
#include "dexphase/control/spec/yaml_reader.hpp"

namespace dexphase::control::scene {

// How a node reads in a message: "\"abc\"", "a list", "a map", "nothing".
std::string shown(const YAML::Node& node);

// The path segment of list item `index`: its `name`, else its `feature` (event terms),
// else the index.
std::string item_key(const YAML::Node& item, std::size_t index);

// "a.b" + "c" -> "a.b.c"; "" + "c" -> "c".
std::string join_path(const std::string& parent, const std::string& segment);

// Every element path of a tree (maps by key, lists by item_key), parents first.
std::vector<std::string> collect_paths(const YAML::Node& root);

// Call `f(item, path)` for every item of the list at `key` (absent: nothing; not a list:
// an error).
void for_each_item(YamlReader& r, const std::string& key,
                   const std::function<void(const YAML::Node&, const std::string&)>& f);

// Call `f(key_node, value_node, path)` for every pair of the map at `key` (absent:
// nothing; not a map or a key that is not a name: an error).
void for_each_pair(YamlReader& r, const std::string& key,
                   const std::function<void(const YAML::Node&, const YAML::Node&, const std::string&)>& f);

// A plugin map ({type: ..., params...}) at `key` of `r`; absent: an empty spec.
PluginSpec read_plugin(YamlReader& r, const std::string& key);
// A plugin map given as a node.
PluginSpec read_plugin_node(const YAML::Node& node, const std::string& path, const std::string& file,
                            Diagnostics& diags);

// An error when a required child map or list is absent.
bool require(YamlReader& r, const std::string& key, const std::string& what = {});

// Names of one kind seen so far; the second of two equal names is an error.
class NameSet {
 public:
  explicit NameSet(std::string what) : what_(std::move(what)) {}
  // false, after an error at `loc`, when `name` was seen before
  bool add(const std::string& name, const SourceLoc& loc, const std::string& path, Diagnostics& diags);
  bool contains(const std::string& name) const { return seen_.count(name) > 0; }
  std::vector<std::string> names() const;

 private:
  std::string what_;
  std::map<std::string, SourceLoc> seen_;
};

// Every key given twice in one map of the tree is an error (yaml-cpp keeps the first).
void check_duplicate_keys(const YAML::Node& root, const std::string& file, Diagnostics& diags);

// The task section (`task:` of a scene file).
TaskSpec read_task(const YAML::Node& node, const std::string& path, const std::string& file, Diagnostics& diags);

// --- overrides ---

// Whether `node` is (the top of) a value that a `--set` put into the tree: such values are
// parsed from the override's own text, so their mark is that text's start (offset 0),
// where no element of a scene file other than its root can be.
bool from_override(const YAML::Node& node);

// One `--set` as applied to the tree.
struct AppliedOverride {
  std::string origin;          // "<command line>:--set N"
  std::string path;            // canonical path of the element set (list items by name)
  bool added_key = false;      // the path named a key the map did not have
  std::vector<std::string> nearest_paths;  // for messages about an added key
  YAML::Node value;            // the value set, as parsed
};

// Apply `overrides` to `root` in order. Bad paths and values are errors at the
// override's origin; the others are returned so that diagnostics can be traced to them.
std::vector<AppliedOverride> apply_overrides(YAML::Node& root, const std::vector<Override>& overrides,
                                             Diagnostics& diags);

// The same for the values the overrides set, each under its path: what a document whose
// own keys were checked before the overrides still needs (the same messages as
// check_duplicate_keys on the overridden document).
void check_override_duplicate_keys(const std::vector<AppliedOverride>& applied, const std::string& file,
                                   Diagnostics& diags);

// Point every diagnostic about an element that came from an override at that override,
// and say so in messages about keys that an override added.
void attribute_to_overrides(Diagnostics& diags, const std::vector<AppliedOverride>& applied);

}  // namespace dexphase::control::scene
