// Constraint: a natural (contact, friction, surface) or user-specified (setpoint
// acceleration, impedance force, joint limits, workspace, obstacle distance) limit held
// explicitly by an action phase (paper section 3, Figure 3).
//
// Past its soft limit the phase's reactive behaviour runs (`reaction`); past its hard
// limit the constraint's event fires and the phase shifts. Violations are recorded at
// onset, with the value and the limit.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "dexphase/control/core/index.hpp"
#include "dexphase/control/core/plugins.hpp"

namespace dexphase::control {

class Constraint {
 public:
  enum class Reaction {
    kNone,     // record only
    kHold,     // freeze the phase's trajectory while violated (the setpoint stops advancing)
    kBackOff,  // move the setpoint back toward the measured state while violated
  };

  struct State {
    double value = 0.0;
    bool soft = false;        // past the soft limit this tick
    bool hard = false;        // past the hard limit this tick
    bool soft_onset = false;  // became soft-violated this tick
    bool hard_onset = false;  // became hard-violated this tick
  };

  Constraint(std::string name, bool natural, std::unique_ptr<ConstraintQuantity> quantity,
             std::optional<double> soft, std::optional<double> hard, bool upper, EventIndex event,
             Reaction reaction);

  const std::string& name() const { return name_; }
  bool natural() const { return natural_; }
  std::optional<double> soft_limit() const { return soft_; }
  std::optional<double> hard_limit() const { return hard_; }
  bool upper() const { return upper_; }
  EventIndex event() const { return event_; }  // the event fired on a hard violation
  Reaction reaction() const { return reaction_; }
  const State& state() const { return state_; }

  void reset() { state_ = State{}; }
  // Measure and compare (realtime).
  const State& evaluate(const DataManager& dm, const PhaseView& view);

 private:
  bool past(double v, std::optional<double> limit) const { return limit && (upper_ ? v > *limit : v < *limit); }

  std::string name_;
  bool natural_;
  std::unique_ptr<ConstraintQuantity> quantity_;
  std::optional<double> soft_, hard_;
  bool upper_;
  EventIndex event_;
  Reaction reaction_;
  State state_;
};

}  // namespace dexphase::control
