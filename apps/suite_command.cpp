// `dexphase suite FILE [--jobs N] [--shard I/N] [--filter GLOB] [--junit OUT.xml]
// [--out DIR] [--list]`: run a suite's cases (docs/suites.md) as parallel `dexphase run`
// child processes, each into its own folder, and judge each from its outputs.
//
// Exit codes: 0 every case passed; 1 a case failed (or an output could not be written);
// 2 bad input (arguments, a suite file with errors, no case left after --filter/--shard).
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "command.hpp"
#include "suite_eval.hpp"
#include "suite_spec.hpp"

extern char** environ;

namespace dexphase::apps {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct SuiteArgs {
  std::string file;
  int jobs = 0;
  std::string shard;
  std::string filter;
  std::string junit;
  std::string out;
  bool list = false;
};

struct Result {
  const SuiteCase* c = nullptr;
  std::string run_dir;
  std::vector<Check> checks;
  bool passed = false;
  double wall_s = 0.0;
  int exit_code = -1;
};

std::string fixed(double v, int digits) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string stamp() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  localtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", &tm);
  return buf;
}

// the last `n` lines of a file
std::string tail(const std::string& file, int n) {
  std::ifstream in(file);
  std::deque<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    lines.push_back(line);
    if (static_cast<int>(lines.size()) > n) lines.pop_front();
  }
  std::string out;
  for (const auto& l : lines) out += (out.empty() ? "" : " | ") + l;
  return out;
}

// A `dexphase run` child writing into its own folder; stdout and stderr go to run.log.
class Child {
 public:
  bool start(const SuiteCase& c, const std::string& dir, std::string& error) {
    std::vector<std::string> args = {"dexphase", "run", c.scene};
    for (const std::string& s : c.sets) {
      args.push_back("--set");
      args.push_back(s);
    }
    if (c.seed) args.insert(args.end(), {"--seed", std::to_string(*c.seed)});
    if (c.duration_s) args.insert(args.end(), {"--duration", fixed(*c.duration_s, 6)});
    args.insert(args.end(), {"--out", dir});
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);

    const std::string log = (fs::path(dir) / "run.log").string();
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
    const int rc = posix_spawn(&pid_, "/proc/self/exe", &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) {
      error = std::string("posix_spawn failed: ") + std::strerror(rc);
      pid_ = -1;
      return false;
    }
    start_ = Clock::now();
    return true;
  }
  // true once the child has ended (reaped)
  bool poll(int& status) {
    const pid_t r = waitpid(pid_, &status, WNOHANG);
    return r == pid_;
  }
  void kill_now() {
    if (pid_ > 0) ::kill(pid_, SIGKILL);
  }
  double elapsed_s() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

 private:
  pid_t pid_ = -1;
  Clock::time_point start_;
};

// Judge a finished child.
void judge(Result& r, int status, bool timed_out) {
  const std::string log = (fs::path(r.run_dir) / "run.log").string();
  if (timed_out) {
    r.checks.push_back({"timeout_s: " + fixed(r.c->timeout_s, 0), false,
                        "the run was killed after " + fixed(r.wall_s, 1) + " s of wall time; log: " + tail(log, 3),
                        r.c->where});
  } else if (WIFSIGNALED(status)) {
    r.checks.push_back({"the run ends", false,
                        "`dexphase run` died of signal " + std::to_string(WTERMSIG(status)) + "; log: " + tail(log, 3),
                        r.c->where});
  } else if (WIFEXITED(status) && WEXITSTATUS(status) == kExitBadInput) {
    r.exit_code = kExitBadInput;
    r.checks.push_back({"the scene loads", false, "`dexphase run` refused its input (exit 2): " + tail(log, 4),
                        r.c->where});
  } else {
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.checks = evaluate_case(*r.c, r.run_dir);
  }
  r.passed = std::all_of(r.checks.begin(), r.checks.end(), [](const Check& c) { return c.ok; });
}

std::string first_failure(const Result& r) {
  for (const Check& c : r.checks)
    if (!c.ok) return c.expectation + ": " + c.detail;
  return "";
}

std::string xml(const std::string& s) {
  std::string out;
  for (char ch : s) {
    switch (ch) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default:
        if (static_cast<unsigned char>(ch) < 0x20 && ch != '\n' && ch != '\t') out += ' ';
        else out += ch;
    }
  }
  return out;
}

bool write_junit(const std::string& file, const Suite& suite, const std::vector<Result>& results, double wall) {
  int failures = 0;
  for (const Result& r : results) failures += r.passed ? 0 : 1;
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  o << "<testsuites name=\"" << xml(suite.name) << "\" tests=\"" << results.size() << "\" failures=\"" << failures
    << "\" errors=\"0\" time=\"" << fixed(wall, 3) << "\">\n";
  o << "  <testsuite name=\"" << xml(suite.name) << "\" tests=\"" << results.size() << "\" failures=\"" << failures
    << "\" errors=\"0\" skipped=\"0\" time=\"" << fixed(wall, 3) << "\">\n";
  for (const Result& r : results) {
    o << "    <testcase classname=\"" << xml(suite.name) << "\" name=\"" << xml(r.c->name) << "\" time=\""
      << fixed(r.wall_s, 3) << "\">\n";
    if (!r.passed) {
      std::string body;
      for (const Check& c : r.checks)
        if (!c.ok) body += c.where + ": " + c.expectation + ": " + c.detail + "\n";
      body += "run folder: " + r.run_dir + "\n";
      o << "      <failure message=\"" << xml(first_failure(r)) << "\" type=\"expectation\">" << xml(body)
        << "</failure>\n";
    }
    o << "      <system-out>" << xml("run folder: " + r.run_dir) << "</system-out>\n";
    o << "    </testcase>\n";
  }
  o << "  </testsuite>\n</testsuites>\n";
  std::ofstream f(file);
  f << o.str();
  return static_cast<bool>(f);
}

bool write_results(const std::string& file, const Suite& suite, const std::vector<Result>& results, double wall,
                   int jobs, const std::string& shard) {
  nlohmann::ordered_json j;
  j["suite"] = suite.name;
  j["file"] = suite.file;
  j["jobs"] = jobs;
  j["shard"] = shard.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(shard);
  int passed = 0;
  for (const Result& r : results) passed += r.passed ? 1 : 0;
  j["cases_run"] = results.size();
  j["passed"] = passed;
  j["failed"] = static_cast<int>(results.size()) - passed;
  j["wall_time_s"] = wall;
  j["cases_per_s"] = wall > 0 ? static_cast<double>(results.size()) / wall : 0.0;
  auto& cases = j["cases"] = nlohmann::ordered_json::array();
  for (const Result& r : results) {
    nlohmann::ordered_json c;
    c["name"] = r.c->name;
    c["status"] = r.passed ? "pass" : "fail";
    c["wall_time_s"] = r.wall_s;
    c["run_dir"] = r.run_dir;
    c["scene"] = r.c->scene;
    c["sets"] = r.c->sets;
    c["params"] = r.c->params;
    c["exit_code"] = r.exit_code;
    auto& checks = c["checks"] = nlohmann::ordered_json::array();
    for (const Check& k : r.checks)
      checks.push_back({{"expectation", k.expectation}, {"ok", k.ok}, {"detail", k.detail}, {"where", k.where}});
    cases.push_back(c);
  }
  std::ofstream f(file);
  f << j.dump(2) << "\n";
  return static_cast<bool>(f);
}

int run_suite(const SuiteArgs& args) {
  control::Diagnostics diags;
  Suite suite = load_suite(args.file, diags);
  for (const control::Diagnostic& d : diags.items()) std::cerr << d.str() << "\n";
  if (diags.has_errors()) {
    std::cerr << args.file << ": " << diags.error_count() << " error(s)\n";
    return kExitBadInput;
  }

  // filter, then shard
  std::vector<SuiteCase> cases;
  for (const SuiteCase& c : suite.cases)
    if (args.filter.empty() || glob_match(args.filter, c.name)) cases.push_back(c);
  std::string shard;
  if (!args.shard.empty()) {
    int i = 0, n = 0;
    char extra = 0;
    if (std::sscanf(args.shard.c_str(), "%d/%d%c", &i, &n, &extra) != 2 || n < 1 || i < 1 || i > n) {
      std::cerr << "dexphase suite: error: --shard " << args.shard << ": expected I/N with 1 <= I <= N\n";
      return kExitBadInput;
    }
    cases = shard_cases(cases, i, n);
    shard = args.shard;
  }
  if (args.list) {
    for (const SuiteCase& c : cases) {
      std::cout << c.name;
      for (const std::string& p : c.params) std::cout << "  " << p;
      std::cout << "\n";
    }
    return kExitOk;
  }
  if (cases.empty()) {
    std::cerr << "dexphase suite: error: no case of " << suite.file << " is left"
              << (args.filter.empty() ? "" : " after --filter " + args.filter)
              << (shard.empty() ? "" : " in shard " + shard) << "\n";
    return kExitBadInput;
  }

  const int jobs = args.jobs > 0 ? args.jobs : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const std::string out = args.out.empty() ? (fs::path("suite-runs") / (suite.name + "-" + stamp())).string() : args.out;
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) {
    std::cerr << "dexphase suite: error: cannot create " << out << ": " << ec.message() << "\n";
    return kExitFailure;
  }

  const bool tty = isatty(STDERR_FILENO) != 0;
  std::vector<Result> results(cases.size());
  std::vector<Child> children(cases.size());
  std::vector<std::size_t> running;
  std::size_t next = 0, done = 0, failed = 0;
  const Clock::time_point t0 = Clock::now();
  std::cout << "suite " << suite.name << ": " << cases.size() << " case(s), " << jobs << " job(s), outputs in " << out
            << "\n"
            << std::flush;

  auto progress = [&]() {
    if (!tty) return;
    const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
    std::string names;
    for (std::size_t k : running) names += (names.empty() ? "" : ", ") + cases[k].name;
    if (names.size() > 50) names = names.substr(0, 47) + "...";
    std::fprintf(stderr, "\r\033[K  [%zu/%zu] %zu failed, %.1f s  running: %s", done, cases.size(), failed, wall,
                 names.c_str());
    std::fflush(stderr);
  };
  auto finished_line = [&](const Result& r) {
    if (tty) std::fprintf(stderr, "\r\033[K");
    std::cout << "  [" << done << "/" << cases.size() << "] " << (r.passed ? "PASS" : "FAIL") << "  " << r.c->name
              << "  " << fixed(r.wall_s, 1) << " s" << (r.passed ? "" : "  " + first_failure(r)) << "\n"
              << std::flush;
  };

  while (done < cases.size()) {
    while (running.size() < static_cast<std::size_t>(jobs) && next < cases.size()) {
      const std::size_t k = next++;
      Result& r = results[k];
      r.c = &cases[k];
      r.run_dir = (fs::path(out) / cases[k].name).string();
      fs::remove_all(r.run_dir, ec);
      fs::create_directories(r.run_dir, ec);
      std::string error;
      if (ec || !children[k].start(cases[k], r.run_dir, error)) {
        r.checks.push_back({"the run starts", false, ec ? "cannot create " + r.run_dir + ": " + ec.message() : error,
                            cases[k].where});
        ++done;
        ++failed;
        finished_line(r);
        continue;
      }
      running.push_back(k);
    }
    bool any = false;
    for (std::size_t i = 0; i < running.size();) {
      const std::size_t k = running[i];
      int status = 0;
      bool ended = children[k].poll(status);
      bool timed_out = false;
      if (!ended && children[k].elapsed_s() > cases[k].timeout_s) {
        children[k].kill_now();
        while (!children[k].poll(status)) std::this_thread::sleep_for(std::chrono::milliseconds(5));
        ended = timed_out = true;
      }
      if (!ended) {
        ++i;
        continue;
      }
      any = true;
      Result& r = results[k];
      r.wall_s = children[k].elapsed_s();
      judge(r, status, timed_out);
      ++done;
      failed += r.passed ? 0 : 1;
      finished_line(r);
      running.erase(running.begin() + static_cast<std::ptrdiff_t>(i));
    }
    progress();
    if (!any) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (tty) std::fprintf(stderr, "\r\033[K");
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();

  // the table, then every failed expectation with its values and the run folder
  std::size_t width = 4;
  for (const SuiteCase& c : cases) width = std::max(width, c.name.size());
  std::cout << "\n" << "result  " << std::string("case") << std::string(width - 4, ' ') << "  time (s)  what differed\n";
  for (const Result& r : results) {
    std::string diff = r.passed ? "" : first_failure(r);
    if (diff.size() > 100) diff = diff.substr(0, 97) + "...";
    std::cout << (r.passed ? "pass    " : "FAIL    ") << r.c->name << std::string(width - r.c->name.size(), ' ')
              << "  " << std::string(8 - std::min<std::size_t>(8, fixed(r.wall_s, 1).size()), ' ') << fixed(r.wall_s, 1)
              << "  " << diff << "\n";
  }
  if (failed > 0) {
    std::cout << "\nfailures:\n";
    for (const Result& r : results) {
      if (r.passed) continue;
      std::cout << "case " << r.c->name << " (" << r.c->where << "): FAILED\n";
      for (const Check& c : r.checks)
        if (!c.ok) std::cout << "  " << c.where << ": expectation `" << c.expectation << "` failed: " << c.detail << "\n";
      std::cout << "  run folder: " << r.run_dir << "\n";
    }
  }
  std::cout << "\n" << (cases.size() - failed) << " passed, " << failed << " failed\n";
  std::cout << "suite " << suite.name << ": " << cases.size() << " case(s) in " << fixed(wall, 1) << " s ("
            << fixed(static_cast<double>(cases.size()) / wall, 2) << " cases/s, " << jobs << " job(s)); results in "
            << (fs::path(out) / "results.json").string() << "\n";

  bool io_ok = write_results((fs::path(out) / "results.json").string(), suite, results, wall, jobs, shard);
  if (!args.junit.empty()) {
    const fs::path parent = fs::path(args.junit).parent_path();
    if (!parent.empty()) fs::create_directories(parent, ec);
    if (!write_junit(args.junit, suite, results, wall)) {
      std::cerr << "dexphase suite: error: cannot write " << args.junit << "\n";
      io_ok = false;
    }
  }
  return failed == 0 && io_ok ? kExitOk : kExitFailure;
}

}  // namespace

Command add_suite_command(CLI::App& app) {
  auto args = std::make_shared<SuiteArgs>();
  CLI::App* sub = app.add_subcommand(
      "suite", "Run a suite of cases (docs/suites.md) as parallel `dexphase run` processes and check each against "
               "its expectations; exit 0 when every case passes, 1 when one fails, 2 on bad input");
  sub->add_option("FILE", args->file, "Suite file (YAML)")->required()->check(CLI::ExistingFile);
  sub->add_option("--jobs,-j", args->jobs, "Cases run at once (default: the number of cores)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--shard", args->shard, "Run only shard I of N (1-based): every N-th case from the I-th on")
      ->type_name("I/N");
  sub->add_option("--filter", args->filter, "Run only the cases whose name matches this glob (`*`, `?`, `[...]`)")
      ->type_name("GLOB");
  sub->add_option("--junit", args->junit, "Also write the results as JUnit XML to this file")->type_name("OUT.xml");
  sub->add_option("--out", args->out, "Output folder: a run folder per case and results.json "
                                      "(default: suite-runs/<suite>-<YYYYmmdd-HHMMSS>)");
  sub->add_flag("--list", args->list, "Print the cases (after --filter and --shard) and exit without running them");
  return {sub, [args]() { return run_suite(*args); }};
}

}  // namespace dexphase::apps
