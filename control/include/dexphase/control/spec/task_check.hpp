// Structural checks of a task, run before it runs (and by `dexphase check`):
// unknown events or phases, unreachable phases, non-terminal phases without exits,
// finger ownership conflicts between parallel chains, loops without a retry budget,
// thresholds out of range, and warnings such as events no phase monitors.
#pragma once

#include "dexphase/control/spec/diagnostics.hpp"
#include "dexphase/control/model/hand_model.hpp"
#include "dexphase/control/spec/task_spec.hpp"

namespace dexphase::control {

class Registry;

// Append every problem of `task` to `out`. `hand` (may be null) lets finger and joint
// names be checked; `registry` (may be null) lets plugin types and params be checked.
void check_task(const TaskSpec& task, const HandModel* hand, const Registry* registry, Diagnostics& out);

}  // namespace dexphase::control
