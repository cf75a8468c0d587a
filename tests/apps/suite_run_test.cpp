// apps/lab/suite_run without the command line: a tiny suite over scenes/grasp_cube.yaml
// (one case that passes, one made to fail) run as `dexphase run` children, its verdicts,
// the summary on the output stream, results.json and JUnit XML; a folder in the output
// folder the suite did not make stops it before any case runs.
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "lab/suite_eval.hpp"
#include "lab/suite_run.hpp"
#include "support/temp_root.hpp"

namespace dexphase::testing {
namespace {

namespace fs = std::filesystem;
using namespace apps;

std::string work_dir(const std::string& name) {
  static const TempRoot root("dexphase_suite_run");
  return root.fresh(name);
}

// Two short grasps: one passes, one expects the cube to float (it cannot).
Suite tiny_suite(const std::string& dir) {
  const std::string file = dir + "/tiny.suite.yaml";
  std::ofstream(file) << "name: tiny\n"
                         "defaults:\n"
                         "  scene: " DEXPHASE_SCENES_DIR "/grasp_cube.yaml\n"
                         "  set: {task.phases.Hold.timeout_s: 0.2}\n"
                         "  expect:\n"
                         "    outcome: success\n"
                         "    entered: [Close, Hold]\n"
                         "cases:\n"
                         "  - name: grasp_holds\n"
                         "    expect:\n"
                         "      commits: [{event: trajectory_done, from: Close, to: Hold, within_s: 1.5}]\n"
                         "      signals:\n"
                         "        gt_object.object.z: {min: 0.015}\n"
                         "  - name: cube_floats\n"
                         "    expect:\n"
                         "      signals:\n"
                         "        gt_object.object.z: {min: 0.5, from_s: 0.5}\n";
  control::Diagnostics diags;
  Suite suite = load_suite(file, diags);
  for (const control::Diagnostic& d : diags.items()) ADD_FAILURE() << d.str();
  return suite;
}

// the whole of a file, empty when it cannot be read
std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream text;
  text << f.rdbuf();
  return text.str();
}

SuiteRunOptions options_in(const std::string& out) {
  SuiteRunOptions o;
  o.dexphase = DEXPHASE_BIN;
  o.jobs = 2;
  o.out = out;
  return o;
}

TEST(SuiteRun, APassingAndAFailingCaseTheirVerdictsAndResultFiles) {
  const std::string dir = work_dir("tiny");
  const Suite suite = tiny_suite(dir);
  ASSERT_EQ(suite.cases.size(), 2u);
  SuiteRunOptions options = options_in(dir + "/out");
  options.shard = "1/1";
  options.junit = dir + "/junit/tiny.xml";
  std::ostringstream out, err;
  const SuiteRun run = run_suite_cases(suite, suite.cases, options, out, err);

  EXPECT_EQ(run.exit_code, 1) << out.str() << err.str();
  ASSERT_EQ(run.cases.size(), 2u);
  EXPECT_EQ(run.failed, 1u);
  EXPECT_EQ(run.interrupted, 0u);
  EXPECT_EQ(run.not_run, 0u);
  EXPECT_EQ(run.stop_signal, 0);
  // file order, whichever finished first
  const CaseResult& holds = run.cases[0];
  const CaseResult& floats = run.cases[1];
  ASSERT_EQ(holds.c->name, "grasp_holds");
  ASSERT_EQ(floats.c->name, "cube_floats");
  EXPECT_TRUE(holds.passed) << first_failure(holds);
  EXPECT_EQ(holds.exit_code, 0);
  EXPECT_STREQ(case_status(holds), "pass");
  EXPECT_EQ(holds.run_dir, dir + "/out/grasp_holds");
  EXPECT_TRUE(fs::exists(holds.run_dir + "/" + kSuiteCaseMarker));
  EXPECT_TRUE(fs::exists(holds.run_dir + "/signals.csv"));
  EXPECT_FALSE(holds.checks.empty());
  for (const Check& c : holds.checks) EXPECT_TRUE(c.ok) << c.expectation << ": " << c.detail;

  EXPECT_FALSE(floats.passed);
  EXPECT_EQ(floats.exit_code, 0);  // the run succeeded; its expectation did not hold
  EXPECT_STREQ(case_status(floats), "fail");
  int failed_checks = 0;
  for (const Check& c : floats.checks)
    if (!c.ok) {
      ++failed_checks;
      EXPECT_NE(c.expectation.find("gt_object.object.z"), std::string::npos) << c.expectation;
    }
  EXPECT_EQ(failed_checks, 1);
  EXPECT_EQ(first_failure(floats).rfind("signals.gt_object.object.z", 0), 0u) << first_failure(floats);

  // the summary on `out`, the failure with its run folder
  EXPECT_NE(out.str().find("suite tiny: 2 case(s), 2 job(s), outputs in " + dir + "/out\n"), std::string::npos)
      << out.str();
  EXPECT_NE(out.str().find("\n1 passed, 1 failed\n"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("case cube_floats ("), std::string::npos);
  EXPECT_NE(out.str().find("  run folder: " + floats.run_dir + "\n"), std::string::npos);
  EXPECT_EQ(err.str(), "");

  // results.json
  const nlohmann::json j = nlohmann::json::parse(read_file(dir + "/out/results.json"));
  EXPECT_EQ(j["suite"], "tiny");
  EXPECT_EQ(j["jobs"], 2);
  EXPECT_EQ(j["backend"], "sim");
  EXPECT_EQ(j["shard"], "1/1");
  EXPECT_EQ(j["cases_run"], 2);
  EXPECT_EQ(j["passed"], 1);
  EXPECT_EQ(j["failed"], 1);
  EXPECT_EQ(j["interrupted"], 0);
  EXPECT_EQ(j["not_run"], 0);
  EXPECT_TRUE(j["interrupted_by"].is_null());
  EXPECT_DOUBLE_EQ(j["wall_time_s"].get<double>(), run.wall_s);
  ASSERT_EQ(j["cases"].size(), 2u);
  EXPECT_EQ(j["cases"][0]["name"], "grasp_holds");
  EXPECT_EQ(j["cases"][0]["status"], "pass");
  EXPECT_EQ(j["cases"][1]["status"], "fail");
  EXPECT_EQ(j["cases"][1]["checks"].size(), floats.checks.size());

  // JUnit XML, its folder made
  const std::string junit = read_file(dir + "/junit/tiny.xml");
  EXPECT_NE(junit.find("<testsuites name=\"tiny\" tests=\"2\" failures=\"1\" errors=\"0\""), std::string::npos)
      << junit;
  EXPECT_NE(junit.find("<testcase classname=\"tiny\" name=\"cube_floats\""), std::string::npos);
  EXPECT_NE(junit.find("type=\"expectation\""), std::string::npos);
}

TEST(SuiteRun, OnlyPassingCasesExitZero) {
  const std::string dir = work_dir("passing");
  const Suite suite = tiny_suite(dir);
  const std::vector<SuiteCase> cases = {suite.cases.at(0)};
  std::ostringstream out, err;
  const SuiteRun run = run_suite_cases(suite, cases, options_in(dir + "/out"), out, err);
  EXPECT_EQ(run.exit_code, 0) << out.str() << err.str();
  ASSERT_EQ(run.cases.size(), 1u);
  EXPECT_TRUE(run.cases[0].passed);
  EXPECT_EQ(run.failed, 0u);
  EXPECT_NE(out.str().find("\n1 passed, 0 failed\n"), std::string::npos) << out.str();
}

TEST(SuiteRun, AForeignFolderInTheOutputFolderIsKeptAndNothingRuns) {
  const std::string dir = work_dir("foreign");
  const Suite suite = tiny_suite(dir);
  fs::create_directories(dir + "/out/cube_floats");
  std::ofstream(dir + "/out/cube_floats/notes.txt") << "mine\n";
  std::ostringstream out, err;
  const SuiteRun run = run_suite_cases(suite, suite.cases, options_in(dir + "/out"), out, err);
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_TRUE(run.cases.empty());
  EXPECT_EQ(read_file(dir + "/out/cube_floats/notes.txt"), "mine\n");
  EXPECT_FALSE(fs::exists(dir + "/out/grasp_holds"));
  EXPECT_FALSE(fs::exists(dir + "/out/results.json"));
  EXPECT_NE(err.str().find("1 case folder(s) in " + dir + "/out were not made by `dexphase suite`; no case was run"),
            std::string::npos)
      << err.str();
  EXPECT_EQ(out.str(), "");
}

TEST(SuiteRun, AMissingBinaryFailsItsCasesToStart) {
  const std::string dir = work_dir("no_binary");
  const Suite suite = tiny_suite(dir);
  SuiteRunOptions options = options_in(dir + "/out");
  options.dexphase = dir + "/no-such-dexphase";
  std::ostringstream out, err;
  const SuiteRun run = run_suite_cases(suite, suite.cases, options, out, err);
  EXPECT_EQ(run.exit_code, 1);
  ASSERT_EQ(run.cases.size(), 2u);
  EXPECT_EQ(run.failed, 2u);
  for (const CaseResult& r : run.cases) EXPECT_FALSE(r.passed);
}

// A forked case (SuiteRunOptions::in_process, as `dexphase suite` runs the simulation's
// cases) judges itself in the child: its folder holds checks.json, the same checks the suite
// reports. Here the child runs the real `dexphase run` as a process of its own (the test
// binary has no command line to call); a spawned case is judged by the suite and leaves no
// checks.json. Both give the same verdicts and details.
TEST(SuiteRun, AForkedCaseJudgesItselfAsTheSuiteWould) {
  const std::string dir = work_dir("forked");
  const Suite suite = tiny_suite(dir);
  std::ostringstream out, err;
  const SuiteRun spawned = run_suite_cases(suite, suite.cases, options_in(dir + "/spawned"), out, err);
  SuiteRunOptions forked_options = options_in(dir + "/forked");
  forked_options.in_process = [](std::vector<std::string>& argv) {
    std::vector<char*> args;
    for (std::string& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    pid_t pid = -1;
    if (posix_spawn(&pid, DEXPHASE_BIN, nullptr, nullptr, args.data(), nullptr) != 0) return 1;
    int status = 0;
    if (waitpid(pid, &status, 0) != pid || !WIFEXITED(status)) return 1;
    return WEXITSTATUS(status);
  };
  const SuiteRun forked = run_suite_cases(suite, suite.cases, forked_options, out, err);
  ASSERT_EQ(forked.cases.size(), 2u) << out.str() << err.str();
  ASSERT_EQ(spawned.cases.size(), 2u);
  EXPECT_EQ(forked.failed, 1u);
  for (std::size_t k = 0; k < 2; ++k) {
    const CaseResult& f = forked.cases[k];
    const CaseResult& s = spawned.cases[k];
    EXPECT_FALSE(fs::exists(fs::path(s.run_dir) / kCaseChecksFile)) << s.run_dir;
    const std::optional<std::vector<Check>> own = read_case_checks(f.run_dir);
    ASSERT_TRUE(own.has_value()) << "no whole checks.json in " << f.run_dir;
    ASSERT_EQ(own->size(), f.checks.size());
    ASSERT_EQ(f.checks.size(), s.checks.size()) << f.c->name;
    EXPECT_GE(f.checks.size(), 3u);
    for (std::size_t i = 0; i < f.checks.size(); ++i) {
      EXPECT_EQ((*own)[i].expectation, f.checks[i].expectation);
      EXPECT_EQ((*own)[i].detail, f.checks[i].detail);
      EXPECT_EQ(f.checks[i].expectation, s.checks[i].expectation);
      EXPECT_EQ(f.checks[i].ok, s.checks[i].ok) << f.checks[i].expectation;
      EXPECT_EQ(f.checks[i].detail, s.checks[i].detail);
      EXPECT_EQ(f.checks[i].where, s.checks[i].where);
    }
    EXPECT_EQ(f.passed, s.passed) << f.c->name;
  }
}

// checks.json read back as written; anything else (missing, cut short, not a list of whole
// checks) is no verdict, and the suite judges the case itself.
TEST(SuiteRun, ACaseChecksFileIsReadOnlyWhenWhole) {
  const std::string dir = work_dir("checks_file");
  const std::vector<Check> checks = {{"outcome == success", true, "outcome success", "s.yaml:3:5"},
                                     {"signals.x.min >= 1", false, "min x = 0.5 at t = 2 s, not >= 1", "s.yaml:9:7"}};
  EXPECT_FALSE(read_case_checks(dir).has_value());
  ASSERT_TRUE(write_case_checks(dir, checks));
  EXPECT_FALSE(fs::exists(fs::path(dir) / (std::string(kCaseChecksFile) + ".tmp")));
  const std::optional<std::vector<Check>> back = read_case_checks(dir);
  ASSERT_TRUE(back.has_value());
  ASSERT_EQ(back->size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ((*back)[i].expectation, checks[i].expectation);
    EXPECT_EQ((*back)[i].ok, checks[i].ok);
    EXPECT_EQ((*back)[i].detail, checks[i].detail);
    EXPECT_EQ((*back)[i].where, checks[i].where);
  }
  const std::string whole = read_file(dir + "/" + kCaseChecksFile);
  for (const std::string& bad :
       {whole.substr(0, whole.size() / 2), std::string("{}"), std::string("[{\"expectation\": 1}]"),
        std::string("[{\"expectation\": \"e\", \"ok\": \"yes\", \"detail\": \"\", \"where\": \"\"}]")}) {
    std::ofstream(dir + "/" + kCaseChecksFile, std::ios::trunc) << bad;
    EXPECT_FALSE(read_case_checks(dir).has_value()) << bad;
  }
}

}  // namespace
}  // namespace dexphase::testing
