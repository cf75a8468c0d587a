// The events the framework provides without a declaration (`timeout`, `trajectory_done`,
// `startup_done`): one row each in builtin_events(), read by the task compiler (an exit on
// one), by `check` (a phase that cannot offer it) and by Phase::evaluate (when it fires).
// A new built-in event kind is one row in core/builtin_event.cpp.
#pragma once

#include <span>
#include <string_view>

namespace dexphase::control {

class Phase;
struct PhaseSpec;

struct BuiltinEvent {
  const char* name;
  // What a phase needs to offer the event, as `check` names it ("`timeout_s`"), and the
  // test of a phase spec for it.
  const char* needs;
  bool (*offered)(const PhaseSpec& phase);
  // Fires (confidence 1, else 0) on this tick of `phase` (realtime).
  bool (*fired)(const Phase& phase, double time_in_phase_s);
};

// In the order their names are interned after the declared events.
std::span<const BuiltinEvent> builtin_events();
// nullptr when `name` is not a built-in event
const BuiltinEvent* find_builtin_event(std::string_view name);

}  // namespace dexphase::control
