// Judging one case of a suite from its run folder: summary.json, events.jsonl and
// signals.csv (docs/outputs.md) against the case's expectations (docs/suites.md).
#pragma once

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

}  // namespace dexphase::apps
