// Scene-level checks of the task's geometric parts (the features and constraints whose
// type's manifest says it reads the geometry, e.g. `link_clearance`): such a part may name
// an obstacle, which must be one of the scene's obstacles (or
// `table` when the scene has one). The registry cannot check this: its factories see
// the hand, not the scene. Runners call these before they build the Geometry.
#pragma once

#include "dexphase/control/spec/diagnostics.hpp"
#include "dexphase/control/spec/scene_spec.hpp"

namespace dexphase::control {

class Registry;

// Whether any feature or constraint of `task` reads the Geometry: its type's manifest in
// `registry` (default Registry::builtin()) has `reads_geometry`.
bool task_uses_geometry(const TaskSpec& task);
bool task_uses_geometry(const TaskSpec& task, const Registry& registry);

// An error (FILE:LINE:COL, the element's path, the scene's obstacle names) for every
// obstacle name of a geometry part that the scene does not have.
void check_geometry_names(const SceneSpec& scene, Diagnostics& d);
void check_geometry_names(const SceneSpec& scene, const Registry& registry, Diagnostics& d);

}  // namespace dexphase::control
