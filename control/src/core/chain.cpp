#include "dexphase/control/core/chain.hpp"

#include "dexphase/control/core/recorder.hpp"

namespace dexphase::control {

Chain::Chain(std::string name, ManagerPhase* manager, int index)
    : name_(std::move(name)), manager_(manager), index_(index) {}

void Chain::start(TickContext& ctx) {
  for (Phase* p : phases_)
    for (Exit& e : p->exits()) e.uses = 0;
  outcome_ = OutcomeIndex();
  active_ = nullptr;
  Target entry;
  entry.phase = entry_;
  go(ctx, entry, nullptr);
}

void Chain::halt(TickContext& ctx) {
  if (active_) active_->exit(ctx);
  active_ = nullptr;
}

void Chain::commit(TickContext& ctx, Exit& exit, double confidence) {
  Phase* from = active_;
  Target target = exit.to;
  if (exit.retries >= 0) {
    if (exit.uses >= exit.retries) {
      target = exit.exhausted;
      if (ctx.recorder) {
        Record r;
        r.kind = RecordKind::kBudgetSpent;
        r.t = ctx.t;
        r.event = exit.event_name;
        r.confidence = confidence;
        r.phase = from ? from->index() : PhaseIndex();
        ctx.recorder->push(r);
      }
    } else {
      ++exit.uses;
    }
  }
  if (ctx.recorder) {
    Record r;
    r.kind = RecordKind::kCommit;
    r.t = ctx.t;
    r.event = exit.event_name;
    r.confidence = confidence;
    r.phase = from ? from->index() : PhaseIndex();
    r.phase_to = target.phase ? target.phase->index() : PhaseIndex();
    r.outcome = target.phase ? OutcomeIndex() : target.outcome;
    ctx.recorder->push(r);
  }
  if (from) from->exit(ctx, exit, confidence);
  active_ = nullptr;
  go(ctx, target, from);
}

void Chain::go(TickContext& ctx, const Target& target, const Phase* from) {
  if (target.phase) {
    active_ = target.phase;
    outcome_ = target.phase->outcome();  // a terminal phase reports its outcome on entry
    target.phase->enter(ctx, from);
  } else {
    outcome_ = target.outcome;
  }
}

}  // namespace dexphase::control
