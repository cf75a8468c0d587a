#include "dexphase/control/executive.hpp"

#include <exception>

namespace dexphase::control {

Executive::Executive(const TaskSpec& spec, const HandModel& hand, const SensorLayout& layout, const Registry& registry,
                     const ExecutiveOptions& options)
    : dm_(hand, layout, 1.0 / spec.control_rate_hz, options.gravity_B),
      task_(Task::compile(spec, hand, registry, dm_)),
      recorder_(options.recorder_capacity) {
  cmd_.resize(hand.dof());
}

const HandCommand& Executive::tick(std::chrono::nanoseconds t, const SensorFrame& frame) {
  TickContext ctx{t, dm_, cmd_, &recorder_};
  try {
    dm_.update(t, frame);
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
  cmd_.stamp = t;
  cmd_.sequence = ++sequence_;
  return cmd_;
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
  const int result = m.result();
  if (result < 0) return changed;
  if (&m == &task_->root()) {
    finish(ctx, result);
    return true;
  }
  Chain* parent = m.chain();
  if (!parent || parent->active() != &m) return changed;
  for (Exit& e : m.exits()) {
    if (e.source == Exit::Source::kOutcome && e.outcome == result) {
      parent->commit(ctx, e, 1.0);
      return true;
    }
  }
  // an outcome the manager does not map ends its own chain with the same outcome
  Exit pass;
  pass.source = Exit::Source::kOutcome;
  pass.event_name = task_->outcome_event(result);
  pass.outcome = result;
  pass.to.outcome = result;
  parent->commit(ctx, pass, 1.0);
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

void Executive::finish(TickContext& ctx, int outcome) {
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
  r.phase = task_->safe_phase() ? task_->safe_phase()->index() : -1;
  recorder_.push(r);
  safe_reason_ = reason;
  status_ = Status::kSafe;
  outcome_ = -1;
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
