// Loading scene files: YAML -> SceneSpec, with `--set` overrides, and every check that
// can be made before anything runs. Errors are collected, not thrown one at a time:
// each is `FILE:LINE:COL: error: ELEMENT-PATH: message`.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "dexphase/control/spec/diagnostics.hpp"
#include "dexphase/control/spec/scene_spec.hpp"

namespace dexphase::control {

// `path=value` from the command line. The path addresses any element of the scene file
// (`objects.object.mass`, `task.phases.Lift.timeout_s`); list items are addressed by
// their `name`, other list items by index. The value is parsed as YAML (`0.5`, `[1,2]`,
// `{a: 1}`, `hard`).
struct Override {
  std::string path;
  std::string value;
};

// Parse "path=value"; throws std::invalid_argument naming the expected form.
Override parse_override(const std::string& text);

class Registry;

struct LoadOptions {
  std::vector<Override> overrides;
  bool load_hand = true;  // parse the URDF and check finger and joint names against it
  // once the hand has loaded, plugin types and params are checked against this registry;
  // null: Registry::builtin()
  const Registry* registry = nullptr;
};

struct LoadedScene {
  SceneSpec spec;
  // the hand model when `load_hand` and the URDF loaded
  std::optional<HandModel> hand;
  Diagnostics diagnostics;  // errors and warnings; spec is usable only without errors
  bool ok() const { return !diagnostics.has_errors(); }
};

// Load and check a scene file. Never throws for bad input: every problem lands in
// `diagnostics`. An unknown `--set` path is an error listing the nearest valid paths.
LoadedScene load_scene_file(const std::string& file, const LoadOptions& options = {});
// Same, from text; `source_name` stands for the file in messages and relative paths
// resolve against `base_dir`.
LoadedScene load_scene_string(const std::string& yaml, const std::string& source_name,
                              const std::string& base_dir, const LoadOptions& options = {});

// Parse `file` now and keep its YAML document for the next load of the same text in this
// process, which takes the document instead of parsing the text again, and removes it: a
// kept document serves one load. For a process that forks children which load the scene
// (`dexphase suite`): the parent keeps the documents, each child's copy serves that child,
// and no child pays for the parse (yaml-cpp's, about 40% of a small run's start). Returns
// false, keeping nothing, when the file cannot be read or does not parse (the load then
// reports why). Thread-safe.
bool preparse_scene_file(const std::string& file);
// The documents kept now.
std::size_t preparsed_scene_count();

}  // namespace dexphase::control
