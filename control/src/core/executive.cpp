#include "dexphase/control/core/executive.hpp"

#include <cmath>
#include <cstdio>
#include <exception>
#include <stdexcept>

namespace dexphase::control {

namespace {

constexpr const char* kNonFiniteReason = "a non-finite value on the tick path (see fault)";

// the first of the first `n` entries of `v` that is not finite, -1 when all are
int first_non_finite_of(const Eigen::VectorXd& v, int n, double& value) {
  const int m = std::min(n, static_cast<int>(v.size()));
  for (int i = 0; i < m; ++i)
    if (!std::isfinite(v[i])) {
      value = v[i];
      return i;
    }
  return -1;
}

}  // namespace

Executive::Executive(const TaskSpec& spec, const HandModel& hand, const SensorLayout& layout, const Registry& registry,
                     const ExecutiveOptions& options)
    : dm_(hand, layout, spec.control_period_s(), options.gravity_B),
      task_(Task::compile(spec, hand, registry, dm_)),
      recorder_(options.recorder_capacity),
      limits_(CommandLimits::of(hand)) {
  cmd_.resize(hand.dof());
  fault_.reserve(512);
  // the names the signal log gives the frame's and the command's values (task_signals.cpp)
  const std::vector<std::string> joints = hand.dof_names();
  for (const char* k : {"q.", "qd.", "tau."})
    for (const std::string& j : joints) value_columns_.push_back(k + j);
  for (const Finger& f : hand.fingers())
    for (const char* a : {".x", ".y", ".z"}) value_columns_.push_back("tip_force." + f.name + a);
  for (const Finger& f : hand.fingers()) value_columns_.push_back("skin_peak." + f.name);
  for (const Finger& f : hand.fingers()) value_columns_.push_back("stress_rate." + f.name);
  command0_ = value_columns_.size();
  for (const char* k : {"cmd.tau_ff.", "cmd.q_des.", "cmd.qd_des.", "cmd.kp.", "cmd.kd."})
    for (const std::string& j : joints) value_columns_.push_back(k + j);
}

int Executive::first_non_finite(const SensorFrame& f, double& value) const {
  const int dof = dm_.hand().dof();
  const int fingers = static_cast<int>(dm_.hand().fingers().size());
  int base = 0;
  for (const Eigen::VectorXd* v : {&f.q, &f.qd, &f.tau}) {
    const int i = first_non_finite_of(*v, dof, value);
    if (i >= 0) return base + i;
    base += dof;
  }
  for (int k = 0; k < std::min(fingers, static_cast<int>(f.tip_force.cols())); ++k)
    for (int a = 0; a < 3; ++a)
      if (!std::isfinite(f.tip_force(a, k))) {
        value = f.tip_force(a, k);
        return base + 3 * k + a;
      }
  base += 3 * fingers;
  for (int k = 0; k < std::min(fingers, static_cast<int>(f.skin_accel.rows())); ++k)
    for (Eigen::Index s = 0; s < f.skin_accel.cols(); ++s)
      if (!std::isfinite(f.skin_accel(k, s))) {
        value = f.skin_accel(k, s);
        return base + k;
      }
  base += fingers;
  const int i = first_non_finite_of(f.stress_rate, fingers, value);
  return i >= 0 ? base + i : -1;
}

int Executive::first_non_finite_command(double& value) const {
  const int dof = dm_.hand().dof();
  int base = static_cast<int>(command0_);
  for (const Eigen::VectorXd* v : {&cmd_.tau_ff, &cmd_.q_des, &cmd_.qd_des, &cmd_.kp, &cmd_.kd}) {
    const int i = first_non_finite_of(*v, dof, value);
    if (i >= 0) return base + i;
    base += dof;
  }
  return -1;
}

void Executive::fault_non_finite(std::chrono::nanoseconds t, const char* column, double value) {
  if (non_finite_column_) return;
  non_finite_column_ = column;
  non_finite_t_ = t;
  // formatted into the reserved string: no allocation on this path
  char text[256];
  const char* shown = std::isnan(value) ? "nan" : !std::isinf(value) ? "finite" : value > 0 ? "inf" : "-inf";
  std::snprintf(text, sizeof text, "non-finite value: %s = %s at t = %.3f s", column, shown,
                std::chrono::duration<double>(t).count());
  if (fault_.empty()) fault_.assign(text);
  enter_safe_phase(t, kNonFiniteReason);
}

const HandCommand& Executive::tick(std::chrono::nanoseconds t, const SensorFrame& frame) {
  TickContext ctx{t, dm_, cmd_, &recorder_};
  const std::size_t first_record = recorder_.records().size();  // this tick's records follow
  // a non-finite reading never reaches the data manager: the safe phase runs on the last
  // finite state
  double value = 0.0;
  const int bad = first_non_finite(frame, value);
  if (bad >= 0 && !non_finite_column_) {
    fault_non_finite(t, value_columns_[static_cast<std::size_t>(bad)].c_str(), value);
    started_ = true;
  } else {
    try {
      if (bad < 0) dm_.update(t, frame);
      if (status_ == Status::kSafe) {
        if (task_->safe_phase()) task_->safe_phase()->update(ctx);
      } else if (!started_) {
        // the first tick enters the root: confidences start at zero, the entry phases command
        started_ = true;
        task_->root().enter(ctx, nullptr);
        control(ctx, task_->root());
      } else {
        if (status_ == Status::kRunning) {
          evaluate(ctx, task_->root());
          // outcomes settle bottom up; a settled manager may end its parent's chain in turn
          for (std::size_t guard = 0; guard <= task_->phases().size() && status_ == Status::kRunning; ++guard)
            if (!settle(ctx, task_->root())) break;
        }
        control(ctx, task_->root());
      }
    } catch (const std::exception& e) {
      // a faulty part must not take the loop down: record why and go to the safe phase
      fault_ = e.what();
      enter_safe_phase(t, "a task part threw on the tick path (see fault)");
    }
  }
  // the command: a non-finite entry is a fault; the safe phase's own falls back to relaxed
  const int bad_cmd = first_non_finite_command(value);
  if (bad_cmd >= 0 && status_ != Status::kSafe)
    fault_non_finite(t, value_columns_[static_cast<std::size_t>(bad_cmd)].c_str(), value);
  if (status_ == Status::kSafe && first_non_finite_command(value) >= 0) {
    // relaxed, and targets that do not act with zero gains made finite all the same (the
    // data manager's state is the last finite one)
    cmd_.relax();
    const Eigen::VectorXd& q = dm_.sensors().q;
    for (Eigen::Index j = 0; j < cmd_.q_des.size(); ++j) {
      if (!std::isfinite(cmd_.q_des[j])) cmd_.q_des[j] = j < q.size() ? q[j] : 0.0;
      if (!std::isfinite(cmd_.qd_des[j])) cmd_.qd_des[j] = 0.0;
    }
  }
  // within the hand's limits: what a plant would refuse (command_guard) is never sent
  if (saturate_command(cmd_, limits_)) ++saturated_ticks_;
  if (!anchors_.empty()) note_marks(t, first_record);
  cmd_.stamp = t;
  cmd_.sequence = ++sequence_;
  return cmd_;
}

void Executive::set_world_anchors(const std::vector<std::pair<bool, std::string>>& anchors) {
  if (anchors.size() > 64)
    throw std::invalid_argument("Executive::set_world_anchors: " + std::to_string(anchors.size()) +
                                " anchors, at most 64");
  std::vector<Anchor> out;
  for (const auto& [is_event, name] : anchors) {
    Anchor a;
    if (is_event) {
      a.event = task_->event_index(name);
      if (!a.event.is_valid()) throw std::invalid_argument("Executive::set_world_anchors: no event `" + name + "`");
    } else {
      a.phase = task_->find_phase(name);
      if (!a.phase) throw std::invalid_argument("Executive::set_world_anchors: no phase `" + name + "`");
    }
    out.push_back(a);
  }
  anchors_ = std::move(out);
  mark_t_.assign(anchors_.size(), std::chrono::nanoseconds(-1));
  cmd_.marks = 0;
}

void Executive::note_marks(std::chrono::nanoseconds t, std::size_t first_record) {
  const std::vector<Record>& records = recorder_.records();
  for (std::size_t i = 0; i < anchors_.size(); ++i) {
    const std::uint64_t bit = std::uint64_t{1} << i;
    if (cmd_.marks & bit) continue;
    const Anchor& a = anchors_[i];
    bool now = false;
    if (a.phase) {
      now = a.phase->active();
    } else {
      for (std::size_t r = first_record; r < records.size() && !now; ++r)
        now = records[r].kind == RecordKind::kCommit && records[r].event == a.event;
    }
    if (!now) continue;
    cmd_.marks |= bit;
    mark_t_[i] = t;
  }
  dm_.note_world_marks(cmd_.marks, t);
}

void Executive::evaluate(TickContext& ctx, Phase& p) {
  const int commit = p.evaluate(ctx);
  if (commit >= 0 && p.chain()) {
    Exit& e = p.exits()[static_cast<std::size_t>(commit)];
    p.chain()->commit(ctx, e, e.confidence);
    return;  // the phase left: nothing under it runs this tick
  }
  if (auto* m = dynamic_cast<ManagerPhase*>(&p)) {
    for (Chain* c : m->chains())
      if (Phase* a = c->active()) evaluate(ctx, *a);
  }
}

bool Executive::settle(TickContext& ctx, ManagerPhase& m) {
  bool changed = false;
  for (Chain* c : m.chains()) {
    Phase* a = c->active();
    if (auto* sub = dynamic_cast<ManagerPhase*>(a)) changed |= settle(ctx, *sub);
  }
  // the manager's outcome rule decides; the root's outcome ends the task
  const OutcomeIndex result = m.result();
  if (!result.is_valid()) return changed;
  if (&m == &task_->root()) {
    finish(ctx, result);
    return true;
  }
  Chain* parent = m.chain();
  if (!parent || parent->active() != &m) return changed;
  parent->commit(ctx, *m.outcome_exit(), ManagerPhase::kOutcomeConfidence);
  return true;
}

void Executive::control(TickContext& ctx, Phase& p) {
  if (auto* m = dynamic_cast<ManagerPhase*>(&p)) {
    for (Chain* c : m->chains())
      if (Phase* a = c->active()) control(ctx, *a);
    return;
  }
  p.update(ctx);
}

void Executive::finish(TickContext& ctx, OutcomeIndex outcome) {
  status_ = Status::kFinished;
  outcome_ = outcome;
  Record r;
  r.kind = RecordKind::kTaskEnd;
  r.t = ctx.t;
  r.outcome = outcome;
  r.phase = task_->root().index();
  recorder_.push(r);
}

void Executive::enter_safe_phase(std::chrono::nanoseconds t, const char* reason) {
  if (status_ == Status::kSafe) return;
  TickContext ctx{t, dm_, cmd_, &recorder_};
  Record r;
  r.kind = RecordKind::kSafePhase;
  r.t = t;
  r.phase = task_->safe_phase() ? task_->safe_phase()->index() : PhaseIndex();
  recorder_.push(r);
  safe_reason_ = reason;
  status_ = Status::kSafe;
  outcome_ = OutcomeIndex();
  try {
    if (task_->root().active()) task_->root().exit(ctx);
    if (ActionPhase* safe = task_->safe_phase()) {
      safe->enter(ctx, nullptr);
      safe->update(ctx);
      return;
    }
  } catch (const std::exception& e) {
    if (fault_.empty()) fault_ = e.what();
  }
  cmd_.relax();
}

std::string Executive::outcome_name() const {
  switch (status_) {
    case Status::kRunning: return "running";
    case Status::kSafe: return "aborted";
    case Status::kFinished: return task_->outcome_name(outcome_);
  }
  return "?";
}

std::vector<const Phase*> Executive::active_phases() const {
  std::vector<const Phase*> out;
  for (const auto& p : task_->phases())
    if (p->active()) out.push_back(p.get());
  return out;
}

std::string Executive::active_summary() const {
  std::string out;
  for (const auto& p : task_->phases()) {
    if (!p->active() || p->type() != PhaseType::kAction) continue;
    out += (out.empty() ? "" : " | ") + p->path();
  }
  return out;
}

}  // namespace dexphase::control
