// A run directory written by `dexphase run` (docs/outputs.md), read back for the commands
// that look at runs afterwards (`dexphase plot`, experiments): signals.csv as columns of
// numbers found by name, the records of events.jsonl, and the parts of summary.json they
// need (the phase and event name tables with the events' thresholds, the metrics).
// Offline code: allocates freely, throws RunReadError.
#pragma once

#include <cstddef>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

namespace dexphase::record {

// A file that is missing or malformed: the message names the file (and line).
class RunReadError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// signals.csv (or signals.h5): one vector per column, every value a double (`inf`, `-inf`,
// `nan` too).
class Signals {
 public:
  // Parse CSV text; `file` names it in errors (`FILE:LINE: message`). A last line without
  // its newline (a run killed mid-write) is dropped; any other short or bad row throws.
  static Signals parse(const std::string& text, const std::string& file);
  // Read a signals.h5 (docs/outputs.md) whole; throws RunReadError naming the file.
  static Signals read_h5(const std::string& file);

  const std::vector<std::string>& names() const { return names_; }
  std::size_t rows() const { return rows_; }
  int column(const std::string& name) const;  // -1 when absent
  bool has(const std::string& name) const { return column(name) >= 0; }
  const std::vector<double>& operator[](int column) const { return data_.at(static_cast<std::size_t>(column)); }
  // by name; throws RunReadError naming the column when absent
  const std::vector<double>& at(const std::string& name) const;

 private:
  std::string file_;
  std::vector<std::string> names_;
  std::unordered_map<std::string, int> index_;
  std::vector<std::vector<double>> data_;
  std::size_t rows_ = 0;
};

// One line of events.jsonl. Absent or null keys are empty / NaN.
struct RunRecord {
  std::string kind;   // commit, alert, startup_end, violation, budget_spent, safe_phase, task_end
  double t = 0.0;     // s
  std::string event;
  double confidence = std::numeric_limits<double>::quiet_NaN();
  std::string phase;  // the phase it happened in (commit: the phase left)
  std::string to;     // commit: the phase entered, or "outcome:NAME"
};

// An event's thresholds from summary.json `events`; built-in binary sources have no
// preparatory threshold (+inf).
struct EventThresholds {
  std::string name;
  double preparatory = std::numeric_limits<double>::infinity();
  double commitment = 0.5;
  bool builtin() const { return preparatory == std::numeric_limits<double>::infinity(); }
};

struct RunSummary {
  std::string outcome;                     // success, failure, aborted ("" when unknown)
  std::string scene;                       // the scene's name ("" when unknown)
  std::vector<std::string> phases;         // the name table of the phase columns
  std::vector<EventThresholds> events;     // in the conf.<event> columns' order
  std::map<std::string, double> metrics;   // null -> NaN
  const EventThresholds* event(const std::string& name) const;  // nullptr when absent
  std::optional<double> metric(const std::string& name) const;  // absent or null: nothing
};

// A time span over which one phase index column holds one value.
struct PhaseSegment {
  double t0 = 0.0, t1 = 0.0;  // s; t1 is the next segment's t0 (the last row's t for the last)
  int phase = -1;             // index into RunSummary::phases; -1: none (ended)
  bool operator==(const PhaseSegment&) const = default;
};

// The alert, commit and startup end of a free motion -> contact transition (Figure 5).
struct Transition {
  std::string phase;  // the phase committed into
  std::string event;  // the event that committed
  std::optional<double> alert_t, commit_t, startup_end_t;  // s
  bool from_metrics = false;  // taken from summary.json figure5.* metrics
};

struct Run {
  std::string dir;
  Signals signals;
  bool has_summary = false, has_events = false;  // false when the file was absent
  RunSummary summary;
  std::vector<RunRecord> records;

  // The name of phase index `i`: the summary's name, `#i` without one, "" for -1.
  std::string phase_name(int i) const;
  // Maximal runs of equal values of an index column against `t`.
  std::vector<PhaseSegment> phase_segments(const std::string& column) const;
  // The phase index columns: `phase`, then `phase.<Manager>.<chain>` in file order.
  std::vector<std::string> phase_columns() const;
  // figure5.alert_t / commit_t / startup_end_t when summary.json has them (and phase is
  // empty); else from the records: the last commit into `phase` (default: the phase of the
  // first startup_end after the last alert), the last alert before it (preferably in the
  // phase it left), and the first startup_end of `phase` after it. Nothing when no commit.
  std::optional<Transition> find_transition(const std::string& phase = "") const;
};

// Read RUN_DIR: signals.csv is required, summary.json and events.jsonl are read when
// present. Throws RunReadError naming the file (missing folder, missing signals.csv,
// malformed content).
Run read_run(const std::string& dir);

// Parse one number as signals.csv writes it (`inf`, `-inf`, `nan` included); nothing when
// the text is not a whole number.
std::optional<double> parse_number(const std::string& text);

}  // namespace dexphase::record
