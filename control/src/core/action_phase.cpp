#include "dexphase/control/core/action_phase.hpp"

#include "dexphase/control/core/data_manager.hpp"
#include "dexphase/control/core/recorder.hpp"

namespace dexphase::control {

void ControlLaw::continue_from(const DataManager&, const HandCommand&, Eigen::VectorXd&) const {}

ActionPhase::ActionPhase(std::string name, std::string path, PhaseIndex index, std::vector<int> fingers,
                         std::vector<int> dofs)
    : Phase(std::move(name), std::move(path), PhaseType::kAction, index), fingers_(std::move(fingers)),
      dofs_(std::move(dofs)) {
  setpoint_.resize(0, 0);
}

void ActionPhase::set_law(std::unique_ptr<ControlLaw> law) {
  law_ = std::move(law);
  const int n = law_ ? law_->motion_size() : 0;
  setpoint_.resize(n, law_ ? law_->force_size() : 0);
  measured_x_ = Eigen::VectorXd::Zero(n);
  measured_xd_ = Eigen::VectorXd::Zero(n);
  taken_.resize(n, law_ ? law_->force_size() : 0);
  offset_ = Eigen::VectorXd::Zero(n);
  if (law_) law_->initial_setpoint(setpoint_);
}

SetpointAction* ActionPhase::add_alert_action(std::unique_ptr<SetpointAction> a) {
  alert_actions_.push_back(std::move(a));
  return alert_actions_.back().get();
}

void ActionPhase::on_enter(TickContext& ctx, const Phase*) {
  override_ = nullptr;
  offset_.setZero();
  offset_set_ = false;
  startup_done_ = false;
  trajectory_done_ = false;
  for (Constraint& c : constraints_) c.reset();
  if (law_) {
    // continue from the hand's last command: no step in the setpoint
    law_->initial_setpoint(setpoint_);
    law_->measure(ctx.dm, setpoint_.x, measured_xd_);
    law_->continue_from(ctx.dm, ctx.cmd, setpoint_.x);
    setpoint_.xd.setZero();
    setpoint_.xdd.setZero();
  }
  if (startup_) {
    startup_running_ = true;
    startup_t0_ = ctx.t;
    startup_->start(ctx.dm, setpoint_);
  } else {
    startup_running_ = false;
    trajectory_t0_ = ctx.t;
    if (trajectory_) trajectory_->start(ctx.dm, setpoint_);
  }
}

void ActionPhase::on_exit(TickContext&) {
  override_ = nullptr;
  startup_running_ = false;
}

void ActionPhase::pre_evaluate(TickContext& ctx) {
  PhaseView view;
  view.law = law_.get();
  view.setpoint = &setpoint_;
  view.time_in_phase_s = time_in_phase_s(ctx.t);
  for (std::size_t i = 0; i < constraints_.size(); ++i) {
    Constraint& c = constraints_[i];
    const Constraint::State& s = c.evaluate(ctx.dm, view);
    if (!ctx.recorder) continue;
    // a soft and a hard onset in one tick are two records, soft first
    for (int hard = 0; hard < 2; ++hard) {
      if (!(hard ? s.hard_onset : s.soft_onset)) continue;
      Record r;
      r.kind = RecordKind::kViolation;
      r.t = ctx.t;
      r.phase = index();
      r.constraint = static_cast<int>(i);
      r.value = s.value;
      r.hard = hard != 0;
      r.limit = hard ? *c.hard_limit() : *c.soft_limit();
      r.event = hard ? c.event() : EventIndex();
      ctx.recorder->push(r);
    }
  }
}

void ActionPhase::on_alert(TickContext& ctx, Exit& exit) {
  if (!exit.alert || startup_running_) return;
  override_ = exit.alert;
  override_t0_ = ctx.t;
  if (exit.cancel == Exit::Cancel::kResume) taken_ = setpoint_;  // sized alike: no allocation
  override_->start(ctx.dm, setpoint_);
}

void ActionPhase::on_alert_cancel(TickContext& ctx, Exit& exit) {
  // only the alert that drives the setpoint gives it back (not one a later alert replaced,
  // nor one that fired while the startup ran)
  if (exit.cancel != Exit::Cancel::kResume || override_ != exit.alert || !override_) return;
  override_ = nullptr;
  // the trajectory's clock goes on from the tick the alert took over; its position from
  // where the alert left the setpoint
  trajectory_t0_ += ctx.t - override_t0_;
  offset_ += setpoint_.x - taken_.x;
  offset_set_ = true;
  setpoint_.f = taken_.f;
  setpoint_.kp = taken_.kp;
  setpoint_.kd = taken_.kd;
}

void ActionPhase::update(TickContext& ctx) {
  if (!law_) return;
  const double dt = ctx.dm.dt_s();
  if (startup_running_) {
    const double t = std::chrono::duration<double>(ctx.t - startup_t0_).count();
    if (!startup_->update(ctx.dm, t, setpoint_)) {
      startup_running_ = false;
      startup_done_ = true;
      if (ctx.recorder) {
        Record r;
        r.kind = RecordKind::kStartupEnd;
        r.t = ctx.t;
        r.phase = index();
        ctx.recorder->push(r);
      }
      trajectory_t0_ = ctx.t;
      if (trajectory_) trajectory_->start(ctx.dm, setpoint_);
    }
  } else if (override_) {
    override_->update(ctx.dm, std::chrono::duration<double>(ctx.t - override_t0_).count(), setpoint_);
  } else if (trajectory_) {
    // soft reactions: hold freezes the trajectory's clock while violated
    bool hold = false, back_off = false;
    for (const Constraint& c : constraints_) {
      if (!c.state().soft) continue;
      hold |= c.reaction() == Constraint::Reaction::kHold;
      back_off |= c.reaction() == Constraint::Reaction::kBackOff;
    }
    if (hold || back_off) trajectory_t0_ += std::chrono::duration_cast<std::chrono::nanoseconds>(
                              std::chrono::duration<double>(dt));
    const double t = std::chrono::duration<double>(ctx.t - trajectory_t0_).count();
    if (!hold && !back_off) {
      trajectory_->sample(t, setpoint_);
      if (offset_set_) setpoint_.x += offset_;
      trajectory_done_ = trajectory_->done(t);
    } else {
      setpoint_.xd.setZero();
      setpoint_.xdd.setZero();
    }
    if (back_off) {
      // move the setpoint a tenth of the way back toward the measured state each tick
      law_->measure(ctx.dm, measured_x_, measured_xd_);
      setpoint_.x += 0.1 * (measured_x_ - setpoint_.x);
    }
  }
  law_->compute(ctx.dm, setpoint_, ctx.cmd);
  law_->publish(ctx.dm, setpoint_, ctx.dm.command_context());
}

}  // namespace dexphase::control
