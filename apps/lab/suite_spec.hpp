// The suite file (docs/suites.md): cases of `dexphase run` with their scene, `--set`
// overrides, sweeps (grids or seeded random ranges) and the expected results. Loading
// expands every sweep into plain cases, in file order.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "dexphase/control/spec/diagnostics.hpp"

namespace dexphase::apps {

// A bound on a number: min <= v <= max (either optional).
struct Bound {
  std::optional<double> min, max;
  bool empty() const { return !min && !max; }
};

// A ground-truth (or any) column of signals.csv over a time window.
struct SignalExpect {
  std::string column;
  std::string stat = "max";  // max | min | abs_max | final | mean
  Bound bound;
  double from_s = 0.0;  // window on the `t` column (s)
  std::optional<double> to_s;
  std::string where;    // "FILE:LINE:COL" of the expectation
};

struct CommitExpect {
  std::string event;
  std::string from, to;  // optional: the phase left / entered (`outcome:NAME` for outcomes)
  std::optional<double> within_s;  // must commit at t <= within_s
  double after_s = 0.0;            // and at t >= after_s
  std::string where;
};

struct ViolationExpect {
  std::string constraint;
  std::string kind;   // soft | hard | "" (either)
  std::string phase;  // optional
  std::optional<double> limit;    // the recorded limit must equal this (1e-9 relative)
  std::optional<double> within_s;
  std::string where;
};

struct MetricExpect {
  std::string metric;
  Bound bound;
  std::string where;
};

struct Expectations {
  std::string outcome;       // success | failure | aborted | "" (any)
  std::string task_outcome;  // the root's outcome name, "" (any)
  std::vector<std::string> entered, never_entered;
  std::vector<CommitExpect> commits;
  std::vector<std::string> never_commits;  // events that must never commit
  std::vector<ViolationExpect> violated, never_violated;
  std::vector<SignalExpect> signals;
  std::vector<MetricExpect> metrics;
  std::optional<int> max_transitions;
  std::string where;
};

// One run: a scene with overrides and what it must show.
struct SuiteCase {
  std::string name;        // unique; `base.i` for sweep points
  std::string scene;       // absolute path
  std::vector<std::string> sets;  // PATH=VALUE, in order
  std::vector<std::string> params;  // the sweep point's PATH=VALUE (also in sets)
  std::optional<std::uint64_t> seed;
  std::optional<double> duration_s;
  double timeout_s = 120.0;  // wall time before the run is killed
  Expectations expect;
  std::string where;  // FILE:LINE:COL of the case
};

struct Suite {
  std::string name;
  std::string file;
  std::vector<SuiteCase> cases;
};

// Reads and expands a suite file. Problems go to `diags` (FILE:LINE:COL: error: PATH: ...);
// the suite is usable only when `diags` has no errors.
Suite load_suite(const std::string& file, control::Diagnostics& diags);

// Cases for shard `index` (1-based) of `count`: every count-th case of `cases` from
// index - 1 on. Deterministic; the shards partition the list.
std::vector<SuiteCase> shard_cases(const std::vector<SuiteCase>& cases, int index, int count);

// Shell-style glob: `*` any run, `?` one character, `[...]` a set.
bool glob_match(const std::string& pattern, const std::string& text);

}  // namespace dexphase::apps
