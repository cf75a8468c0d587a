// Recorder: keeps every commit, alert, alert cancellation, startup end, constraint
// violation and the task's end, with its tick time, event, confidence and the phases left
// and entered.
//
// Storage is reserved up front; `push` never allocates. When the reserve is full,
// further records are counted in `dropped()` rather than stored, and a writer that
// drains the recorder off the tick path (`drain_to`) keeps it from filling.
#pragma once

#include <chrono>
#include <cstdint>
#include <vector>

#include "dexphase/control/core/index.hpp"

namespace dexphase::control {

enum class RecordKind {
  kCommit,      // an event committed: phase_from exits, phase_to entered (or an outcome)
  kAlert,       // an event crossed its preparatory threshold in `phase`
  kStartupEnd,  // `phase`'s startup action finished
  kViolation,   // a constraint of `phase` went past its soft or hard limit
  kBudgetSpent, // an exit's retry budget was spent; its `exhausted` target was taken
  kSafePhase,   // the task was moved to its safe phase (watchdog, operator, fault)
  kTaskEnd,     // the root manager finished with `outcome`
  kAlertCancel, // an alert with a `cancel` re-armed in `phase`: below preparatory - hysteresis
};
const char* to_string(RecordKind k);

struct Record {
  RecordKind kind = RecordKind::kCommit;
  std::chrono::nanoseconds t{0};
  EventIndex event;
  double confidence = 0.0;
  PhaseIndex phase;     // the phase concerned (alerts, startups, violations: that phase; commits: the phase left)
  PhaseIndex phase_to;  // commits: the phase entered, or invalid when the chain ended in an outcome
  OutcomeIndex outcome; // commits into an outcome and kTaskEnd
  int constraint = -1;  // violations: constraint index within `phase`
  double value = 0.0;   // violations: the measured quantity
  double limit = 0.0;   // violations: the limit passed
  bool hard = false;    // violations: hard (true) or soft
  int reason = -1;      // kSafePhase: index into the executive's reason table
};

class Recorder {
 public:
  explicit Recorder(std::size_t capacity = 1 << 16) { records_.reserve(capacity); }

  // realtime: never allocates
  void push(const Record& r) {
    if (records_.size() < records_.capacity()) {
      records_.push_back(r);
    } else {
      ++dropped_;
    }
  }
  const std::vector<Record>& records() const { return records_; }
  std::uint64_t dropped() const { return dropped_; }
  void clear() { records_.clear(); dropped_ = 0; }

 private:
  std::vector<Record> records_;
  std::uint64_t dropped_ = 0;
};

}  // namespace dexphase::control
