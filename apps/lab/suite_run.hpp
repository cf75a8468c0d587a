// Running a suite's cases (docs/suites.md) without the command line: each case a
// `dexphase run` child process into its own folder under the output folder, several at a
// time, each judged from its outputs (suite_eval.hpp); then the table of results, the
// failures, results.json and, when asked, JUnit XML. `dexphase suite`
// (commands/suite_command.cpp) parses the arguments and calls run_suite_cases.
#pragma once

#include <cstddef>
#include <ostream>
#include <functional>
#include <string>
#include <vector>

#include "lab/suite_eval.hpp"
#include "lab/suite_spec.hpp"

namespace dexphase::apps {

// The most cases run at once.
inline constexpr int kMaxSuiteJobs = 256;

// Every case folder holds this file, written when the suite made the folder: the suite
// removes a folder under the output folder only when it finds the marker there.
inline constexpr const char* kSuiteCaseMarker = ".dexphase-suite-case";

struct SuiteRunOptions {
  std::string dexphase = "/proc/self/exe";  // the binary whose `run` each case is
  int jobs = 1;        // cases run at once, 1..kMaxSuiteJobs
  std::string out;     // the output folder (made when missing)
  std::string shard;   // "I/N" as given, for results.json; empty: the whole suite
  std::string junit;   // also write JUnit XML to this file; empty: none
  bool progress = false;  // a progress line on `err`, rewritten in place (a terminal)
  // sim: each case against the scene's own world; dds: against its own `dexphase plant`
  // process in lockstep, on DDS domain `domain` + its job slot (0..jobs-1)
  std::string backend = "sim";
  int domain = 0;
  // can: against its own `dexphase plant` process in lockstep on interface ifaces[slot]
  // (a bus per job slot), CAN FD when `fd`
  std::vector<std::string> ifaces;
  bool fd = false;
  // sim: when set, a case runs in a child forked from this process that calls
  // in_process(argv of `dexphase run ...`) and exits with what it returns, instead of
  // exec'ing `dexphase`: no exec, no dynamic linking, and each scene's YAML parsed once,
  // here, before the children fork (control::preparse_scene_file). The child's stdout and
  // stderr go to run.log as a spawned run's do.
  std::function<int(std::vector<std::string>& argv)> in_process;
};

// One case that was started, and how it went.
struct CaseResult {
  const SuiteCase* c = nullptr;  // null: the case was not started
  std::string run_dir;
  std::vector<Check> checks;
  bool passed = false;
  bool interrupted = false;  // stopped by the suite's SIGINT/SIGTERM before it finished
  double wall_s = 0.0;
  int exit_code = -1;
};

// "pass", "fail" or "interrupted" (results.json's status)
const char* case_status(const CaseResult& r);
// The first failed check as "EXPECTATION: DETAIL", or empty.
std::string first_failure(const CaseResult& r);

struct SuiteRun {
  int exit_code = 0;  // the exit code of `dexphase suite` (0, 1, 2 or 130)
  std::vector<CaseResult> cases;  // the cases started, in file order (all of them unless stopped)
  std::size_t failed = 0, interrupted = 0, not_run = 0;
  int stop_signal = 0;  // SIGINT or SIGTERM when one stopped the suite, else 0
  double wall_s = 0.0;
};

// Run `cases` (of `suite`, after any filter and shard; they must outlive the result) as
// the options say, and print a line per finished case, the table and the failures on
// `out`, the errors on `err`. SIGINT and SIGTERM stop it: no case starts any more, the
// running ones get the signal (killed after 30 s or at a second signal). The exit code:
// 0 every case passed; 1 a case failed or an output could not be written; 2 a case
// folder in the output folder the suite did not make (nothing runs); 130 stopped.
SuiteRun run_suite_cases(const Suite& suite, const std::vector<SuiteCase>& cases, const SuiteRunOptions& options,
                         std::ostream& out, std::ostream& err);

}  // namespace dexphase::apps
