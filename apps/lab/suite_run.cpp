#include "lab/suite_run.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "command.hpp"
#include "dexphase/control/spec/scene_loader.hpp"
#include "dexphase/sim/simulation.hpp"
#include "lab/run_report.hpp"

extern char** environ;

namespace dexphase::apps {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Why the folder for case `name` under `out` (canonical) cannot be (re)made, or empty: it
// may be missing, empty, or a folder with the marker directly inside `out`.
std::string case_dir_conflict(const fs::path& out, const std::string& name) {
  const fs::path dir = out / name;
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(dir, ec);
  if (!fs::exists(st)) return {};
  if (fs::is_symlink(st)) return dir.string() + " is a symbolic link, not a case folder the suite made; it is kept";
  if (!fs::is_directory(st)) return dir.string() + " exists and is not a folder; it is kept";
  const fs::path canon = fs::canonical(dir, ec);
  if (ec || canon.parent_path() != out) return dir.string() + " is not inside " + out.string() + "; it is kept";
  if (fs::is_regular_file(fs::symlink_status(dir / kSuiteCaseMarker, ec))) return {};
  if (fs::is_empty(dir, ec) && !ec) return {};
  return dir.string() + " exists and was not made by `dexphase suite` (no " + kSuiteCaseMarker +
         " in it); it is kept: move it away or give another --out";
}

// The case's folder, empty but for the marker; an error message when it cannot be made.
std::string make_case_dir(const fs::path& out, const std::string& name) {
  if (std::string conflict = case_dir_conflict(out, name); !conflict.empty()) return conflict;
  const fs::path dir = out / name;
  std::error_code ec;
  if (fs::exists(fs::symlink_status(dir, ec))) {
    fs::remove_all(dir, ec);
    if (ec) return "cannot remove the earlier " + dir.string() + ": " + ec.message();
  }
  fs::create_directory(dir, ec);
  if (ec) return "cannot create " + dir.string() + ": " + ec.message();
  std::ofstream marker(dir / kSuiteCaseMarker);
  marker << "a case folder made by dexphase suite; the suite removes it before running the case again\n";
  if (!marker.flush()) return "cannot write " + (dir / kSuiteCaseMarker).string();
  return {};
}

// SIGINT and SIGTERM: the first stops the suite (forwarded to the running cases), a
// second one kills them at once.
volatile std::sig_atomic_t g_signal = 0;
volatile std::sig_atomic_t g_signal_count = 0;

void on_suite_stop_signal(int signo) {
  if (g_signal == 0) g_signal = signo;
  g_signal_count = g_signal_count + 1;
}

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_suite_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

const char* signal_name(int signo) { return signo == SIGINT ? "SIGINT" : signo == SIGTERM ? "SIGTERM" : "a signal"; }

// Seconds a stopped case has to write its outputs before it is killed.
constexpr double kStopGraceS = 30.0;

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

// How a case runs: the scene's own world (sim), or a `dexphase plant` process on a bus.
struct Backend {
  std::string name = "sim";
  int domain = 0;     // dds: the domain of the case, one per job slot
  std::string iface;  // can: the interface of the case, one per job slot
  bool fd = false;    // can: CAN FD
};

// Spawn `dexphase ARGS...` with stdout and stderr to `log`, stdin from /dev/null, in
// process group `group` (0: a group of its own) with SIGINT and SIGTERM at their defaults.
pid_t spawn(const std::string& dexphase, std::vector<std::string> args, const std::string& log, pid_t group,
            std::string& error) {
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setpgroup(&attr, group);
  sigset_t stop, none;
  sigemptyset(&stop);
  sigaddset(&stop, SIGINT);
  sigaddset(&stop, SIGTERM);
  sigemptyset(&none);
  posix_spawnattr_setsigdefault(&attr, &stop);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETSIGMASK);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, dexphase.c_str(), &fa, &attr, argv.data(), environ);
  posix_spawnattr_destroy(&attr);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) {
    error = std::string("posix_spawn failed: ") + std::strerror(rc);
    return -1;
  }
  return pid;
}

// Fork a child that runs `in_process(args)` with stdout and stderr to `log`, stdin from
// /dev/null, in a process group of its own, SIGINT and SIGTERM at their defaults and
// nothing blocked, then `after(its return value)` (when given), and exits with that value
// (without running this process's exit handlers: the child is a copy of it).
pid_t fork_run(const std::function<int(std::vector<std::string>&)>& in_process, std::vector<std::string> args,
               const std::string& log, const std::function<void(int code)>& after, std::string& error) {
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) {
    error = std::string("fork failed: ") + std::strerror(errno);
    return -1;
  }
  if (pid > 0) {
    ::setpgid(pid, pid);  // both sides, so that the group exists before either relies on it
    return pid;
  }
  ::setpgid(0, 0);
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  ::sigaction(SIGINT, &dfl, nullptr);
  ::sigaction(SIGTERM, &dfl, nullptr);
  sigset_t none;
  sigemptyset(&none);
  ::sigprocmask(SIG_SETMASK, &none, nullptr);
  const int in = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  const int out = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (in < 0 || out < 0 || ::dup2(in, STDIN_FILENO) < 0 || ::dup2(out, STDOUT_FILENO) < 0 ||
      ::dup2(out, STDERR_FILENO) < 0)
    ::_exit(kExitFailure);
  int code = kExitFailure;
  try {
    code = in_process(args);
    if (after) after(code);
  } catch (...) {
    code = kExitFailure;
  }
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
  ::_exit(code);
}

// A `dexphase run` child writing into its own folder; stdout and stderr go to run.log.
// Each child leads a process group of its own: a terminal's Ctrl-C reaches only the
// suite, which forwards it to every running group (and a kill reaches what a run spawned).
// Against a plant (--backend dds|can) the case is two processes in one group: `dexphase
// plant --lockstep --once` (the group's leader; plant.log, the world's ground truth in
// plant_truth.csv) and `dexphase run --backend dds|can --lockstep` on the case's own DDS
// domain or CAN interface.
class Child {
 public:
  bool start(const std::string& dexphase, const std::function<int(std::vector<std::string>&)>& in_process,
             const SuiteCase& c, const std::string& dir, const Backend& backend, std::string& error) {
    std::vector<std::string> sets;
    for (const std::string& s : c.sets) sets.insert(sets.end(), {"--set", s});
    std::vector<std::string> args = {"dexphase", "run", c.scene};
    args.insert(args.end(), sets.begin(), sets.end());
    if (backend.name == "sim") {
      if (c.seed) args.insert(args.end(), {"--seed", std::to_string(*c.seed)});
    } else {
      // the plant's world is the one the seed seeds: both sides load the same scene
      if (c.seed) sets.insert(sets.end(), {"--set", "physics.seed=" + std::to_string(*c.seed)});
      if (c.seed) args.insert(args.end(), {"--set", "physics.seed=" + std::to_string(*c.seed)});
      // the case's own domain or bus
      std::vector<std::string> bus = {"--domain", std::to_string(backend.domain)};
      if (backend.name == "can") {
        bus = {"--iface", backend.iface};
        if (backend.fd) bus.push_back("--fd");
      }
      std::vector<std::string> plant = {"dexphase", "plant", c.scene};
      plant.insert(plant.end(), sets.begin(), sets.end());
      plant.insert(plant.end(), {"--transport", backend.name});
      plant.insert(plant.end(), bus.begin(), bus.end());
      plant.insert(plant.end(), {"--once", "--lockstep", "--command-timeout", "2", "--truth",
                                 (fs::path(dir) / kPlantTruthFile).string(), "--log",
                                 (fs::path(dir) / "plant.jsonl").string()});
      plant_pid_ = spawn(dexphase, plant, (fs::path(dir) / "plant.log").string(), 0, error);
      if (plant_pid_ <= 0) return false;
      group_ = plant_pid_;
      // the plant's command timeout and the controller's state timeout alike generous: in
      // lockstep the controller's ticks pace the world, and a loaded machine (or a CAN
      // guest's one virtual CPU) must not trip a watchdog (measured inside user-mode Linux
      // with the default 50 ms: "the hand's liveliness was lost" at the start of 2 of 23
      // cases, two sessions starting at once)
      args.insert(args.end(), {"--backend", backend.name});
      args.insert(args.end(), bus.begin(), bus.end());
      args.insert(args.end(), {"--lockstep", "--state-timeout", "2"});
    }
    if (c.duration_s) args.insert(args.end(), {"--duration", fixed(*c.duration_s, 6)});
    args.insert(args.end(), {"--out", dir});
    const std::string log = (fs::path(dir) / "run.log").string();
    // a forked case judges itself once its run has ended (its checks into kCaseChecksFile,
    // which the suite reads): reading the outputs runs on the case's own core
    const SuiteCase* judged = &c;
    const std::function<void(int)> judge_self = [judged, dir](int code) {
      if (code != kExitBadInput) write_case_checks(dir, evaluate_case(*judged, dir));
    };
    pid_ = backend.name == "sim" && in_process ? fork_run(in_process, args, log, judge_self, error)
                                               : spawn(dexphase, args, log, group_, error);
    if (pid_ <= 0) {
      pid_ = -1;
      if (plant_pid_ > 0) {
        ::kill(-group_, SIGKILL);
        waitpid(plant_pid_, nullptr, 0);
        plant_pid_ = -1;
      }
      return false;
    }
    if (group_ == 0) group_ = pid_;
    start_ = Clock::now();
    return true;
  }
  // true once the child has ended (reaped): the run, and then its plant (given
  // kPlantGraceS to end its session, then killed)
  bool poll(int& status) {
    if (pid_ > 0) {
      const pid_t r = waitpid(pid_, &run_status_, WNOHANG);
      if (r != pid_) return false;
      pid_ = -1;
      run_ended_ = Clock::now();
    }
    if (plant_pid_ > 0) {
      const pid_t r = waitpid(plant_pid_, &plant_status_, WNOHANG);
      if (r != plant_pid_) {
        if (std::chrono::duration<double>(Clock::now() - run_ended_).count() < kPlantGraceS) return false;
        ::kill(-group_, SIGKILL);
        waitpid(plant_pid_, &plant_status_, 0);
        plant_killed_ = true;
      }
      plant_pid_ = -1;
    }
    status = run_status_;
    group_ = 0;  // reaped: its pids (and group id) may be reused
    return true;
  }
  // `signo` to the child's process group
  void signal(int signo) {
    if (group_ > 0) ::kill(-group_, signo);
  }
  void kill_now() { signal(SIGKILL); }
  double elapsed_s() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }
  // a plant case: how the plant ended (after poll returned true)
  bool had_plant() const { return had_plant_; }
  bool plant_ok() const { return !plant_killed_ && WIFEXITED(plant_status_) && WEXITSTATUS(plant_status_) == 0; }
  std::string plant_end() const {
    if (plant_killed_) return "killed " + fixed(kPlantGraceS, 0) + " s after the run ended";
    if (WIFSIGNALED(plant_status_)) return "died of signal " + std::to_string(WTERMSIG(plant_status_));
    return "exit " + std::to_string(WIFEXITED(plant_status_) ? WEXITSTATUS(plant_status_) : -1);
  }
  void note_plant() { had_plant_ = plant_pid_ > 0; }

 private:
  static constexpr double kPlantGraceS = 10.0;
  pid_t pid_ = -1;
  pid_t plant_pid_ = -1;
  pid_t group_ = 0;
  int run_status_ = 0;
  int plant_status_ = 0;
  bool plant_killed_ = false;
  bool had_plant_ = false;
  Clock::time_point start_;
  Clock::time_point run_ended_;
};

// Load `scene` and step its world once, throwing the result away: the first run in a
// process binds the libraries' symbols (lazily, at each function's first call) and builds
// function-local tables; done once in the suite, each forked case finds them done. A
// scene that does not load is reported by its cases' runs, not here.
void warm_up(const std::string& scene) {
  try {
    const control::LoadedScene loaded = control::load_scene_file(scene);
    if (!loaded.ok() || !loaded.hand) return;
    sim::Simulation simulation(loaded);
    simulation.step();
  } catch (const std::exception&) {
  }
}

// Judge a finished child.
void judge(CaseResult& r, int status, bool timed_out) {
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
    // a forked case judged itself; a spawned one (or a case whose file is missing or
    // unreadable) is judged here
    std::optional<std::vector<Check>> own = read_case_checks(r.run_dir);
    r.checks = own ? std::move(*own) : evaluate_case(*r.c, r.run_dir);
  }
  r.passed = std::all_of(r.checks.begin(), r.checks.end(), [](const Check& c) { return c.ok; });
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

bool write_junit(const std::string& file, const Suite& suite, const std::vector<CaseResult>& results, double wall) {
  int failures = 0, errors = 0;
  for (const CaseResult& r : results) (r.interrupted ? errors : failures) += r.passed ? 0 : 1;
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  o << "<testsuites name=\"" << xml(suite.name) << "\" tests=\"" << results.size() << "\" failures=\"" << failures
    << "\" errors=\"" << errors << "\" time=\"" << fixed(wall, 3) << "\">\n";
  o << "  <testsuite name=\"" << xml(suite.name) << "\" tests=\"" << results.size() << "\" failures=\"" << failures
    << "\" errors=\"" << errors << "\" skipped=\"0\" time=\"" << fixed(wall, 3) << "\">\n";
  for (const CaseResult& r : results) {
    o << "    <testcase classname=\"" << xml(suite.name) << "\" name=\"" << xml(r.c->name) << "\" time=\""
      << fixed(r.wall_s, 3) << "\">\n";
    if (!r.passed) {
      std::string body;
      for (const Check& c : r.checks)
        if (!c.ok) body += c.where + ": " + c.expectation + ": " + c.detail + "\n";
      body += "run folder: " + r.run_dir + "\n";
      const char* element = r.interrupted ? "error" : "failure";
      o << "      <" << element << " message=\"" << xml(first_failure(r)) << "\" type=\""
        << (r.interrupted ? "interrupted" : "expectation") << "\">" << xml(body) << "</" << element << ">\n";
    }
    o << "      <system-out>" << xml("run folder: " + r.run_dir) << "</system-out>\n";
    o << "    </testcase>\n";
  }
  o << "  </testsuite>\n</testsuites>\n";
  std::ofstream f(file);
  f << o.str();
  return static_cast<bool>(f);
}

bool write_results(const std::string& file, const Suite& suite, const std::vector<CaseResult>& results, double wall,
                   int jobs, const std::string& backend, const std::string& shard, int stop_signal,
                   std::size_t not_run) {
  nlohmann::ordered_json j;
  j["suite"] = suite.name;
  j["file"] = suite.file;
  j["jobs"] = jobs;
  j["backend"] = backend;
  j["shard"] = shard.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(shard);
  int passed = 0, interrupted = 0;
  for (const CaseResult& r : results) {
    passed += r.passed ? 1 : 0;
    interrupted += r.interrupted ? 1 : 0;
  }
  j["cases_run"] = results.size();
  j["passed"] = passed;
  j["failed"] = static_cast<int>(results.size()) - passed - interrupted;
  j["interrupted"] = interrupted;
  j["not_run"] = not_run;
  j["interrupted_by"] = stop_signal ? nlohmann::ordered_json(signal_name(stop_signal)) : nlohmann::ordered_json(nullptr);
  j["wall_time_s"] = wall;
  j["cases_per_s"] = wall > 0 ? static_cast<double>(results.size()) / wall : 0.0;
  auto& cases = j["cases"] = nlohmann::ordered_json::array();
  for (const CaseResult& r : results) {
    nlohmann::ordered_json c;
    c["name"] = r.c->name;
    c["status"] = case_status(r);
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

}  // namespace

const char* case_status(const CaseResult& r) { return r.passed ? "pass" : r.interrupted ? "interrupted" : "fail"; }

std::string first_failure(const CaseResult& r) {
  for (const Check& c : r.checks)
    if (!c.ok) return c.expectation + ": " + c.detail;
  return "";
}

SuiteRun run_suite_cases(const Suite& suite, const std::vector<SuiteCase>& cases, const SuiteRunOptions& options,
                         std::ostream& out, std::ostream& err) {
  SuiteRun run;
  const std::string& dir = options.out;
  const int jobs = options.jobs;
  std::error_code ec;
  fs::create_directories(dir, ec);
  const fs::path out_canon = ec ? fs::path() : fs::canonical(dir, ec);
  if (ec) {
    err << "dexphase suite: error: cannot create " << dir << ": " << ec.message() << "\n";
    run.exit_code = kExitFailure;
    return run;
  }
  // a folder at a case's path that the suite did not make is kept, and nothing runs
  std::size_t conflicts = 0;
  for (const SuiteCase& c : cases)
    if (const std::string why = case_dir_conflict(out_canon, c.name); !why.empty()) {
      err << "dexphase suite: error: --out " << dir << ": " << why << "\n";
      ++conflicts;
    }
  if (conflicts > 0) {
    err << "dexphase suite: error: " << conflicts << " case folder(s) in " << dir
        << " were not made by `dexphase suite`; no case was run\n";
    run.exit_code = kExitBadInput;
    return run;
  }

  const bool tty = options.progress;
  std::vector<CaseResult> results(cases.size());
  std::vector<Child> children(cases.size());
  std::vector<std::size_t> running;
  std::vector<int> slot(cases.size(), -1);           // a plant case's job slot
  std::vector<bool> slot_busy(static_cast<std::size_t>(jobs), false);
  std::size_t next = 0, done = 0, failed = 0;
  const Clock::time_point t0 = Clock::now();
  out << "suite " << suite.name << ": " << cases.size() << " case(s), " << jobs << " job(s), outputs in " << dir
      << "\n"
      << std::flush;

  auto progress = [&]() {
    if (!tty) return;
    const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
    std::string names;
    for (std::size_t k : running) names += (names.empty() ? "" : ", ") + cases[k].name;
    if (names.size() > 50) names = names.substr(0, 47) + "...";
    char line[160];
    std::snprintf(line, sizeof line, "\r\033[K  [%zu/%zu] %zu failed, %.1f s  running: %s", done, cases.size(), failed,
                  wall, names.c_str());
    err << line << std::flush;
  };
  auto finished_line = [&](const CaseResult& r) {
    if (tty) err << "\r\033[K" << std::flush;
    out << "  [" << done << "/" << cases.size() << "] "
        << (r.passed ? "PASS" : r.interrupted ? "INTERRUPTED" : "FAIL") << "  " << r.c->name << "  "
        << fixed(r.wall_s, 1) << " s" << (r.passed ? "" : "  " + first_failure(r)) << "\n"
        << std::flush;
  };

  // SIGINT/SIGTERM: no case starts any more, the running ones get the signal and are
  // waited for (killed after kStopGraceS or on a second signal)
  install_stop_handlers();
  // SIGCHLD blocked, so that the loop below can wait for it (children unblock it)
  sigset_t sigchld, old_mask;
  sigemptyset(&sigchld);
  sigaddset(&sigchld, SIGCHLD);
  ::sigprocmask(SIG_BLOCK, &sigchld, &old_mask);
  struct Ended {
    std::size_t k;
    int status;
    bool timed_out;
  };
  std::vector<Ended> ended;
  // forked children find their scenes parsed, and what every run does once in a process
  // done: the libraries' symbols bound (lazily, at their first call), the registries and
  // other function-local tables built
  if (options.backend == "sim" && options.in_process) {
    std::set<std::string> scenes;
    for (const SuiteCase& c : cases) scenes.insert(c.scene);
    if (!scenes.empty()) warm_up(*scenes.begin());  // first: a load takes its preparsed document
    for (const std::string& s : scenes) control::preparse_scene_file(s);
  }
  int stop_signal = 0;
  bool killed = false;
  Clock::time_point stopped_at;
  while (done < cases.size() && !(stop_signal && running.empty())) {
    if (g_signal && !stop_signal) {
      stop_signal = g_signal;
      stopped_at = Clock::now();
      if (tty) err << "\r\033[K" << std::flush;
      err << "dexphase suite: " << signal_name(stop_signal) << ": stopping " << running.size()
          << " running case(s); " << (cases.size() - next) << " not started\n";
      for (std::size_t k : running) children[k].signal(stop_signal);
    }
    if (stop_signal && !killed &&
        (g_signal_count > 1 || std::chrono::duration<double>(Clock::now() - stopped_at).count() > kStopGraceS)) {
      for (std::size_t k : running) children[k].kill_now();
      killed = true;
    }
    bool any = false;
    for (std::size_t i = 0; i < running.size();) {
      const std::size_t k = running[i];
      int status = 0;
      bool finished = children[k].poll(status);
      bool timed_out = false;
      if (!finished && !stop_signal && children[k].elapsed_s() > cases[k].timeout_s) {
        children[k].kill_now();
        while (!children[k].poll(status)) std::this_thread::sleep_for(std::chrono::milliseconds(5));
        finished = timed_out = true;
      }
      if (!finished) {
        ++i;
        continue;
      }
      any = true;
      if (slot[k] >= 0) slot_busy[static_cast<std::size_t>(slot[k])] = false;
      results[k].wall_s = children[k].elapsed_s();
      ended.push_back({k, status, timed_out});
      running.erase(running.begin() + static_cast<std::ptrdiff_t>(i));
    }
    while (!stop_signal && running.size() < static_cast<std::size_t>(jobs) && next < cases.size()) {
      const std::size_t k = next++;
      CaseResult& r = results[k];
      r.c = &cases[k];
      r.run_dir = (fs::path(dir) / cases[k].name).string();
      std::string error = make_case_dir(out_canon, cases[k].name);
      Backend backend;
      backend.name = options.backend;
      if (backend.name != "sim") {
        // the lowest free job slot: one DDS domain per slot, so two cases never share one
        const auto free = std::find(slot_busy.begin(), slot_busy.end(), false);
        slot[k] = static_cast<int>(free - slot_busy.begin());
        slot_busy[static_cast<std::size_t>(slot[k])] = true;
        backend.domain = options.domain + slot[k];
        if (backend.name == "can") {
          backend.iface = options.ifaces[static_cast<std::size_t>(slot[k])];
          backend.fd = options.fd;
        }
      }
      if (!error.empty() ||
          !children[k].start(options.dexphase, options.in_process, cases[k], r.run_dir, backend, error)) {
        if (slot[k] >= 0) slot_busy[static_cast<std::size_t>(slot[k])] = false;
        r.checks.push_back({"the run starts", false, error, cases[k].where});
        ++done;
        ++failed;
        finished_line(r);
        continue;
      }
      children[k].note_plant();
      running.push_back(k);
    }
    // judged after the free slots have their next cases: reading a run's outputs is work
    // that runs alongside them
    for (const Ended& e : ended) {
      const std::size_t k = e.k;
      const int status = e.status;
      const bool timed_out = e.timed_out;
      CaseResult& r = results[k];
      // a run stopped by the forwarded signal (exit 130, or killed by it) did not finish
      const bool stopped = stop_signal && ((WIFEXITED(status) && WEXITSTATUS(status) == kExitInterrupted) ||
                                           WIFSIGNALED(status));
      if (stopped) {
        r.interrupted = true;
        r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        const std::string log = tail((fs::path(r.run_dir) / "run.log").string(), 2);
        r.checks.push_back({"the run ends", false,
                            std::string("interrupted by ") + signal_name(stop_signal) + " after " +
                                fixed(r.wall_s, 1) + " s (" +
                                (WIFEXITED(status) ? "exit " + std::to_string(WEXITSTATUS(status))
                                                   : "killed by signal " + std::to_string(WTERMSIG(status))) +
                                ")" + (log.empty() ? "" : "; log: " + log),
                            r.c->where});
      } else {
        judge(r, status, timed_out);
        if (children[k].had_plant() && !children[k].plant_ok()) {
          r.checks.push_back({"the plant ends", false,
                              "`dexphase plant` " + children[k].plant_end() + "; log: " +
                                  tail((fs::path(r.run_dir) / "plant.log").string(), 3),
                              r.c->where});
          r.passed = false;
        }
        failed += r.passed ? 0 : 1;
      }
      ++done;
      finished_line(r);
    }
    ended.clear();
    progress();
    // nothing ended: wait for a child to (SIGCHLD, blocked and taken here), a stop signal
    // (its handler interrupts the wait) or 20 ms
    if (!any && !running.empty()) {
      const timespec wait{0, 20'000'000};
      ::sigtimedwait(&sigchld, nullptr, &wait);
    }
  }
  if (tty) err << "\r\033[K" << std::flush;
  ::sigprocmask(SIG_SETMASK, &old_mask, nullptr);
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();

  // the cases that were started, in file order (all of them unless stopped)
  std::vector<CaseResult> ran;
  for (const CaseResult& r : results)
    if (r.c) ran.push_back(r);
  const std::size_t not_run = cases.size() - ran.size();
  std::size_t interrupted = 0;
  for (const CaseResult& r : ran) interrupted += r.interrupted ? 1 : 0;

  // the table, then every failed expectation with its values and the run folder
  std::size_t width = 4;
  for (const CaseResult& r : ran) width = std::max(width, r.c->name.size());
  out << "\n" << "result  " << std::string("case") << std::string(width - 4, ' ') << "  time (s)  what differed\n";
  for (const CaseResult& r : ran) {
    std::string diff = r.passed ? "" : first_failure(r);
    if (diff.size() > 100) diff = diff.substr(0, 97) + "...";
    out << (r.passed ? "pass    " : r.interrupted ? "INTR    " : "FAIL    ") << r.c->name
        << std::string(width - r.c->name.size(), ' ') << "  "
        << std::string(8 - std::min<std::size_t>(8, fixed(r.wall_s, 1).size()), ' ') << fixed(r.wall_s, 1)
        << "  " << diff << "\n";
  }
  if (failed > 0) {
    out << "\nfailures:\n";
    for (const CaseResult& r : ran) {
      if (r.passed || r.interrupted) continue;
      out << "case " << r.c->name << " (" << r.c->where << "): FAILED\n";
      for (const Check& c : r.checks)
        if (!c.ok) out << "  " << c.where << ": expectation `" << c.expectation << "` failed: " << c.detail << "\n";
      out << "  run folder: " << r.run_dir << "\n";
    }
  }
  out << "\n" << (ran.size() - failed - interrupted) << " passed, " << failed << " failed";
  if (stop_signal)
    out << ", " << interrupted << " interrupted, " << not_run << " not run (stopped by "
        << signal_name(stop_signal) << ")";
  out << "\n";
  out << "suite " << suite.name << ": " << ran.size() << " case(s) in " << fixed(wall, 1) << " s ("
      << fixed(static_cast<double>(ran.size()) / wall, 2) << " cases/s, " << jobs << " job(s)); results in "
      << (fs::path(dir) / "results.json").string() << "\n";

  bool io_ok = write_results((fs::path(dir) / "results.json").string(), suite, ran, wall, jobs, options.backend, options.shard,
                             stop_signal, not_run);
  if (!io_ok) err << "dexphase suite: error: cannot write " << (fs::path(dir) / "results.json").string() << "\n";
  if (!options.junit.empty()) {
    const fs::path parent = fs::path(options.junit).parent_path();
    if (!parent.empty()) fs::create_directories(parent, ec);
    if (!write_junit(options.junit, suite, ran, wall)) {
      err << "dexphase suite: error: cannot write " << options.junit << "\n";
      io_ok = false;
    }
  }
  const int exit_code = stop_signal ? kExitInterrupted : failed == 0 && io_ok ? kExitOk : kExitFailure;
  return {exit_code, std::move(ran), failed, interrupted, not_run, stop_signal, wall};
}

}  // namespace dexphase::apps
