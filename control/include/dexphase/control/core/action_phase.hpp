// ActionPhase: controls fingers or the grasped object. It holds a control law, a
// trajectory of force and motion setpoints with variable gains, explicit constraints, a
// startup action and alert actions (paper section 3).
//
// Setpoint pipeline per tick: the startup action while it runs, then the alert action
// that last fired, otherwise the trajectory; soft-violated constraints adjust it
// (reaction); the law turns it into the command of the phase's joints.
// On entry the setpoint continues the hand's last command (no step).
//
// Soft reactions act whichever of the three drives the setpoint. While a `hold` or
// `back_off` constraint is past its soft limit the driver's clock stops and the driver is
// not updated (its setpoint holds, velocity and acceleration zero); `back_off` also moves
// the setpoint toward the measured state, each coordinate by at most its rate times the
// period. What the back-off moved stays as an offset on the driver's setpoint: once the
// violation is over the driver goes on from where the setpoint is (no step), and a driver
// that takes over (the trajectory after the startup, an alert) starts from there.
//
// An alert declared with `cancel: resume` gives the setpoint back to the trajectory when
// it is cancelled: the trajectory's clock, frozen while the alert ran, goes on from the
// tick the alert took over, and its position is offset by how far the alert moved the
// setpoint, so the motion goes on from where the setpoint is (no step) with the
// trajectory's own velocity profile; the force and gains the alert found are restored.
// The offset stays for the rest of the phase (a target trajectory ends that far from its
// target).
#pragma once

#include <memory>
#include <vector>

#include "dexphase/control/core/constraint.hpp"
#include "dexphase/control/core/phase.hpp"
#include "dexphase/control/core/plugins.hpp"

namespace dexphase::control {

class ActionPhase final : public Phase {
 public:
  ActionPhase(std::string name, std::string path, PhaseIndex index, std::vector<int> fingers,
              std::vector<int> dofs);

  const std::vector<int>& fingers() const { return fingers_; }
  const std::vector<int>& dofs() const { return dofs_; }
  const Setpoint& setpoint() const { return setpoint_; }
  const ControlLaw* law() const { return law_.get(); }
  std::vector<Constraint>& constraints() { return constraints_; }
  const std::vector<Constraint>& constraints() const { return constraints_; }
  bool startup_running() const { return startup_running_; }
  bool alert_override() const { return override_ != nullptr; }

  void update(TickContext& ctx) override;
  bool trajectory_done() const override { return trajectory_done_; }
  bool startup_done() const override { return startup_done_; }
  bool constraint_hard(int i) const override { return constraints_[static_cast<std::size_t>(i)].state().hard; }

  // --- set-up (Task::compile) ---
  void set_law(std::unique_ptr<ControlLaw> law);
  void set_trajectory(std::unique_ptr<Trajectory> t) { trajectory_ = std::move(t); }
  void set_startup(std::unique_ptr<SetpointAction> s) { startup_ = std::move(s); }
  // Keeps the action; returns it for an Exit to point at.
  SetpointAction* add_alert_action(std::unique_ptr<SetpointAction> a);
  void add_constraint(Constraint c) { constraints_.push_back(std::move(c)); }

 protected:
  void on_enter(TickContext& ctx, const Phase* from) override;
  void on_exit(TickContext& ctx) override;
  void pre_evaluate(TickContext& ctx) override;
  void on_alert(TickContext& ctx, Exit& exit) override;
  void on_alert_cancel(TickContext& ctx, Exit& exit) override;

 private:
  struct Reactions {
    bool hold = false;
    bool back_off = false;
    double speed = 0.0;       // largest back-off speed of the violated constraints
    double force_rate = 0.0;  // largest back-off force rate of the violated constraints
  };
  Reactions soft_reactions() const;
  // Runs the startup, the alert or the trajectory; frozen: their clocks stop instead.
  void drive(TickContext& ctx, bool frozen);
  void back_off(TickContext& ctx, const Reactions& r);

  std::vector<int> fingers_;
  std::vector<int> dofs_;
  std::unique_ptr<ControlLaw> law_;
  std::unique_ptr<Trajectory> trajectory_;
  std::unique_ptr<SetpointAction> startup_;
  std::vector<std::unique_ptr<SetpointAction>> alert_actions_;
  std::vector<Constraint> constraints_;

  Setpoint setpoint_;
  Eigen::VectorXd measured_x_, measured_xd_;
  // resume: the setpoint the alert took over, and the trajectory's position offset
  Setpoint taken_;
  Eigen::VectorXd offset_;
  bool offset_set_ = false;
  // back_off: how far the reactions moved the setpoint from where its driver puts it
  Eigen::VectorXd backoff_;
  SetpointAction* override_ = nullptr;
  bool startup_running_ = false;
  bool startup_done_ = false;
  bool trajectory_done_ = false;
  std::chrono::nanoseconds startup_t0_{0}, trajectory_t0_{0}, override_t0_{0};
  std::chrono::nanoseconds override_paused_{0};  // the alert's clock stopped by reactions
};

}  // namespace dexphase::control
