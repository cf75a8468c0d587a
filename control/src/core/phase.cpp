#include "dexphase/control/core/phase.hpp"

#include <limits>

#include "dexphase/control/core/data_manager.hpp"
#include "dexphase/control/core/event.hpp"
#include "dexphase/control/core/recorder.hpp"

namespace dexphase::control {
namespace {

// an alert, or its cancellation, of exit `e` in `phase` at confidence c
void record_alert(TickContext& ctx, RecordKind kind, const Exit& e, double c, PhaseIndex phase) {
  if (!ctx.recorder) return;
  Record r;
  r.kind = kind;
  r.t = ctx.t;
  r.event = e.event_name;
  r.confidence = c;
  r.phase = phase;
  ctx.recorder->push(r);
}

}  // namespace

// built-in sources are binary (0 or 1): they commit at 0.5 and raise no alert
double Exit::preparatory() const {
  return event ? event->preparatory() : std::numeric_limits<double>::infinity();
}
double Exit::commitment() const { return event ? event->commitment() : 0.5; }
double Exit::hysteresis() const { return event ? event->hysteresis() : 0.0; }
std::int64_t Exit::persistence_ticks() const { return event ? event->persistence_ticks() : 0; }

Phase::Phase(std::string name, std::string path, PhaseType type, PhaseIndex index)
    : name_(std::move(name)), path_(std::move(path)), type_(type), index_(index) {}

void Phase::enter(TickContext& ctx, const Phase* from) {
  // confidences reset on every phase shift
  for (Exit& e : exits_) {
    e.confidence = 0.0;
    e.armed = true;
    e.over = 0;
  }
  active_ = true;
  entered_at_ = ctx.t;
  on_enter(ctx, from);
}

void Phase::exit(TickContext& ctx) {
  on_exit(ctx);
  for (Exit& e : exits_) e.confidence = 0.0;
  active_ = false;
}

void Phase::exit(TickContext& ctx, const Exit& committed, double confidence) {
  committed_.event = committed.event_name;
  committed_.confidence = confidence;
  committed_.t = ctx.t;
  ++committed_.count;
  exit(ctx);
}

int Phase::evaluate(TickContext& ctx) {
  pre_evaluate(ctx);
  const double tip = time_in_phase_s(ctx.t);
  int best = -1;
  double best_confidence = -1.0;
  for (std::size_t i = 0; i < exits_.size(); ++i) {
    Exit& e = exits_[i];
    double c = 0.0;
    switch (e.source) {
      case Exit::Source::kEvent: c = e.event->confidence(ctx.dm, tip); break;
      case Exit::Source::kBuiltin: c = e.builtin->fired(*this, tip) ? 1.0 : 0.0; break;
      case Exit::Source::kConstraint: c = constraint_hard(e.constraint) ? 1.0 : 0.0; break;
      case Exit::Source::kOutcome: c = 0.0; break;  // managers: settled by the executive
    }
    e.confidence = c;

    // alert: once at the preparatory threshold, re-armed below it with hysteresis
    if (e.armed && c >= e.preparatory()) {
      e.armed = false;
      record_alert(ctx, RecordKind::kAlert, e, c, index_);
      on_alert(ctx, e);
    } else if (!e.armed && c < e.preparatory() - e.hysteresis()) {
      e.armed = true;
      if (e.cancel != Exit::Cancel::kNone) {
        record_alert(ctx, RecordKind::kAlertCancel, e, c, index_);
        on_alert_cancel(ctx, e);
      }
    }

    // persistence: the ticks in a row at or above commitment, this one included
    e.over = c >= e.commitment() ? e.over + 1 : 0;
    // commitment: highest confidence wins; strict '>' keeps declaration order on ties
    if (e.over > e.persistence_ticks() && c > best_confidence) {
      best = static_cast<int>(i);
      best_confidence = c;
    }
  }
  return best;
}

}  // namespace dexphase::control
