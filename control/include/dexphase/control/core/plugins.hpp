// The pluggable parts of a task: features, control laws, trajectories, alert and startup
// actions, constraint quantities. Each is created once, when a task is compiled, from a
// PluginSpec through the Registry; its realtime methods run on the tick path and must
// not allocate, block or do I/O.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

#include "dexphase/control/core/hand_backend.hpp"

namespace dexphase::control {

class DataManager;
struct CommandContext;

enum class FeatureKind { kSensor, kContext };

// A named real value per tick, computed once by the DataManager and shared by every
// event and constraint that uses it.
class Feature {
 public:
  virtual ~Feature() = default;
  // Forget history (filters, windows). Not realtime.
  virtual void reset() {}
  // This tick's value (realtime). Called once per tick, after kinematics.
  virtual double update(const DataManager& dm) = 0;
};

// The setpoint of an action phase's control law, in the law's own space: the joints of
// its fingers, Cartesian tip positions, or the object frame. Gains may change along a
// trajectory. Sized once when the phase is compiled.
struct Setpoint {
  Eigen::VectorXd x;    // position setpoint
  Eigen::VectorXd xd;   // velocity setpoint
  Eigen::VectorXd xdd;  // acceleration setpoint
  Eigen::VectorXd f;    // desired force (meaning set by the law)
  Eigen::VectorXd kp;   // stiffness per motion coordinate
  Eigen::VectorXd kd;   // damping per motion coordinate
  void resize(int motion, int force);
};

// Maps a setpoint and the measured state to joint commands for the fingers it owns.
class ControlLaw {
 public:
  virtual ~ControlLaw() = default;
  virtual int motion_size() const = 0;
  virtual int force_size() const { return 0; }
  // Default gains and force (used to initialise a phase's setpoint).
  virtual void initial_setpoint(Setpoint& sp) const = 0;
  // The measured state in the law's space (realtime).
  virtual void measure(const DataManager& dm, Eigen::VectorXd& x, Eigen::VectorXd& xd) const = 0;
  // Called on entry with `x` holding the measured state: replace it by the setpoint that
  // continues the hand's last command in the law's space, so that a phase shift does not
  // step the setpoint (realtime). Default: keep the measured state.
  virtual void continue_from(const DataManager& dm, const HandCommand& last, Eigen::VectorXd& x) const;
  // Write the command of the owned joints (realtime).
  virtual void compute(const DataManager& dm, const Setpoint& sp, HandCommand& cmd) = 0;
  // Right after compute(): write what the law commanded (tip setpoints, velocities,
  // desired forces) into the context that context features read next tick (realtime).
  // Default: nothing.
  virtual void publish(const DataManager&, const Setpoint&, CommandContext&) const {}
  // Magnitude of the force the law commands against its setpoint error (e.g. the
  // impedance force |K (x_des - x)|), for impedance-force constraints.
  virtual double effort(const DataManager& dm, const Setpoint& sp) const;
};

// Setpoints over time. `start` receives the setpoint to continue from (continuity).
class Trajectory {
 public:
  virtual ~Trajectory() = default;
  virtual void start(const DataManager& dm, const Setpoint& from) = 0;  // realtime
  // Setpoint at `t_s` seconds after start (realtime).
  virtual void sample(double t_s, Setpoint& sp) = 0;
  virtual bool done(double t_s) const = 0;
};

// Adjusts the setpoint ahead of an event (alert) or after one (startup). Both take the
// current setpoint and update it in place each tick while they run.
class SetpointAction {
 public:
  virtual ~SetpointAction() = default;
  virtual void start(const DataManager& dm, const Setpoint& current) = 0;  // realtime
  // Returns false once the action has finished (a startup's duration is over).
  virtual bool update(const DataManager& dm, double t_s, Setpoint& sp) = 0;
  // Duration for startup actions (s); alert actions run until the phase ends.
  virtual double duration_s() const { return 0.0; }
};

// What a constraint measures; compared against its soft and hard limits.
struct PhaseView;
class ConstraintQuantity {
 public:
  virtual ~ConstraintQuantity() = default;
  virtual double value(const DataManager& dm, const PhaseView& phase) = 0;  // realtime
};

// What a constraint quantity may look at inside its phase.
struct PhaseView {
  const ControlLaw* law = nullptr;
  const Setpoint* setpoint = nullptr;
  double time_in_phase_s = 0.0;
};

}  // namespace dexphase::control
