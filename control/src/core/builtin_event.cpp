#include "dexphase/control/core/builtin_event.hpp"

#include <array>

#include "dexphase/control/core/phase.hpp"
#include "dexphase/control/spec/task_spec.hpp"

namespace dexphase::control {
namespace {

constexpr std::array<BuiltinEvent, 3> kBuiltinEvents{{
    {kTimeoutEvent, "`timeout_s`", [](const PhaseSpec& p) { return p.timeout_s.has_value(); },
     [](const Phase& p, double tip) { return p.timeout_s() && tip >= *p.timeout_s(); }},
    {kTrajectoryDoneEvent, "`trajectory`", [](const PhaseSpec& p) { return p.trajectory.present(); },
     [](const Phase& p, double) { return p.trajectory_done(); }},
    {kStartupDoneEvent, "`startup`", [](const PhaseSpec& p) { return p.startup.present(); },
     [](const Phase& p, double) { return p.startup_done(); }},
}};

}  // namespace

std::span<const BuiltinEvent> builtin_events() { return kBuiltinEvents; }

const BuiltinEvent* find_builtin_event(std::string_view name) {
  for (const BuiltinEvent& b : kBuiltinEvents)
    if (name == b.name) return &b;
  return nullptr;
}

}  // namespace dexphase::control
