// Judging one case of a suite from its run folder: summary.json, events.jsonl and
// signals.csv (docs/outputs.md) against the case's expectations (docs/suites.md).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "lab/suite_spec.hpp"

namespace dexphase::apps {

// A case run against a plant: the plant's world's ground truth (`dexphase plant --truth`),
// whose gt_* columns the checks read where signals.csv (the controller's) has none.
inline constexpr const char* kPlantTruthFile = "plant_truth.csv";

// One expectation and what the run showed.
struct Check {
  std::string expectation;  // e.g. `signals.gt_penetration.max.max <= 0.001`
  bool ok = false;
  std::string detail;       // the values: what was expected, what was found (and when)
  std::string where;        // FILE:LINE:COL of the expectation in the suite file
};

// Every check of `c` against the outputs in `run_dir`. A missing or unreadable output
// file is a failed check of its own.
std::vector<Check> evaluate_case(const SuiteCase& c, const std::string& run_dir);

// A case's checks as its folder keeps them: a forked case judges itself when its run has
// ended and leaves them there for the suite (JSON, `[{expectation, ok, detail, where}]`,
// the checks of results.json).
inline constexpr const char* kCaseChecksFile = "checks.json";
// Written whole or not at all (a temporary file renamed); false when it could not be.
bool write_case_checks(const std::string& run_dir, const std::vector<Check>& checks);
// nullopt when the file is missing or is not a whole list of checks.
std::optional<std::vector<Check>> read_case_checks(const std::string& run_dir);

}  // namespace dexphase::apps
