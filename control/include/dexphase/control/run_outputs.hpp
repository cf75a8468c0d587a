// The files a run leaves behind besides signals.csv (signal_log.hpp): events.jsonl, one
// JSON object per recorder record with every index resolved to its name, and
// summary.json, the run's outcome, transitions, alerts, violations and metrics.
// docs/outputs.md describes both. Not realtime: call after the run.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "dexphase/control/executive.hpp"

namespace dexphase::control {

// What the runner knows beyond the executive.
struct RunInfo {
  std::string scene;        // scene name
  std::uint64_t seed = 0;
  double duration_s = 0.0;  // simulated time run (s)
  // set when the runner stopped a task that was still running (e.g. its duration ran out):
  // the outcome is then `aborted` with this reason
  std::string stopped_reason;
  std::vector<std::pair<std::string, double>> metrics;  // in order; non-finite values become null
  // extra top-level string entries (e.g. {"backend", "sim"})
  std::vector<std::pair<std::string, std::string>> notes;
};

// "success" when the root ended in the success outcome, "failure" when it ended in any
// other outcome, "aborted" in the safe phase or when `stopped_reason` is set, "running"
// otherwise.
std::string run_outcome(const Executive& exec, const RunInfo& info);

// events.jsonl: one line per record, in recording (= time) order.
std::string events_jsonl(const Executive& exec);

// summary.json (pretty-printed, 2 spaces, keys in the documented order).
std::string summary_json(const Executive& exec, const RunInfo& info);

// Write `text` to `path` (created or truncated). Throws std::runtime_error naming the
// file and the OS error.
void write_text_file(const std::string& path, const std::string& text);

}  // namespace dexphase::control
