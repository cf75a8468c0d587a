#include "dexphase/control/core/action_phase.hpp"

#include <algorithm>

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
  backoff_ = Eigen::VectorXd::Zero(n);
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
  backoff_.setZero();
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
  override_paused_ = std::chrono::nanoseconds(0);
  if (exit.cancel == Exit::Cancel::kResume) taken_ = setpoint_;  // sized alike: no allocation
  override_->start(ctx.dm, setpoint_);
  // the alert starts from the backed-off setpoint; a resumed trajectory keeps the back-off
  offset_ += backoff_;
  offset_set_ = offset_set_ || !backoff_.isZero();
  backoff_.setZero();
}

void ActionPhase::on_alert_cancel(TickContext& ctx, Exit& exit) {
  // only the alert that drives the setpoint gives it back (not one a later alert replaced,
  // nor one that fired while the startup ran)
  if (exit.cancel != Exit::Cancel::kResume || override_ != exit.alert || !override_) return;
  override_ = nullptr;
  // the trajectory's clock goes on from the tick the alert took over; its position from
  // where the alert left the setpoint
  trajectory_t0_ += ctx.t - override_t0_;
  offset_ += setpoint_.x - taken_.x;  // with what a back-off moved during the alert
  offset_set_ = true;
  backoff_.setZero();
  setpoint_.f = taken_.f;
  setpoint_.kp = taken_.kp;
  setpoint_.kd = taken_.kd;
}

ActionPhase::Reactions ActionPhase::soft_reactions() const {
  Reactions r;
  for (const Constraint& c : constraints_) {
    if (!c.state().soft) continue;
    if (c.reaction() == Constraint::Reaction::kHold) r.hold = true;
    if (c.reaction() != Constraint::Reaction::kBackOff) continue;
    r.back_off = true;
    r.speed = std::max(r.speed, c.back_off().speed);
    r.force_rate = std::max(r.force_rate, c.back_off().force_rate);
  }
  return r;
}

void ActionPhase::drive(TickContext& ctx, bool frozen) {
  const auto dt = std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(ctx.dm.dt_s()));
  if (frozen) {
    if (startup_running_) {
      startup_t0_ += dt;
    } else if (override_) {
      override_paused_ += dt;
    } else {
      trajectory_t0_ += dt;
    }
    setpoint_.xd.setZero();
    setpoint_.xdd.setZero();
    return;
  }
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
      // the trajectory starts from the setpoint as it is, back-off included
      setpoint_.x += backoff_;
      backoff_.setZero();
      trajectory_t0_ = ctx.t;
      if (trajectory_) trajectory_->start(ctx.dm, setpoint_);
    }
  } else if (override_) {
    override_->update(ctx.dm, std::chrono::duration<double>(ctx.t - override_t0_ - override_paused_).count(),
                      setpoint_);
  } else if (trajectory_) {
    const double t = std::chrono::duration<double>(ctx.t - trajectory_t0_).count();
    trajectory_->sample(t, setpoint_);
    if (offset_set_) setpoint_.x += offset_;
    trajectory_done_ = trajectory_->done(t);
  }
}

void ActionPhase::back_off(TickContext& ctx, const Reactions& r) {
  // each coordinate toward its measured value, by at most its rate times the period
  law_->measure(ctx.dm, measured_x_, measured_xd_);
  const double dt = ctx.dm.dt_s();
  for (Eigen::Index i = 0; i < setpoint_.x.size(); ++i) {
    double speed = r.speed;
    const double kp = i < setpoint_.kp.size() ? setpoint_.kp[i] : 0.0;
    if (r.force_rate > 0.0 && kp > 0.0) speed = std::max(speed, r.force_rate / kp);
    const double step = std::clamp(measured_x_[i] - setpoint_.x[i], -speed * dt, speed * dt);
    setpoint_.x[i] += step;
    backoff_[i] += step;
  }
}

void ActionPhase::update(TickContext& ctx) {
  if (!law_) return;
  const Reactions r = soft_reactions();
  // the driver works on its own setpoint; the back-off rides on top of it
  setpoint_.x -= backoff_;
  drive(ctx, r.hold || r.back_off);
  setpoint_.x += backoff_;
  if (r.back_off) back_off(ctx, r);
  law_->compute(ctx.dm, setpoint_, ctx.cmd);
  law_->publish(ctx.dm, setpoint_, ctx.dm.command_context());
}

}  // namespace dexphase::control
