// Executive: runs a task, one control tick at a time. It owns the data manager, the
// compiled task, the recorder and the command, and the order of a tick:
//
//   1. DataManager::update: kinematics and every feature, once each
//   2. from the root down, each active phase evaluates its events: alerts at the
//      preparatory threshold; at the commitment threshold the phase commits, exits and
//      its successor enters within this tick (it writes this tick's command)
//   3. managers whose sub-chains have ended settle their outcomes, bottom up: each
//      manager's outcome rule (ManagerPhase::result, outcome_exit) decides, the
//      executive commits the exit it names in the manager's chain
//   4. each active action phase runs its control law into the command
//
// The runner around it (simulation or HIL) reads the backend before `tick` and writes
// the command after. `tick` allocates nothing, takes no lock and does no I/O.
//
// A sensor frame or a command holding a NaN or an infinity is a fault: the executive
// records the first such value (its signals.csv column and the tick time, `non_finite_*`),
// goes to the safe phase and keeps the last finite state for it; a safe-phase command
// that is not finite is replaced by a relaxed hand.
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "dexphase/control/core/command_guard.hpp"
#include "dexphase/control/core/data_manager.hpp"
#include "dexphase/control/core/recorder.hpp"
#include "dexphase/control/core/task.hpp"

namespace dexphase::control {

struct ExecutiveOptions {
  Eigen::Vector3d gravity_B{0.0, 0.0, -9.81};  // gravity in the hand base frame (m/s^2)
  std::size_t recorder_capacity = 1 << 16;
};

class Executive {
 public:
  enum class Status { kRunning, kFinished, kSafe };

  // Compile `spec` for `hand`. Throws LoadError.
  Executive(const TaskSpec& spec, const HandModel& hand, const SensorLayout& layout,
            const Registry& registry = Registry::builtin(), const ExecutiveOptions& options = {});

  // One control tick (realtime). The first call enters the root phase.
  const HandCommand& tick(std::chrono::nanoseconds t, const SensorFrame& frame);

  // Leave the phase tree for the task's safe phase (realtime; `reason` must outlive the
  // executive, e.g. a string literal). Without a safe phase the hand is relaxed.
  void enter_safe_phase(std::chrono::nanoseconds t, const char* reason);

  Status status() const { return status_; }
  bool finished() const { return status_ != Status::kRunning; }
  // The root's outcome, invalid while running or in the safe phase.
  OutcomeIndex outcome() const { return outcome_; }
  // "success", "failure", ..., "aborted" (safe phase) or "running".
  std::string outcome_name() const;
  const char* safe_reason() const { return safe_reason_; }
  // Set when a part threw on the tick path, or a value went non-finite; the executive then
  // went to the safe phase.
  const std::string& fault() const { return fault_; }
  // The first non-finite value seen: its signals.csv column (`q.<joint>`, `cmd.kp.<joint>`,
  // `tip_force.<finger>.x`, or a runner's own, see fault_non_finite), null when none; and
  // the time of the tick it appeared in.
  const char* non_finite_column() const { return non_finite_column_; }
  std::chrono::nanoseconds non_finite_t() const { return non_finite_t_; }
  // A runner's own state went non-finite (e.g. the simulated object's pose): record it as
  // the fault and go to the safe phase (realtime; `column` must outlive the executive).
  // Ignored once a non-finite value was recorded.
  void fault_non_finite(std::chrono::nanoseconds t, const char* column, double value);

  // The world anchors whose ticks the commands carry in `marks` (world_triggers.hpp), in
  // bit order: a phase's first activation, an event's first commit. Not realtime; before
  // the first tick. Throws std::invalid_argument on a name the task does not have or more
  // than kMaxWorldAnchors (64) anchors.
  void set_world_anchors(const std::vector<std::pair<bool, std::string>>& anchors);  // (is_event, name)
  // Bit i set: anchor i happened, on the tick at mark_t(i).
  std::uint64_t marks() const { return cmd_.marks; }
  std::chrono::nanoseconds mark_t(std::size_t i) const { return mark_t_[i]; }
  std::size_t world_anchor_count() const { return anchors_.size(); }

  const Task& task() const { return *task_; }
  Task& task() { return *task_; }
  const DataManager& data() const { return dm_; }
  DataManager& data() { return dm_; }  // set-up, e.g. DataManager::set_geometry before the first tick
  const Recorder& recorder() const { return recorder_; }
  Recorder& recorder() { return recorder_; }
  const HandCommand& command() const { return cmd_; }
  // Ticks whose command had to be saturated into the hand's limits (CommandLimits::of
  // the hand): the plant side refuses a command beyond them, so none is sent.
  std::uint64_t saturated_ticks() const { return saturated_ticks_; }
  // The active action phases, outermost first (not realtime).
  std::vector<const Phase*> active_phases() const;
  // Innermost active phase paths joined by " | " (not realtime), e.g. "Top/Acquire/ExtendL | Top/Acquire/ExtendR".
  std::string active_summary() const;

 private:
  void evaluate(TickContext& ctx, Phase& p);
  bool settle(TickContext& ctx, ManagerPhase& m);
  void control(TickContext& ctx, Phase& p);
  void finish(TickContext& ctx, OutcomeIndex outcome);
  // index into value_columns_ of the first non-finite reading or command entry, -1 if none
  int first_non_finite(const SensorFrame& frame, double& value) const;
  int first_non_finite_command(double& value) const;

  DataManager dm_;
  std::unique_ptr<Task> task_;
  Recorder recorder_;
  HandCommand cmd_;
  CommandLimits limits_;  // the hand's limits: every command is saturated into them
  std::uint64_t saturated_ticks_ = 0;
  // world anchors: a phase (first active) or an event (first committed)
  struct Anchor {
    const Phase* phase = nullptr;
    EventIndex event;
  };
  std::vector<Anchor> anchors_;
  std::vector<std::chrono::nanoseconds> mark_t_;
  void note_marks(std::chrono::nanoseconds t, std::size_t first_record);
  Status status_ = Status::kRunning;
  bool started_ = false;
  OutcomeIndex outcome_;
  const char* safe_reason_ = nullptr;
  std::string fault_;  // reserved: the non-finite fault is written without allocating
  std::uint64_t sequence_ = 0;
  // the signals.csv names of the frame's values, then of the command's, in scan order
  std::vector<std::string> value_columns_;
  std::size_t command0_ = 0;  // the command's first entry in value_columns_
  const char* non_finite_column_ = nullptr;
  std::chrono::nanoseconds non_finite_t_{0};
};

}  // namespace dexphase::control
