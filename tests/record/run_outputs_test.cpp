// A run's outputs: SignalLog (columns, the ring buffer, the writer, a file that a killed
// process leaves readable), TaskSignals (the standard columns of an executive), and the
// exact content of events.jsonl and summary.json for a scripted run.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <thread>

#include "dexphase/control/core/executive.hpp"
#include "dexphase/control/core/registry.hpp"
#include "dexphase/record/event_confidences.hpp"
#include "dexphase/record/run_outputs.hpp"
#include "dexphase/record/signal_log.hpp"
#include "dexphase/record/task_signals.hpp"
#include "support/alloc_counter.hpp"
#include "support/task_builder.hpp"
#include "support/temp_root.hpp"

namespace dexphase::testing {
namespace {

namespace fs = std::filesystem;
using std::chrono::nanoseconds;
using namespace record;  // the run folder's writers

nanoseconds at(int tick) { return nanoseconds(static_cast<std::int64_t>(tick) * 1'000'000); }

// a fresh folder per test, under one removed when the test process ends
std::string work_dir(const std::string& name) {
  static const TempRoot root("dexphase_run_outputs");
  return root.fresh(name);
}

std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  for (std::string line; std::getline(s, line);) out.push_back(line);
  return out;
}

// --- SignalLog --------------------------------------------------------------------------

TEST(SignalLog, ColumnsAreNamedOnceAndBeforeOpen) {
  SignalLog log;
  EXPECT_EQ(log.add_column("t"), 0);
  EXPECT_EQ(log.add_index_column("phase", {"A", "B"}), 1);
  EXPECT_EQ(log.column("phase"), 1);
  EXPECT_EQ(log.column("nope"), -1);
  EXPECT_TRUE(log.is_index_column(1));
  EXPECT_FALSE(log.is_index_column(0));
  EXPECT_EQ(log.index_names(1), (std::vector<std::string>{"A", "B"}));
  auto message = [&](auto&& f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  EXPECT_EQ(message([&] { log.add_column("t"); }), "SignalLog: duplicate column `t`");
  EXPECT_EQ(message([&] { log.add_column(""); }), "SignalLog: empty column name");
  EXPECT_EQ(message([&] { log.add_column("a,b"); }), "SignalLog: column name `a,b` holds a comma, quote or newline");
  log.open(work_dir("columns") + "/s.csv");
  EXPECT_EQ(message([&] { log.add_column("late"); }), "SignalLog: column `late` added after open()");
  log.close();
}

TEST(SignalLog, RowsReachTheFileInOrderWithTheirValues) {
  const std::string path = work_dir("rows") + "/signals.csv";
  SignalLog log;
  const int t = log.add_column("t");
  const int phase = log.add_index_column("phase", {"A", "B"});
  const int x = log.add_column("x");
  log.open(path);
  log.set(t, 0.0);
  log.set(x, 1.0 / 3.0);
  EXPECT_TRUE(log.commit());  // phase: -1 until set
  log.set(t, 0.001);
  log.set(phase, 1);
  EXPECT_TRUE(log.commit());  // x keeps its value
  log.set(t, 0.002);
  log.set(x, std::numeric_limits<double>::infinity());
  EXPECT_TRUE(log.commit());
  log.set(x, -std::numeric_limits<double>::infinity());
  EXPECT_TRUE(log.commit());
  log.set(x, std::numeric_limits<double>::quiet_NaN());
  log.set(t, 12345.678901234);
  EXPECT_TRUE(log.commit());
  log.close();
  EXPECT_EQ(log.committed(), 5u);
  EXPECT_EQ(log.written(), 5u);
  EXPECT_EQ(log.dropped(), 0u);
  EXPECT_EQ(read_file(path),
            "t,phase,x\n"
            "0,-1,0.333333333\n"
            "0.001,1,0.333333333\n"
            "0.002,1,inf\n"
            "0.002,1,-inf\n"
            "12345.6789,1,nan\n");
}

// The CSV keeps each column's last text and copies it while the value's bits repeat: a
// value that changes only in its sign (0, -0), turns nan or infinite, or comes back must
// still be written anew. 12000 rows of 40 columns (about 2.5 MB) committed while the writer
// sleeps are drained at once, and the drain hands them over in writes of about 1 MB.
TEST(SignalLog, RepeatedValuesAndALongDrainKeepEveryRowsText) {
  SignalLogOptions o;
  o.capacity_rows = 1 << 14;
  o.poll_period_s = 3600.0;  // one drain, at close()
  o.flush_period_s = 3600.0;
  SignalLog log(o);
  const int phase = log.add_index_column("phase", {"A", "B"});
  std::vector<int> cols;
  for (int c = 0; c < 39; ++c) cols.push_back(log.add_column("x" + std::to_string(c)));
  const std::string path = work_dir("repeat") + "/s.csv";
  log.open(path);
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> cycle = {0.0, -0.0, 0.0, 1.0 / 3.0, 1.0 / 3.0, nan, -inf, inf, 1e-300, 2.5, -0.0};
  const std::vector<std::string> text = {"0", "-0", "0", "0.333333333", "0.333333333", "nan", "-inf", "inf", "1e-300",
                                         "2.5", "-0"};
  std::string expected = "phase";
  for (int c = 0; c < 39; ++c) expected += ",x" + std::to_string(c);
  expected += "\n";
  constexpr int kRows = 12000;
  for (int r = 0; r < kRows; ++r) {
    log.set(phase, (r / 7) % 3 - 1);  // -1, 0, 1 in runs of 7
    expected += std::to_string((r / 7) % 3 - 1);
    for (int c = 0; c < 39; ++c) {
      // column c moves along the cycle every c + 1 rows, so some repeat often and some never
      const std::size_t k = static_cast<std::size_t>(r / (c + 1) + c) % cycle.size();
      const double v = c == 38 ? r * 1e-3 : cycle[k];
      log.set(cols[static_cast<std::size_t>(c)], v);
      char num[64];
      expected += ",";
      expected += c == 38 ? std::string(num, std::to_chars(num, num + sizeof num, v, std::chars_format::general, 9).ptr)
                          : text[k];
    }
    expected += "\n";
    ASSERT_TRUE(log.commit());
  }
  ASSERT_GT(expected.size(), 2u << 20) << "the rows fit one write: the test checks nothing";
  log.close();
  EXPECT_EQ(log.written(), static_cast<std::uint64_t>(kRows));
  const std::string got = read_file(path);
  ASSERT_EQ(got.size(), expected.size());
  EXPECT_TRUE(got == expected) << "the first difference at byte "
                               << std::mismatch(got.begin(), got.end(), expected.begin()).first - got.begin();
}

TEST(SignalLog, AFullRingDropsRowsInsteadOfWaiting) {
  SignalLogOptions o;
  o.capacity_rows = 4;
  // The writer drains once when it starts, then sleeps for an hour: the ring fills with at
  // most the rows that first pass took beyond its capacity, and close() must wake the
  // writer (were it to wait for the poll, the test would hang until ctest's timeout).
  o.poll_period_s = 3600.0;
  SignalLog log(o);
  const int c = log.add_column("i");
  const std::string path = work_dir("full") + "/s.csv";
  log.open(path);
  std::string kept = "i\n";
  int i = 0;
  for (; i < 64; ++i) {
    log.set(c, i);
    if (!log.commit()) break;  // full: dropped at once, not waited for
    kept += std::to_string(i) + "\n";
  }
  ASSERT_LT(i, 64) << "the ring never filled: the writer drained it while asleep";
  EXPECT_GE(i, 4) << "the ring holds its capacity";
  EXPECT_EQ(log.dropped(), 1u);
  EXPECT_EQ(log.committed(), static_cast<std::uint64_t>(i));
  log.close();
  EXPECT_EQ(log.written(), static_cast<std::uint64_t>(i));
  EXPECT_EQ(read_file(path), kept);
}

TEST(SignalLog, CommitAllocatesNothing) {
  if (!AllocCounter::available()) GTEST_SKIP() << "allocation counter unavailable (sanitizer build)";
  SignalLog log;
  const int c = log.add_column("x");
  log.open(work_dir("alloc") + "/s.csv");
  {
    CountAllocations count;
    for (int i = 0; i < 1000; ++i) {
      log.set(c, i);
      log.commit();
    }
    EXPECT_EQ(count.count(), 0u);
  }
  log.close();
  EXPECT_EQ(log.written(), 1000u);
}

TEST(SignalLog, OpeningAnUnwritableFileNamesIt) {
  SignalLog log;
  log.add_column("t");
  try {
    log.open("/nonexistent_dir/s.csv");
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent_dir/s.csv: cannot create: No such file or directory");
  }
}

double monotonic_s() {
  timespec ts;
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// A child process logs rows at 1 kHz, stamped with CLOCK_MONOTONIC (shared by both
// processes), and is killed with SIGKILL after its writer flushed twice by itself: every
// row flushed is in the file, which ends with a complete row.
TEST(SignalLog, AKilledProcessLeavesEveryRowItsWriterFlushed) {
  const std::string path = work_dir("killed") + "/signals.csv";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    SignalLog log;  // default flush period: 0.25 s
    const int t = log.add_column("t");
    const int i = log.add_column("i");
    log.open(path);
    for (int k = 0;; ++k) {
      log.set(t, monotonic_s());
      log.set(i, k);
      log.commit();
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  // kill it once the writer has flushed twice on its own (no close): the rows it flushed
  // stay in the file, however loaded the machine (ctest's timeout bounds the wait)
  auto rows_in_file = [&] { return lines_of(read_file(path)).size(); };
  std::size_t first_flush = 0;
  while ((first_flush = rows_in_file()) < 2) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::size_t before_kill = 0;
  while ((before_kill = rows_in_file()) <= first_flush) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const double killed_at = monotonic_s();
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFSIGNALED(status));

  const std::string text = read_file(path);
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');  // whole rows only
  const auto lines = lines_of(text);
  ASSERT_GE(lines.size(), 2u);
  EXPECT_EQ(lines[0], "t,i");
  // consecutive rows from 0, every row seen before the kill among them, none after it
  for (std::size_t k = 1; k < lines.size(); ++k) {
    const auto comma = lines[k].find(',');
    ASSERT_NE(comma, std::string::npos) << lines[k];
    EXPECT_EQ(std::stoi(lines[k].substr(comma + 1)), static_cast<int>(k) - 1);
  }
  EXPECT_GE(lines.size(), before_kill);
  const double last_t = std::stod(lines.back().substr(0, lines.back().find(',')));
  EXPECT_LE(last_t, killed_at);
}

// --- a scripted run -------------------------------------------------------------------

// Reach (left finger) until contact, Grasp until a 0.2 s timeout: success. The force on
// the left tip: 0 N, then 1 N from 0.1 s (contact at 0.5: the alert), 2 N from 0.2 s
// (contact at 1: the commit), 4 N from 0.3 s (past Grasp's soft limit of 3 N).
struct ScriptedRun {
  ScriptedRun() : spec(make_spec()), hand(two_finger_hand()), backend(hand), exec(spec, hand, backend.layout()) {
    backend.activate(nullptr);
    backend.set_force(0, [](double t) { return t >= 0.3 ? 4.0 : (t >= 0.2 ? 2.0 : (t >= 0.1 ? 1.0 : 0.0)); });
    frame.resize(backend.layout());
  }
  static TaskSpec make_spec() {
    TaskBuilder b;
    b.feature("fl", "{type: force_magnitude, finger: left}");
    b.event("contact", 0.5, 0.9, 0.1, {term("fl", Cdf::ramp(0.5, 1.5))});
    b.manager("Top", {chain("main", "Reach", {"Reach", "Grasp"})});
    b.action("Reach", {"left"}).exits = {exit_to("contact", to_phase("Grasp"))};
    auto& grasp = b.action("Grasp", {"left"});
    ConstraintSpec c;
    c.name = "squeeze";
    c.impl = plugin("{type: feature, feature: fl}");
    c.soft = 3.0;
    c.event = "squeeze";
    c.path = "task.phases.Grasp.constraints.squeeze";
    grasp.constraints = {c};
    grasp.timeout_s = 0.2;
    grasp.exits = {exit_to("timeout", to_outcome("success"))};
    return b.spec();
  }
  // one tick at `tick` ms; `signals` samples it when given
  void step(TaskSignals* signals = nullptr, SignalLog* log = nullptr) {
    backend.advance(tick * 1e-3);
    backend.read(frame);
    backend.write(exec.tick(at(tick), frame));
    if (signals) signals->sample(at(tick));
    if (log) log->commit();
    ++tick;
  }
  void run(int ticks) {
    while (tick < ticks && !exec.finished()) step();
  }
  TaskSpec spec;
  const HandModel& hand;
  ScriptedHand backend;
  Executive exec;
  SensorFrame frame;
  int tick = 0;
};

TEST(RunOutputs, EventsJsonlHasOneResolvedLinePerRecordInTimeOrder) {
  ScriptedRun r;
  r.run(1000);
  ASSERT_TRUE(r.exec.finished());
  EXPECT_EQ(events_jsonl(r.exec),
            R"({"kind":"alert","t":0.1,"event":"contact","confidence":0.5,"phase":"Reach"})"
            "\n"
            R"({"kind":"commit","t":0.2,"event":"contact","confidence":1.0,"phase":"Reach","to":"Grasp"})"
            "\n"
            R"({"kind":"violation","t":0.3,"phase":"Grasp","constraint":"squeeze","value":4.0,"limit":3.0,"limit_kind":"soft","event":null})"
            "\n"
            R"({"kind":"commit","t":0.4,"event":"timeout","confidence":1.0,"phase":"Grasp","to":"outcome:success"})"
            "\n"
            R"({"kind":"task_end","t":0.4,"phase":"Top","outcome":"success"})"
            "\n");
}

TEST(RunOutputs, SummaryJsonHasTheDocumentedKeysAndValues) {
  ScriptedRun r;
  r.run(1000);
  RunInfo info;
  info.scene = "scripted";
  info.seed = 42;
  info.duration_s = 0.401;
  info.metrics = {{"ticks", 401}, {"unbounded", std::numeric_limits<double>::infinity()}};
  info.notes = {{"backend", "scripted"}};
  EXPECT_EQ(run_outcome(r.exec, info), "success");
  EXPECT_EQ(summary_json(r.exec, info), R"({
  "outcome": "success",
  "task_outcome": "success",
  "reason": null,
  "fault": null,
  "non_finite": null,
  "duration_s": 0.401,
  "scene": "scripted",
  "seed": 42,
  "transitions": [
    {
      "t": 0.2,
      "from": "Reach",
      "to": "Grasp",
      "event": "contact",
      "confidence": 1.0
    },
    {
      "t": 0.4,
      "from": "Grasp",
      "to": "outcome:success",
      "event": "timeout",
      "confidence": 1.0
    }
  ],
  "alerts": [
    {
      "t": 0.1,
      "phase": "Reach",
      "event": "contact",
      "confidence": 0.5
    }
  ],
  "violations": [
    {
      "t": 0.3,
      "phase": "Grasp",
      "constraint": "squeeze",
      "value": 4.0,
      "limit": 3.0,
      "kind": "soft"
    }
  ],
  "metrics": {
    "ticks": 401.0,
    "unbounded": null,
    "records": 5,
    "records_dropped": 0
  },
  "phases": [
    "Top",
    "Reach",
    "Grasp"
  ],
  "events": [
    {
      "name": "contact",
      "preparatory": 0.5,
      "commitment": 0.9
    },
    {
      "name": "timeout",
      "preparatory": null,
      "commitment": 0.5
    },
    {
      "name": "trajectory_done",
      "preparatory": null,
      "commitment": 0.5
    },
    {
      "name": "startup_done",
      "preparatory": null,
      "commitment": 0.5
    },
    {
      "name": "squeeze",
      "preparatory": null,
      "commitment": 0.5
    },
    {
      "name": "success",
      "preparatory": null,
      "commitment": 0.5
    }
  ],
  "backend": "scripted"
}
)");
}

TEST(RunOutputs, StoppedOrSafeRunsAreAbortedWithTheirReason) {
  ScriptedRun r;
  r.run(150);
  RunInfo info;
  EXPECT_EQ(run_outcome(r.exec, info), "running");
  info.stopped_reason = "duration_s (0.15 s) reached before the task ended";
  EXPECT_EQ(run_outcome(r.exec, info), "aborted");
  const std::string s = summary_json(r.exec, info);
  EXPECT_NE(s.find(R"("outcome": "aborted")"), std::string::npos) << s;
  EXPECT_NE(s.find(R"("reason": "duration_s (0.15 s) reached before the task ended")"), std::string::npos) << s;
  r.exec.enter_safe_phase(at(150), "operator stop");
  EXPECT_EQ(run_outcome(r.exec, RunInfo{}), "aborted");
  EXPECT_NE(summary_json(r.exec, RunInfo{}).find(R"("reason": "operator stop")"), std::string::npos);
  const auto lines = lines_of(events_jsonl(r.exec));
  ASSERT_FALSE(lines.empty());
  EXPECT_EQ(lines.back(), R"({"kind":"safe_phase","t":0.15,"phase":null,"reason":"operator stop","fault":null})");
}

TEST(RunOutputs, WriteTextFileNamesAFileItCannotCreate) {
  try {
    write_text_file("/nonexistent_dir/summary.json", "{}");
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent_dir/summary.json: cannot create: No such file or directory");
  }
}

TEST(RunOutputs, WriteTextFileReplacesWholeAndLeavesNoTemporary) {
  const std::string dir = work_dir("atomic");
  const std::string path = dir + "/summary.json";
  write_text_file(path, "first\n");
  write_text_file(path, "second, longer\n");
  EXPECT_EQ(read_file(path), "second, longer\n");
  EXPECT_EQ(fs::status(path).permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read | fs::perms::others_read);
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  EXPECT_EQ(names, std::vector<std::string>{"summary.json"});
}

TEST(RunOutputs, AFailedWriteNamesTheFileAndLeavesWhatWasThere) {
  // the target is a folder (with a file in it): the rename fails, the folder stays as it
  // was and the temporary is gone
  const std::string dir = work_dir("atomic_fail");
  fs::create_directories(dir + "/summary.json");
  { std::ofstream(dir + "/summary.json/keep.txt") << "kept\n"; }
  try {
    write_text_file(dir + "/summary.json", "{}\n");
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), dir + "/summary.json: cannot replace: Is a directory");
  }
  EXPECT_EQ(read_file(dir + "/summary.json/keep.txt"), "kept\n");
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  EXPECT_EQ(names, std::vector<std::string>{"summary.json"});
}

TEST(RunOutputs, ClearRunFolderRemovesOnlyTheRunsOwnFiles) {
  const std::string dir = work_dir("clear");
  for (const char* f : {"summary.json", "events.jsonl", "signals.csv", "session.jsonl", "confidence.png",
                        "summary.json.tmp-a1B2c3", "run.log", "notes.txt", "session.jsonl.bak",
                        "signals.csv.tmp-toolong"})
    std::ofstream(dir + "/" + f) << "x";
  fs::create_directories(dir + "/confidence.png.d");
  fs::create_directories(dir + "/transition.png");  // a folder of that name is not ours
  const std::vector<std::string> removed = clear_run_folder(dir, {"summary.json", "events.jsonl", "signals.csv"});
  EXPECT_EQ(removed, (std::vector<std::string>{"confidence.png", "session.jsonl", "summary.json.tmp-a1B2c3"}));
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(dir)) left.push_back(e.path().filename().string());
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{"confidence.png.d", "events.jsonl", "notes.txt", "run.log",
                                            "session.jsonl.bak", "signals.csv", "signals.csv.tmp-toolong",
                                            "summary.json", "transition.png"}));
  EXPECT_THROW(clear_run_folder(dir + "/nope", {}), std::runtime_error);
}

// --- non-finite state and commands ---------------------------------------------------------

bool all_finite(const HandCommand& c) {
  return c.tau_ff.allFinite() && c.q_des.allFinite() && c.qd_des.allFinite() && c.kp.allFinite() &&
         c.kd.allFinite();
}

// The right tip's force reading turns NaN at 0.12 s; the left one would still make the
// task succeed at about 0.5 s. The executive faults in the tick the NaN arrives, names
// its signals.csv column and time, and never reports success after.
TEST(NonFinite, ASensorReadingThatTurnsNanIsAFaultNamedByItsColumn) {
  ScriptedRun r;
  r.backend.set_force(1, [](double t) { return t >= 0.12 - 1e-9 ? std::nan("") : 0.0; });
  while (r.tick < 120) r.step();
  EXPECT_EQ(r.exec.status(), Executive::Status::kRunning);
  EXPECT_EQ(r.exec.non_finite_column(), nullptr);
  r.backend.advance(0.12);
  r.backend.read(r.frame);
  std::uint64_t allocations = 0;
  {
    CountAllocations count;
    r.backend.write(r.exec.tick(at(120), r.frame));
    allocations = count.count();
  }
  ++r.tick;
  if (AllocCounter::available()) {
    EXPECT_EQ(allocations, 0u) << "the fault tick allocates nothing";
  }
  EXPECT_EQ(r.exec.status(), Executive::Status::kSafe);
  ASSERT_NE(r.exec.non_finite_column(), nullptr);
  EXPECT_STREQ(r.exec.non_finite_column(), "tip_force.right.z");
  EXPECT_EQ(r.exec.non_finite_t(), at(120));
  EXPECT_EQ(r.exec.fault(), "non-finite value: tip_force.right.z = nan at t = 0.120 s");
  EXPECT_TRUE(all_finite(r.backend.last_command()));
  // the data manager kept the last finite state
  EXPECT_TRUE(r.exec.data().sensors().tip_force.allFinite());
  // later ticks (a HIL session's safe hold) stay in the safe phase with finite commands
  while (r.tick < 700) r.step();
  EXPECT_EQ(r.exec.status(), Executive::Status::kSafe);
  EXPECT_TRUE(all_finite(r.backend.last_command()));
  EXPECT_EQ(run_outcome(r.exec, RunInfo{}), "aborted");
  const std::string s = summary_json(r.exec, RunInfo{});
  EXPECT_NE(s.find(R"("fault": "non-finite value: tip_force.right.z = nan at t = 0.120 s",
  "non_finite": {
    "column": "tip_force.right.z",
    "t": 0.12
  },)"),
            std::string::npos)
      << s;
  const auto lines = lines_of(events_jsonl(r.exec));
  ASSERT_FALSE(lines.empty());
  EXPECT_EQ(lines.back(), R"x({"kind":"safe_phase","t":0.12,"phase":null,"reason":"a non-finite value on the tick )x"
                          R"x(path (see fault)","fault":"non-finite value: tip_force.right.z = nan at t = 0.120 s"})x");
}

TEST(NonFinite, AnInfiniteJointPositionIsNamedByItsColumn) {
  ScriptedRun r;
  while (r.tick < 50) r.step();
  r.backend.advance(0.05);
  r.backend.read(r.frame);
  r.frame.q[2] = std::numeric_limits<double>::infinity();
  r.backend.write(r.exec.tick(at(50), r.frame));
  EXPECT_EQ(r.exec.status(), Executive::Status::kSafe);
  EXPECT_STREQ(r.exec.non_finite_column(), "q.right_j1");
  EXPECT_EQ(r.exec.fault(), "non-finite value: q.right_j1 = inf at t = 0.050 s");
  EXPECT_TRUE(all_finite(r.backend.last_command()));
}

// A control law (a test plugin around the built-in joint impedance) that commands a NaN
// joint target from 0.08 s on.
class NanTargetLaw final : public ControlLaw {
 public:
  NanTargetLaw(std::unique_ptr<ControlLaw> inner, int dof) : inner_(std::move(inner)), dof_(dof) {}
  int motion_size() const override { return inner_->motion_size(); }
  int force_size() const override { return inner_->force_size(); }
  void initial_setpoint(Setpoint& sp) const override { inner_->initial_setpoint(sp); }
  void measure(const DataManager& dm, Eigen::VectorXd& x, Eigen::VectorXd& xd) const override {
    inner_->measure(dm, x, xd);
  }
  void continue_from(const DataManager& dm, const HandCommand& last, Eigen::VectorXd& x) const override {
    inner_->continue_from(dm, last, x);
  }
  void compute(const DataManager& dm, const Setpoint& sp, HandCommand& cmd) override {
    inner_->compute(dm, sp, cmd);
    if (dm.t_s() >= 0.08 - 1e-9) cmd.q_des[dof_] = std::nan("");
  }

 private:
  std::unique_ptr<ControlLaw> inner_;
  int dof_;
};

TEST(NonFinite, ANanCommandIsAFaultAndTheHandIsRelaxed) {
  Registry registry = Registry::builtin();
  const Registry::LawType* impedance = registry.law("joint_impedance");
  ASSERT_NE(impedance, nullptr);
  const Registry::Factory<ControlLaw> inner = impedance->make;
  registry.add_law("nan_target", {[inner](YamlReader& params, const BuildContext& ctx) -> std::unique_ptr<ControlLaw> {
                                    return std::make_unique<NanTargetLaw>(inner(params, ctx), ctx.dofs.at(1));
                                  },
                                  "test: joint impedance, then a NaN target", impedance->manifest});
  TaskBuilder b;
  b.manager("Top", {chain("main", "Hold", {"Hold"})});
  PhaseSpec& hold = b.action("Hold", {"left"}, "{type: nan_target, kp: 2.0, kd: 0.05}");
  hold.timeout_s = 1.0;
  hold.exits = {exit_to("timeout", to_outcome("success"))};
  const TaskSpec spec = b.spec();
  const HandModel& hand = two_finger_hand();
  ScriptedHand backend(hand);
  backend.activate(nullptr);
  Executive exec(spec, hand, backend.layout(), registry);
  SensorFrame frame;
  frame.resize(backend.layout());
  for (int k = 0; k < 1200 && !exec.finished(); ++k) {
    backend.advance(k * 1e-3);
    backend.read(frame);
    backend.write(exec.tick(at(k), frame));
  }
  EXPECT_EQ(exec.status(), Executive::Status::kSafe);
  EXPECT_STREQ(exec.non_finite_column(), "cmd.q_des.left_j2");
  EXPECT_EQ(exec.non_finite_t(), at(80));
  EXPECT_EQ(exec.fault(), "non-finite value: cmd.q_des.left_j2 = nan at t = 0.080 s");
  // no safe phase: the hand is relaxed, and what goes to it is finite
  EXPECT_TRUE(all_finite(backend.last_command()));
  EXPECT_EQ(backend.last_command().kp.norm(), 0.0);
  EXPECT_EQ(backend.last_command().q_des[1], exec.data().sensors().q[1]) << "the target where the joint is";
}

// A runner's own state (the simulated object) reported non-finite.
TEST(NonFinite, ARunnerReportsItsOwnColumn) {
  ScriptedRun r;
  while (r.tick < 30) r.step();
  r.exec.fault_non_finite(at(29), "gt_object.object.z", -std::numeric_limits<double>::infinity());
  EXPECT_EQ(r.exec.status(), Executive::Status::kSafe);
  EXPECT_STREQ(r.exec.non_finite_column(), "gt_object.object.z");
  EXPECT_EQ(r.exec.fault(), "non-finite value: gt_object.object.z = -inf at t = 0.029 s");
  // the first one stays
  r.exec.fault_non_finite(at(30), "gt_object.object.x", std::nan(""));
  EXPECT_STREQ(r.exec.non_finite_column(), "gt_object.object.z");
  EXPECT_EQ(r.exec.non_finite_t(), at(29));
}

TEST(RunOutputs, AnInterruptedRunSaysSoUnlessTheTaskHadEnded) {
  ScriptedRun r;
  r.run(150);
  RunInfo info;
  info.interrupted = true;
  info.stopped_reason = "operator stop (SIGINT)";
  EXPECT_EQ(run_outcome(r.exec, info), "interrupted");
  const std::string s = summary_json(r.exec, info);
  EXPECT_NE(s.find(R"("outcome": "interrupted")"), std::string::npos) << s;
  EXPECT_NE(s.find(R"x("reason": "operator stop (SIGINT)")x"), std::string::npos) << s;
  r.run(1000);
  ASSERT_EQ(r.exec.status(), Executive::Status::kFinished);
  EXPECT_EQ(run_outcome(r.exec, info), "success");
}

// --- TaskSignals ------------------------------------------------------------------------

TEST(TaskSignals, StandardColumnsInTheirOrder) {
  ScriptedRun r;
  SignalLog log;
  TaskSignals signals(r.exec, log);
  std::string joined;
  for (const auto& n : log.column_names()) joined += (joined.empty() ? "" : " ") + n;
  EXPECT_EQ(joined,
            "t phase conf.contact conf.timeout conf.trajectory_done conf.startup_done conf.squeeze conf.success "
            "q.left_j1 q.left_j2 q.right_j1 q.right_j2 qd.left_j1 qd.left_j2 qd.right_j1 qd.right_j2 "
            "tau.left_j1 tau.left_j2 tau.right_j1 tau.right_j2 "
            "cmd.tau_ff.left_j1 cmd.tau_ff.left_j2 cmd.tau_ff.right_j1 cmd.tau_ff.right_j2 "
            "cmd.q_des.left_j1 cmd.q_des.left_j2 cmd.q_des.right_j1 cmd.q_des.right_j2 "
            "cmd.qd_des.left_j1 cmd.qd_des.left_j2 cmd.qd_des.right_j1 cmd.qd_des.right_j2 "
            "cmd.kp.left_j1 cmd.kp.left_j2 cmd.kp.right_j1 cmd.kp.right_j2 "
            "cmd.kd.left_j1 cmd.kd.left_j2 cmd.kd.right_j1 cmd.kd.right_j2 "
            "tip_force.left.x tip_force.left.y tip_force.left.z tip_force.right.x tip_force.right.y tip_force.right.z "
            "skin_peak.left skin_peak.right stress_rate.left stress_rate.right feature.fl");
  EXPECT_TRUE(log.is_index_column(1));
  EXPECT_EQ(log.index_names(1), (std::vector<std::string>{"Top", "Reach", "Grasp"}));
}

TEST(TaskSignals, ValuesOfATickAndNoAllocation) {
  ScriptedRun r;
  SignalLog log;
  TaskSignals signals(r.exec, log);
  const std::string path = work_dir("task_signals") + "/signals.csv";
  log.open(path);
  // after the executive's first tick, sampling and committing allocate nothing
  r.step(&signals, &log);
  std::uint64_t allocations = 0;
  for (int k = 1; k < 150; ++k) {
    r.backend.advance(r.tick * 1e-3);
    r.backend.read(r.frame);
    r.backend.write(r.exec.tick(at(r.tick), r.frame));
    CountAllocations count;
    signals.sample(at(r.tick));
    log.commit();
    allocations += count.count();
    ++r.tick;
  }
  if (AllocCounter::available()) {
    EXPECT_EQ(allocations, 0u);
  }
  // tick 149: in Reach, 1 N on the left tip: contact at 0.5
  EXPECT_DOUBLE_EQ(log.get(log.column("t")), 0.149);
  EXPECT_EQ(log.get(log.column("phase")), 1.0);  // Reach
  EXPECT_DOUBLE_EQ(log.get(log.column("conf.contact")), 0.5);
  EXPECT_DOUBLE_EQ(log.get(log.column("conf.timeout")), 0.0);  // Reach has no timeout
  EXPECT_DOUBLE_EQ(log.get(log.column("tip_force.left.z")), 1.0);
  EXPECT_DOUBLE_EQ(log.get(log.column("feature.fl")), 1.0);
  EXPECT_DOUBLE_EQ(log.get(log.column("cmd.kp.left_j1")), r.exec.command().kp[0]);
  while (r.tick < 201) r.step(&signals, &log);
  // tick 200: contact committed (Reach left, Grasp entered); the row keeps the commit's confidence
  EXPECT_EQ(log.get(log.column("phase")), 2.0);
  EXPECT_DOUBLE_EQ(log.get(log.column("conf.contact")), 1.0);
  r.step(&signals, &log);
  EXPECT_DOUBLE_EQ(log.get(log.column("conf.contact")), 0.0);  // Grasp does not monitor contact
  while (r.tick < 260) r.step(&signals, &log);
  // tick 259: in Grasp since 0.2 s; its timeout exit reads time in phase over 0.2 s
  EXPECT_EQ(log.get(log.column("phase")), 2.0);  // Grasp
  EXPECT_DOUBLE_EQ(log.get(log.column("conf.contact")), 0.0);  // no active phase monitors it
  log.close();
  const auto lines = lines_of(read_file(path));
  ASSERT_EQ(lines.size(), 261u);
  EXPECT_EQ(lines[150].substr(0, 16), "0.149,1,0.5,0,0,");
}

TEST(TaskSignals, ACommitsConfidenceComesFromItsPhaseNotFromTheRecorder) {
  // a recorder that keeps nothing: the commit tick's row still has the commit's confidence
  TaskSpec spec = ScriptedRun::make_spec();
  ScriptedHand backend(two_finger_hand());
  backend.activate(nullptr);
  backend.set_force(0, [](double t) { return t >= 0.2 ? 2.0 : 0.0; });
  ExecutiveOptions options;
  options.recorder_capacity = 0;
  Executive exec(spec, two_finger_hand(), backend.layout(), Registry::builtin(), options);
  SignalLog log;
  TaskSignals signals(exec, log);
  SensorFrame frame;
  frame.resize(backend.layout());
  for (int k = 0; k <= 200; ++k) {
    backend.advance(k * 1e-3);
    backend.read(frame);
    backend.write(exec.tick(at(k), frame));
    signals.sample(at(k));
    if (k == 199) {
      EXPECT_DOUBLE_EQ(log.get(log.column("conf.contact")), 0.0);
    }
  }
  ASSERT_TRUE(exec.recorder().records().empty());
  ASSERT_GT(exec.recorder().dropped(), 0u);
  // tick 200: Reach committed contact at 1 and left; Grasp does not monitor contact
  EXPECT_EQ(log.get(log.column("phase")), exec.task().find_phase("Grasp")->index());
  EXPECT_DOUBLE_EQ(log.get(log.column("conf.contact")), 1.0);
  // the next tick: the commitment was read once
  backend.advance(0.201);
  backend.read(frame);
  exec.tick(at(201), frame);
  signals.sample(at(201));
  EXPECT_DOUBLE_EQ(log.get(log.column("conf.contact")), 0.0);
}

// --- EventConfidences -------------------------------------------------------------------

TEST(EventConfidences, ActivePhasesExitsThenTheCommitOfTheTick) {
  ScriptedRun r;
  EventConfidences conf(r.exec.task());
  const EventIndex contact(0);
  ASSERT_EQ(r.exec.task().event_names()[0], "contact");
  const PhaseIndex reach = r.exec.task().find_phase("Reach")->index();
  const PhaseIndex grasp = r.exec.task().find_phase("Grasp")->index();
  EXPECT_EQ(conf.values(), std::vector<double>(r.exec.task().event_names().size(), 0.0));
  std::uint64_t allocations = 0;
  while (r.tick < 200) {
    r.step();
    CountAllocations count;
    conf.update();
    allocations += count.count();
    if (r.tick == 150) {
      EXPECT_DOUBLE_EQ(conf[contact], 0.5);  // 1 N: Reach's exit reads contact at 0.5
    }
    EXPECT_EQ(conf.new_commitment(reach), nullptr) << "tick " << r.tick - 1;
  }
  if (AllocCounter::available()) {
    EXPECT_EQ(allocations, 0u);
  }
  // tick 200: Reach commits contact at 1 and resets its exits; the tick shows the commit
  r.step();
  ASSERT_FALSE(r.exec.task().find_phase("Reach")->active());
  ASSERT_EQ(r.exec.task().find_phase("Reach")->exits()[0].confidence, 0.0);
  conf.update();
  EXPECT_DOUBLE_EQ(conf[contact], 1.0);
  const Phase::Commitment* k = conf.new_commitment(reach);
  ASSERT_NE(k, nullptr);
  EXPECT_EQ(k->event, contact);
  EXPECT_DOUBLE_EQ(k->confidence, 1.0);
  EXPECT_EQ(k->t, at(200));
  EXPECT_EQ(conf.new_commitment(grasp), nullptr);
  EXPECT_EQ(conf.new_commitment(PhaseIndex()), nullptr);
  // the next tick: the commitment is not new any more, and no active phase monitors contact
  r.step();
  conf.update();
  EXPECT_DOUBLE_EQ(conf[contact], 0.0);
  EXPECT_EQ(conf.new_commitment(reach), nullptr);
}

TEST(EventConfidences, CommitmentsBeforeConstructionAreNotNew) {
  ScriptedRun r;
  while (r.tick <= 200) r.step();  // Reach committed contact at tick 200
  EventConfidences conf(r.exec.task());
  conf.update();
  EXPECT_DOUBLE_EQ(conf[EventIndex(0)], 0.0);
  EXPECT_EQ(conf.new_commitment(r.exec.task().find_phase("Reach")->index()), nullptr);
}

TEST(TaskSignals, ParallelChainsGetAPhaseColumnEach) {
  TaskBuilder b;
  b.manager("Top", {chain("main", "Both", {"Both"})});
  b.manager("Both", {chain("l", "L1", {"L1", "L2"}), chain("r", "R1", {"R1"})});
  b.action("L1", {"left"}).timeout_s = 0.01;
  b.phase("L1").exits = {exit_to("timeout", to_phase("L2"))};
  b.action("L2", {"left"}).outcome = "success";
  b.action("R1", {"right"}).timeout_s = 1.0;
  b.phase("R1").exits = {exit_to("timeout", to_outcome("success"))};
  TaskSpec spec = b.spec();
  ScriptedHand backend(two_finger_hand());
  Executive exec(spec, two_finger_hand(), backend.layout());
  SignalLog log;
  TaskSignals signals(exec, log);
  ASSERT_EQ(log.column("phase.Both.l"), 2);
  ASSERT_EQ(log.column("phase.Both.r"), 3);
  SensorFrame frame;
  frame.resize(backend.layout());
  for (int k = 0; k < 20; ++k) {
    backend.advance(k * 1e-3);
    backend.read(frame);
    exec.tick(at(k), frame);
    signals.sample(at(k));
  }
  const auto index = [&](const std::string& name) { return exec.task().find_phase(name)->index(); };
  EXPECT_EQ(log.get(log.column("phase")), index("L2"));  // depth first: the first chain's phase
  EXPECT_EQ(log.get(log.column("phase.Both.l")), index("L2"));
  EXPECT_EQ(log.get(log.column("phase.Both.r")), index("R1"));
  EXPECT_DOUBLE_EQ(log.get(log.column("conf.timeout")), 0.0);  // R1's timeout (1 s) is a step: not reached
}

}  // namespace
}  // namespace dexphase::testing
