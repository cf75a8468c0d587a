// Scene-level checks of the task's geometric parts: a `link_clearance` feature or
// constraint may name an obstacle, which must be one of the scene's obstacles (or
// `table` when the scene has one). The registry cannot check this: its factories see
// the hand, not the scene. Runners call these before they build the Geometry.
#pragma once

#include "dexphase/control/spec/diagnostics.hpp"
#include "dexphase/control/spec/scene_spec.hpp"

namespace dexphase::control {

// Whether any feature or constraint of `task` reads the Geometry (link_clearance).
bool task_uses_geometry(const TaskSpec& task);

// An error (FILE:LINE:COL, the element's path, the scene's obstacle names) for every
// obstacle name of a link_clearance part that the scene does not have.
void check_geometry_names(const SceneSpec& scene, Diagnostics& d);

}  // namespace dexphase::control
