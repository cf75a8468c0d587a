// The description of a task, as loaded from a task file or built in code: features,
// events, phases, chains. Immutable plain data; `compile()` (task.hpp) turns a checked
// TaskSpec into a runnable Task.
//
// Every element keeps where it came from (`loc`) and its element path (`path`,
// e.g. "task.phases.Lift.timeout_s"), so later checks can name them.
#pragma once

#include <yaml-cpp/yaml.h>

#include <optional>
#include <string>
#include <vector>

#include "dexphase/control/core/cdf.hpp"
#include "dexphase/control/spec/diagnostics.hpp"
#include "dexphase/control/spec/fields.hpp"

namespace dexphase::control {

// A pluggable part chosen by `type` and configured by the remaining keys of its YAML
// map (`params`): a feature, control law, trajectory, alert or startup action, or a
// constraint's quantity. The registry (registry.hpp) validates the params.
struct PluginSpec {
  std::string type;
  YAML::Node params;  // the whole YAML map, `type` included; Null when absent
  SourceLoc loc;
  std::string path;
  bool present() const { return !type.empty(); }
};

// A named per-tick value (paper section 4): sensor-based or context-based.
struct FeatureSpec {
  std::string name;
  PluginSpec impl;  // impl.type is the feature type ("force_magnitude", ...)
  SourceLoc loc;
  std::string path;
};

// One (event, feature) pair: the feature's c.d.f. for this event and, for sensor
// features, its weight.
struct EventTermSpec {
  std::string feature;  // a FeatureSpec name, or the built-in "time_in_phase"
  double weight = 1.0;  // sensor terms only; normalised over the event's sensor terms
  Cdf cdf = Cdf::one();
  SourceLoc loc;
  std::string path;
};

// An event whose confidence is built from features:
//   Psi = prod_i Psi_i(context_i) * sum_j w_j Psi_j(sensor_j),  sum_j w_j = 1
// With no sensor terms the sum factor is 1.
struct EventSpec {
  std::string name;
  double preparatory = 0.5;  // alert threshold, in [0, 1]
  double commitment = 0.9;   // commit threshold, in [preparatory, 1]
  double hysteresis = 0.05;  // an alert re-arms once confidence < preparatory - hysteresis
  // the confidence must stay at or above commitment this long before the exit fires, in
  // control ticks rounded up (Event::persistence_ticks_of); 0: on the first tick
  double persistence_s = 0.0;
  std::vector<EventTermSpec> sensor;
  std::vector<EventTermSpec> context;
  SourceLoc loc;
  std::string path;
};

// A natural or user-specified constraint held by a phase. Its quantity comes from
// `impl` (type and params: finger, joint, limits' units). Crossing `soft` runs the
// phase's reactive behaviour; crossing `hard` fires `event`.
struct ConstraintSpec {
  std::string name;
  PluginSpec impl;               // impl.type is the constraint type ("impedance_force", ...)
  std::optional<double> soft;    // soft limit
  std::optional<double> hard;    // hard limit
  bool upper = true;             // true: violated above the limit; false: below
  std::string event;             // event fired on a hard violation (default: the constraint name)
  std::string reaction = "back_off";  // past the soft limit: none, hold (the setpoint) or back_off
  std::optional<double> back_off_speed;       // m/s or rad/s
  std::optional<double> back_off_force_rate;  // N/s or N m/s (default 10 when neither is given)
  SourceLoc loc;
  std::string path;
};

// Where an exit leads: a phase of the same chain, or a terminal outcome of the chain.
struct TargetSpec {
  enum class Kind { kNone, kPhase, kOutcome };
  Kind kind = Kind::kNone;
  std::string name;
  SourceLoc loc;
};

// An event -> next-phase arc. With a retry budget (`retries` >= 0) the arc may be taken
// that many times per activation of its chain; once spent, the event leads to
// `exhausted` instead.
struct ExitSpec {
  std::string event;
  TargetSpec to;
  int retries = -1;  // -1: no budget
  TargetSpec exhausted;
  SourceLoc loc;
  std::string path;
};

struct ChainSpec {
  std::string name;
  std::string entry;                // first phase
  std::vector<std::string> phases;  // every phase of the chain, entry included
  SourceLoc loc;
  std::string path;
};

enum class PhaseType { kAction, kManager };

struct PhaseSpec {
  std::string name;
  PhaseType type = PhaseType::kAction;
  std::string description;
  // action phases: the fingers this phase commands (empty: none, e.g. a pause)
  std::vector<std::string> fingers;
  // a terminal phase reports this outcome to its chain on entry and keeps running
  std::string outcome;
  std::optional<double> timeout_s;  // enables the built-in `timeout` event
  PluginSpec law;                   // action phases: the control law
  PluginSpec trajectory;            // action phases: setpoints over time
  PluginSpec startup;               // startup action, run on entry
  std::vector<std::pair<std::string, PluginSpec>> alerts;  // event -> alert action (its `cancel`: alert_cancel)
  std::vector<ConstraintSpec> constraints;
  std::vector<ExitSpec> exits;      // in declaration order: the tie-break order
  std::vector<ChainSpec> chains;    // manager phases: sub-chains, run in parallel
  SourceLoc loc;
  std::string path;
};

struct TaskSpec {
  std::string root = "Top";  // the top manager phase
  std::string safe_phase;    // phase entered by watchdogs and operator stops (optional)
  double control_rate_hz = 1000.0;
  std::vector<FeatureSpec> features;
  std::vector<EventSpec> events;
  std::vector<PhaseSpec> phases;
  SourceLoc loc;

  // the keys of a task map (spec/fields.hpp)
  template <class A>
  void visit(A& a) {
    a("root", root, "phase name");
    a("safe_phase", safe_phase, "phase name");
    a("control_rate_hz", control_rate_hz, "Hz", Range::between(kMinControlRateHz, kMaxControlRateHz));
    a.section("features");
    a.section("events");
    a.section("phases");
  }

  const PhaseSpec* find_phase(const std::string& name) const;
  const EventSpec* find_event(const std::string& name) const;
  const FeatureSpec* find_feature(const std::string& name) const;
  // One control tick (s): the period every part of the task is stepped with.
  double control_period_s() const { return 1.0 / control_rate_hz; }
};

// An alert's `cancel` key (Registry::alert_common): "none" when absent, the scalar given
// otherwise ("" when it is not a scalar).
std::string alert_cancel(const PluginSpec& alert);

// Event names the framework provides without a declaration.
inline constexpr const char* kTimeoutEvent = "timeout";
inline constexpr const char* kTrajectoryDoneEvent = "trajectory_done";
inline constexpr const char* kStartupDoneEvent = "startup_done";
inline constexpr const char* kTimeInPhaseFeature = "time_in_phase";
inline constexpr const char* kSuccessOutcome = "success";

}  // namespace dexphase::control
