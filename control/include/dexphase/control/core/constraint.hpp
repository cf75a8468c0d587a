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

// How fast `back_off` moves the setpoint, in physical units (independent of the control
// rate). Exactly one of the two is used: `speed` (> 0) in the setpoint's own units per
// second (m/s for tip and object positions and prismatic joints, rad/s for revolute
// joints and orientations), or `force_rate` (> 0), the rate at which the impedance force
// of each coordinate falls (N/s, N m/s), i.e. a speed of force_rate / kp per coordinate.
struct BackOffRate {
  double speed = 0.0;
  double force_rate = 10.0;
};

class Constraint {
 public:
  enum class Reaction {
    kNone,     // record only
    kHold,     // freeze the phase's setpoint (trajectory, startup or alert) while violated
    kBackOff,  // freeze it and move it back toward the measured state while violated
  };

  using BackOff = BackOffRate;

  struct State {
    double value = 0.0;
    bool soft = false;        // past the soft limit this tick
    bool hard = false;        // past the hard limit this tick
    bool soft_onset = false;  // became soft-violated this tick
    bool hard_onset = false;  // became hard-violated this tick
  };

  Constraint(std::string name, bool natural, std::unique_ptr<ConstraintQuantity> quantity,
             std::optional<double> soft, std::optional<double> hard, bool upper, EventIndex event,
             Reaction reaction, BackOff back_off = {});

  const std::string& name() const { return name_; }
  bool natural() const { return natural_; }
  std::optional<double> soft_limit() const { return soft_; }
  std::optional<double> hard_limit() const { return hard_; }
  bool upper() const { return upper_; }
  EventIndex event() const { return event_; }  // the event fired on a hard violation
  Reaction reaction() const { return reaction_; }
  const BackOff& back_off() const { return back_off_; }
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
  BackOff back_off_;
  State state_;
};

}  // namespace dexphase::control
