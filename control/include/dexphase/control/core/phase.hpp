// Phase: a segment of a task in which one set of constraints is active, ended by events.
//
// A phase stores its exits (event -> next phase, in declaration order), owns the
// per-phase state of the events it monitors (confidence, alert arming), and fills hooks.
// The framework owns the sequence: enter (confidences reset, startup begins), evaluate
// (confidences, alerts, commitment), update (control), exit. No phase can forget a step.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "dexphase/control/core/builtin_event.hpp"
#include "dexphase/control/core/hand_backend.hpp"
#include "dexphase/control/core/index.hpp"
#include "dexphase/control/core/plugins.hpp"
#include "dexphase/control/spec/task_spec.hpp"

namespace dexphase::control {

class Chain;
class DataManager;
class Event;
class Phase;
class Recorder;

// Everything a phase may touch during one tick.
struct TickContext {
  std::chrono::nanoseconds t{0};
  DataManager& dm;
  HandCommand& cmd;
  Recorder* recorder = nullptr;
};

// Where an exit leads.
struct Target {
  Phase* phase = nullptr;  // a phase of the same chain, or
  OutcomeIndex outcome;    // a terminal outcome of the chain
};

// An event -> next-phase arc and the state of its event within this phase.
struct Exit {
  enum class Source {
    kEvent,           // a declared event's confidence
    kBuiltin,         // a built-in event (timeout, trajectory_done, ...: builtin_event.hpp)
    kConstraint,      // a hard violation of one of the phase's constraints
    kOutcome,         // managers: their sub-chains ended with this outcome
  };
  Source source = Source::kEvent;
  EventIndex event_name;
  const Event* event = nullptr;   // kEvent
  const BuiltinEvent* builtin = nullptr;  // kBuiltin
  int constraint = -1;            // kConstraint: index among the phase's constraints
  OutcomeIndex outcome;           // kOutcome: the outcome this exit maps
  Target to;
  int retries = -1;               // budget per activation of the chain; -1: none
  Target exhausted;
  SetpointAction* alert = nullptr;  // action run at the preparatory threshold (action phases)
  // What re-arming the alert does (the alert's `cancel`): nothing, or cancel it (an
  // alert_cancel record) and resume the trajectory the alert's action took over.
  enum class Cancel { kNone, kResume };
  Cancel cancel = Cancel::kNone;

  // state
  double confidence = 0.0;
  bool armed = true;  // alert re-arms below preparatory - hysteresis
  std::int64_t over = 0;  // ticks in a row at or above commitment (persistence)
  int uses = 0;       // times taken in this activation of the chain

  double preparatory() const;
  double commitment() const;
  double hysteresis() const;
  // ticks the confidence must stay at or above commitment after reaching it (event.hpp)
  std::int64_t persistence_ticks() const;
};

class Phase {
 public:
  // The last commitment out of the phase: the event committed, its confidence at that
  // moment (Exit::confidence resets when the phase exits) and the tick; `count` counts
  // the phase's commitments over the run, so a reader sees each one once.
  struct Commitment {
    EventIndex event;
    double confidence = 0.0;
    std::chrono::nanoseconds t{0};
    std::uint64_t count = 0;
  };

  Phase(std::string name, std::string path, PhaseType type, PhaseIndex index);
  virtual ~Phase() = default;
  Phase(const Phase&) = delete;
  Phase& operator=(const Phase&) = delete;

  const std::string& name() const { return name_; }
  // "Top/Acquire/ExtendL": the managers above it and its name.
  const std::string& path() const { return path_; }
  PhaseType type() const { return type_; }
  PhaseIndex index() const { return index_; }
  Chain* chain() const { return chain_; }
  // a terminal phase's outcome (invalid for the others)
  OutcomeIndex outcome() const { return outcome_; }
  bool terminal() const { return outcome_.is_valid(); }
  std::optional<double> timeout_s() const { return timeout_s_; }
  std::vector<Exit>& exits() { return exits_; }
  const std::vector<Exit>& exits() const { return exits_; }
  bool active() const { return active_; }
  std::chrono::nanoseconds entered_at() const { return entered_at_; }
  // Kept after the phase exited, for the records (signals' `conf.<event>` of the tick).
  const Commitment& committed() const { return committed_; }
  double time_in_phase_s(std::chrono::nanoseconds t) const {
    return std::chrono::duration<double>(t - entered_at_).count();
  }

  // --- framework steps (realtime) ---
  // Reset the exits' confidences and alert arming, then on_enter. `from` is the phase
  // that exited to make way (null at a chain's start).
  void enter(TickContext& ctx, const Phase* from);
  void exit(TickContext& ctx);
  // Leave by `committed`, its event committed with `confidence`: keep the commitment, exit.
  void exit(TickContext& ctx, const Exit& committed, double confidence);
  // Update every exit's confidence, run and cancel alerts, and return the index of the
  // exit to commit (highest confidence over its commitment threshold among the exits whose
  // persistence is met; ties go to declaration order), or -1.
  int evaluate(TickContext& ctx);
  // Control step (action phases write their command; managers do nothing here).
  virtual void update(TickContext&) {}

  // Built-in event sources.
  virtual bool trajectory_done() const { return false; }
  virtual bool startup_done() const { return false; }
  virtual bool constraint_hard(int) const { return false; }

  // --- set-up (Task::compile) ---
  void set_chain(Chain* c) { chain_ = c; }
  void set_outcome(OutcomeIndex o) { outcome_ = o; }
  void set_timeout(std::optional<double> t) { timeout_s_ = t; }
  void add_exit(Exit e) { exits_.push_back(e); }

 protected:
  virtual void on_enter(TickContext&, const Phase*) {}
  virtual void on_exit(TickContext&) {}
  // Constraints and other per-tick checks before the exits are read.
  virtual void pre_evaluate(TickContext&) {}
  virtual void on_alert(TickContext&, Exit&) {}
  // The alert of `exit` was cancelled (its `cancel` is declared and it re-armed).
  virtual void on_alert_cancel(TickContext&, Exit&) {}

 private:
  std::string name_;
  std::string path_;
  PhaseType type_;
  PhaseIndex index_;
  Chain* chain_ = nullptr;
  OutcomeIndex outcome_;
  std::optional<double> timeout_s_;
  std::vector<Exit> exits_;
  bool active_ = false;
  std::chrono::nanoseconds entered_at_{0};
  Commitment committed_;
};

}  // namespace dexphase::control
