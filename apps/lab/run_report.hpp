// What `dexphase run` prints and where it writes, whichever backend the hand is behind
// (the Bullet world, or a hand over DDS).
#pragma once

#include <CLI/CLI.hpp>

#include <ostream>
#include <string>
#include <vector>

#include "dexphase/control/core/executive.hpp"
#include "dexphase/control/spec/scene_spec.hpp"
#include "dexphase/record/run_outputs.hpp"

namespace dexphase::apps {

// runs/<scene>-<YYYYmmdd-HHMMSS>, relative to the current folder
std::string default_out_dir(const std::string& scene);
// "%8.3f s"
std::string seconds(double t);
// "%.*f"
std::string fixed(double v, int digits);
// the phase/event sequence, one line per record (commits, alerts, violations, spent
// budgets, the safe phase, the end)
void print_sequence(const control::Executive& exec, std::ostream& out);

// The scene's phase-relative parts (`at:`) and how the run met their anchors, from the
// executive's marks, for summary.json's `triggers`; a warning on `err` for each part that
// never started (its anchor never happened, or the run ended before its start).
std::vector<record::RunInfo::Trigger> world_triggers(const control::SceneSpec& scene, const control::Executive& exec,
                                                     double run_s, std::ostream& err);

// The exit code of a run stopped by SIGINT or SIGTERM (its outputs written, outcome
// `interrupted`).
inline constexpr int kExitInterrupted = 130;

// Option checks whose messages state the range briefly (CLI11's own print the limits of
// a double in full): a finite number in [lo, hi] ((lo, hi] when `lo_open`), `unit` after
// the numbers, e.g. "expected a number > 0 and <= 86400 (s), got 0".
CLI::Validator number_in(double lo, double hi, bool lo_open, const std::string& unit);
// A whole number in [lo, hi] written in decimal digits (no sign, exponent or fraction).
CLI::Validator whole_number_in(unsigned long long lo, unsigned long long hi);

// Write `text` to DIR/NAME atomically (record::write_text_file). On failure print
// "dexphase COMMAND: error: DIR/NAME: ..." to stderr and return false.
bool write_output(const std::string& command, const std::string& dir, const std::string& name,
                  const std::string& text);
// Clear a reused output folder of the run files (record::clear_run_folder) this run does
// not write itself; false after printing the error.
bool clear_out_dir(const std::string& command, const std::string& dir, const std::vector<std::string>& keep);

}  // namespace dexphase::apps
