// The files a run leaves behind besides signals.csv (signal_log.hpp): events.jsonl, one
// JSON object per recorder record with every index resolved to its name, and
// summary.json, the run's outcome, transitions, alerts, violations and metrics.
// docs/outputs.md describes both. Not realtime: call after the run.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "dexphase/control/core/executive.hpp"

namespace dexphase::record {

using control::Executive;


// What the runner knows beyond the executive.
struct RunInfo {
  std::string scene;        // scene name
  std::uint64_t seed = 0;
  double duration_s = 0.0;  // simulated time run (s)
  // set when the runner stopped a task that was still running (e.g. its duration ran out):
  // the outcome is then `aborted` with this reason
  std::string stopped_reason;
  // the runner stopped on SIGINT or SIGTERM: the outcome is `interrupted` unless the task
  // had already ended
  bool interrupted = false;
  std::vector<std::pair<std::string, double>> metrics;  // in order; non-finite values become null
  // the scene's phase-relative parts (`at:`, world_triggers.hpp), as summary.json's
  // `triggers`: the element, its anchor, when the anchor happened (NaN: never) and
  // whether the part started before the run ended
  struct Trigger {
    std::string element;  // e.g. disturbances.kick, obstacles.intruder
    std::string anchor;   // "phase Hold" or "event link_collision"
    double after_s = 0.0;
    double anchor_t_s = 0.0;  // NaN: the anchor never happened
    bool started = false;
  };
  std::vector<Trigger> triggers;
  // extra top-level string entries (e.g. {"backend", "sim"})
  std::vector<std::pair<std::string, std::string>> notes;
};

// "success" when the root ended in the success outcome, "failure" when it ended in any
// other outcome, "interrupted" when `interrupted` is set (and the task had not ended),
// "aborted" in the safe phase or when `stopped_reason` is set, "running" otherwise.
std::string run_outcome(const Executive& exec, const RunInfo& info);

// events.jsonl: one line per record, in recording (= time) order.
std::string events_jsonl(const Executive& exec);

// summary.json (pretty-printed, 2 spaces, keys in the documented order).
std::string summary_json(const Executive& exec, const RunInfo& info);

// Write `text` to `path` through a temporary file beside it (`path`.tmp-XXXXXX), flushed
// to disk and renamed over `path`: `path` ends up either as it was or holding all of
// `text`, never part of it. Throws std::runtime_error naming `path` and the OS error.
void write_text_file(const std::string& path, const std::string& text);

// The files a run folder holds that dexphase writes: summary.json, events.jsonl,
// signals.csv or signals.h5, session.jsonl (HIL), confidence.png and transition.png
// (`dexphase plot`).
const std::vector<std::string>& run_folder_files();

// Before a run writes into a reused folder: remove from `dir` the run_folder_files() that
// are not in `keep` (the ones this run replaces itself) and the temporaries a killed write
// left behind. Only regular files of those names are removed, nothing else. Returns the
// names removed (sorted); throws std::runtime_error naming a file it cannot remove.
std::vector<std::string> clear_run_folder(const std::string& dir, const std::vector<std::string>& keep);

}  // namespace dexphase::record
