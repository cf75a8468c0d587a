// The transport-agnostic HIL pieces: handshake checks naming both sides, the watchdog,
// the absolute-deadline clock, timing statistics, the mailbox, the session log, and the
// controller session's ending on a link fault (against a scripted link).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <thread>

#include "dexphase/control/core/executive.hpp"
#include "dexphase/control/spec/scene_loader.hpp"
#include "dexphase/hil/controller_session.hpp"
#include "dexphase/hil/handshake.hpp"
#include "dexphase/hil/mailbox.hpp"
#include "dexphase/hil/rt_loop.hpp"
#include "dexphase/hil/session_log.hpp"
#include "dexphase/hil/timing.hpp"
#include "dexphase/hil/watchdog.hpp"
#include "support/alloc_counter.hpp"
#include "support/temp_root.hpp"

namespace dexphase::hil {
namespace {

using namespace std::chrono_literals;

// this test process's folder under the temporary directory, removed when it ends
std::string work_dir() {
  static const testing::TempRoot root("dexphase_hil_core");
  return root.path().string();
}

Hello hello(Role role, std::string name) {
  Hello h;
  h.role = role;
  h.name = std::move(name);
  h.hand_name = "two_finger";
  h.hand_model_hash = "aaaa";
  h.joint_names = {"a", "b"};
  h.control_rate_hz = 1000;
  h.layout.dof = 2;
  h.layout.fingers = 1;
  h.layout.skin_samples_per_tick = 4;
  return h;
}

TEST(Handshake, MatchingSidesPass) {
  EXPECT_EQ(handshake_mismatch(hello(Role::kController, "c"), hello(Role::kPlant, "p")), "");
}

TEST(Handshake, EachMismatchNamesBothSides) {
  const Hello c = hello(Role::kController, "ctl");
  struct Case {
    std::function<void(Hello&)> change;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {[](Hello& h) { h.hand_model_hash = "bbbb"; },
       "hand model hash differs: controller \"ctl\" has aaaa (two_finger), plant \"plt\" has bbbb (two_finger)"},
      {[](Hello& h) { h.joint_names = {"a", "c"}; },
       "joint names differs: controller \"ctl\" has [a, b], plant \"plt\" has [a, c]"},
      {[](Hello& h) { h.control_rate_hz = 500; },
       "control rate differs: controller \"ctl\" has 1000 Hz, plant \"plt\" has 500 Hz"},
      {[](Hello& h) { h.protocol_version = kProtocolVersion + 1; },
       "protocol version differs: controller \"ctl\" has " + std::to_string(kProtocolVersion) + ", plant \"plt\" has " +
           std::to_string(kProtocolVersion + 1)},
      {[](Hello& h) { h.layout.skin_samples_per_tick = 2; },
       "sensor layout differs: controller \"ctl\" has 2 joints, 1 fingers, 4 skin samples per tick, plant \"plt\" has "
       "2 joints, 1 fingers, 2 skin samples per tick"},
  };
  for (const Case& k : cases) {
    Hello p = hello(Role::kPlant, "plt");
    k.change(p);
    EXPECT_EQ(handshake_mismatch(c, p), k.expected);
  }
  Hello p = hello(Role::kPlant, "plt");
  p.hand_model_hash = "x";
  p.control_rate_hz = 2;
  std::istringstream lines(handshake_mismatch(c, p));
  std::string line;
  int n = 0;
  while (std::getline(lines, line)) ++n;
  EXPECT_EQ(n, 2) << "one line per difference";
}

TEST(Watchdog, ExpiresOnlyAfterTheTimeout) {
  Watchdog w(50ms);
  EXPECT_FALSE(w.expired(1s)) << "never armed";
  w.arm(1s);
  EXPECT_FALSE(w.expired(1s + 50ms));
  EXPECT_TRUE(w.expired(1s + 51ms));
  w.feed(2s);
  EXPECT_FALSE(w.expired(2s + 10ms));
  EXPECT_EQ(w.age(2s + 10ms), 10ms);
}

TEST(PeriodicClock, KeepsAbsoluteDeadlinesAndSkipsWhenFarBehind) {
  PeriodicClock c(2ms);
  const auto t0 = monotonic_now() + 1ms;
  c.start(t0);
  EXPECT_EQ(c.wait(), t0);
  EXPECT_GE(c.woke(), t0);
  std::this_thread::sleep_for(5ms);  // a cycle more than a period late: skipped, back on the grid
  const auto d = c.wait();
  EXPECT_EQ((d - t0) % 2ms, 0ns);
  EXPECT_GE(c.woke(), d);
  EXPECT_GE(c.skipped(), 1u);
  const auto d2 = c.wait();
  EXPECT_GT(d2, d);
  EXPECT_EQ((d2 - d) % 2ms, 0ns);
}

TEST(TimingStats, PercentilesMissesAndNoAllocation) {
  TimingStats s(1ms, 1000);
  testing::CountAllocations count;
  for (int i = 0; i < 100; ++i) {
    CycleTiming c;
    c.deadline = std::chrono::milliseconds(i);
    c.woke = c.deadline + std::chrono::microseconds(i < 99 ? 10 : 500);
    c.done = c.woke + std::chrono::microseconds(i == 50 ? 2000 : 100);  // one overrun
    c.round_trip = std::chrono::microseconds(20 + i % 2);
    s.record(c);
  }
  s.add_skipped(1);
  EXPECT_EQ(count.count(), 0u);
  const TimingSummary t = s.summary();
  EXPECT_EQ(t.cycles, 100u);
  EXPECT_EQ(t.missed, 2u);  // the overrun and the skipped deadline
  EXPECT_NEAR(t.on_time_share, 99.0 / 101.0, 1e-12);
  EXPECT_NEAR(t.wake_latency.p50, 10.0, 1e-3);
  EXPECT_NEAR(t.wake_latency.max, 500.0, 1e-3);
  EXPECT_NEAR(t.compute.max, 2000.0, 1e-3);
  EXPECT_NEAR(t.round_trip.p50, 20.5, 0.6);
  EXPECT_NE(t.table().find("on time"), std::string::npos);
}

// A loop without deadlines (lockstep): a cycle whose work took longer than a period is no
// missed deadline; its compute time is still measured.
TEST(TimingStats, WithoutDeadlinesNoCycleIsMissed) {
  TimingStats s(1ms, 100);
  s.without_deadlines();
  CycleTiming c;
  c.deadline = c.woke = std::chrono::milliseconds(3);
  c.done = c.woke + std::chrono::microseconds(2500);
  s.record(c);
  const TimingSummary t = s.summary();
  EXPECT_EQ(t.cycles, 1u);
  EXPECT_EQ(t.missed, 0u);
  EXPECT_NEAR(t.compute.max, 2500.0, 1e-3);
}

TEST(Mailbox, NewestValueWinsAcrossThreads) {
  Mailbox<std::uint64_t> m;
  m.init(0);
  EXPECT_FALSE(m.fetch());
  std::atomic<bool> done{false};
  std::thread producer([&] {
    for (std::uint64_t i = 1; i <= 200000; ++i) {
      m.back() = i;
      m.publish();
    }
    done = true;
  });
  std::uint64_t last = 0;
  bool monotonic = true;
  for (;;) {
    const bool finished = done.load();
    if (m.fetch()) {
      monotonic &= m.front() > last;
      last = m.front();
    } else if (finished) {
      break;
    }
  }
  producer.join();
  EXPECT_TRUE(monotonic);
  EXPECT_EQ(last, 200000u);
}

TEST(SessionLog, RealtimePushesBecomeJsonLinesAndAKilledWriterLosesAtMostAFlush) {
  const std::string path = work_dir() + "/hil_core_session.jsonl";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    SessionLog log;
    log.open(path);
    log.note("hello", 0ns, "a \"quoted\" note");
    log.session(1ms, "active", "handshake matched");
    control::Record r;
    r.kind = control::RecordKind::kCommit;
    r.t = 2ms;
    r.event = control::EventIndex(1);
    r.confidence = 1.0;
    log.record(r);
    log.watchdog(3ms, "watchdog: stale", 0.051);
    // the writer flushes the four lines by itself, within its flush period; how soon
    // depends on the machine's load (ctest's timeout bounds the wait)
    for (;;) {
      std::ifstream f(path);
      int n = 0;
      for (std::string l; std::getline(f, l);) ++n;
      if (n >= 4) break;
      std::this_thread::sleep_for(10ms);
    }
    log.session(4ms, "late", nullptr);  // may be lost: the process dies now
    _exit(0);                            // no close(): as if killed
  }
  int status = 0;
  waitpid(pid, &status, 0);
  std::ifstream f(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(f, l);) lines.push_back(l);
  ASSERT_GE(lines.size(), 4u);
  EXPECT_EQ(lines[0].rfind("{\"kind\":\"hello\"", 0), 0u);
  EXPECT_NE(lines[0].find("a \\\"quoted\\\" note"), std::string::npos);
  EXPECT_NE(lines[1].find("\"state\":\"active\""), std::string::npos);
  EXPECT_NE(lines[2].find("\"kind\":\"commit\""), std::string::npos);
  EXPECT_NE(lines[3].find("\"kind\":\"watchdog\""), std::string::npos);
  EXPECT_NE(lines[3].find("\"age_s\":0.051"), std::string::npos);
  for (const std::string& l : lines) EXPECT_EQ(l.back(), '}');

  // close() ends with the end line
  {
    SessionLog log;
    log.open(path);
    EXPECT_TRUE(log.is_open());
    log.session(0ns, "active", nullptr);
    testing::CountAllocations count;
    for (int i = 0; i < 100; ++i) log.watchdog(1ms, "x", 0.0);
    EXPECT_EQ(count.count(), 0u) << "push allocates nothing";
    log.close("done", "\"end\":\"task_ended\"");
  }
  std::ifstream g(path);
  std::string last;
  int n = 0;
  for (std::string l; std::getline(g, l); ++n) last = l;
  EXPECT_EQ(n, 102);
  EXPECT_NE(last.find("\"kind\":\"end\""), std::string::npos);
  EXPECT_NE(last.find("\"end\":\"task_ended\""), std::string::npos);
}

// A link that answers the handshake, streams fresh frames, and reports a fault with a reason
// of its own (as CanHand does on interface down or bus-off) from cycle `fault_at` on.
class ScriptedLink : public ControllerLink {
 public:
  ScriptedLink(Hello peer, int fault_at) : peer_(std::move(peer)), fault_at_(fault_at) {}
  control::SensorLayout layout() const override { return peer_.layout; }
  bool activate(std::string*) override { return active_ = true; }
  void deactivate() override { active_ = false; }
  control::HandState state() const override {
    if (!active_) return control::HandState::kInactive;
    return reads_ >= fault_at_ ? control::HandState::kFault : control::HandState::kActive;
  }
  std::string fault_reason() const override { return reads_ >= fault_at_ ? "bus-off on CAN interface test0" : ""; }
  bool read(control::SensorFrame& out) override {
    ++reads_;
    out.sequence = static_cast<std::uint64_t>(reads_);
    return true;
  }
  bool write(const control::HandCommand&) override { return active_; }
  void offer_hello(const Hello&) override {}
  // one hand side: its Hello once
  std::optional<Hello> wait_peer_hello(std::chrono::nanoseconds) override {
    if (hello_given_) return std::nullopt;
    hello_given_ = true;
    return peer_;
  }
  void refuse(const std::string&) override {}
  bool peer_alive() const override { return true; }
  std::uint64_t echoed_command_sequence() const override { return 0; }

 private:
  Hello peer_;
  int fault_at_;
  int reads_ = 0;
  bool active_ = false;
  bool hello_given_ = false;
};

TEST(ControllerSession, ALinkFaultWithAReasonIsTheSafePhasesReason) {
  const control::LoadedScene scene = control::load_scene_file(DEXPHASE_SCENES_DIR "/grasp_cube.yaml");
  ASSERT_TRUE(scene.ok());
  control::SensorLayout layout;
  layout.dof = scene.hand->dof();
  layout.fingers = static_cast<int>(scene.hand->fingers().size());
  layout.skin_samples_per_tick = 4;
  control::Executive exec(scene.spec.task, *scene.hand, layout, control::Registry::builtin(), control::ExecutiveOptions{});
  const double rate = scene.spec.task.control_rate_hz;
  const Hello mine = make_hello(Role::kController, "controller (test)", *scene.hand, layout, rate);
  Hello peer = make_hello(Role::kPlant, "hand (test)", *scene.hand, layout, rate);
  ScriptedLink link(peer, 50);
  ControllerOptions o;
  o.duration_s = 2.0;
  o.state_timeout = 1s;  // the fault, not staleness, must end it
  o.safe_hold_s = 0.05;
  const std::string path = work_dir() + "/fault_session.jsonl";
  SessionLog log;
  log.open(path);
  ControllerSession session(link, exec, mine, o, &log);
  const ControllerResult r = session.run(nullptr);
  log.close(r.reason, "");
  EXPECT_EQ(r.end, SessionEnd::kHandFault);
  EXPECT_STREQ(to_string(r.end), "hand_fault");
  EXPECT_EQ(r.reason, "bus-off on CAN interface test0");
  ASSERT_EQ(exec.status(), control::Executive::Status::kSafe);
  ASSERT_NE(exec.safe_reason(), nullptr);
  EXPECT_STREQ(exec.safe_reason(), "bus-off on CAN interface test0");
  // the fault at cycle 50 plus the safe hold's ticks, not the duration (counted in ticks:
  // a loaded machine skips deadlines, which stretches session_s, never the tick count)
  EXPECT_EQ(r.ticks, 50u + static_cast<std::uint64_t>(std::llround(o.safe_hold_s * rate)));
  std::ifstream in(path);
  bool fault_line = false, watchdog_line = false;
  for (std::string l; std::getline(in, l);) {
    if (l.find("\"state\":\"fault\"") != std::string::npos && l.find("bus-off") != std::string::npos) fault_line = true;
    if (l.find("\"kind\":\"watchdog\"") != std::string::npos) watchdog_line = true;
  }
  EXPECT_TRUE(fault_line) << "a session line {state: fault, reason} in " << path;
  EXPECT_FALSE(watchdog_line) << "a fault is not a watchdog";
}

// A hand in lockstep: each command written is answered by one new frame echoing it (the
// session's first frame echoes none). `drop_answer_of` > 0: that command is never answered
// (a lost sample); `free_running`: before each answer one more frame echoing the previous
// command arrives, as from a plant stepping on its own clock.
class LockstepLink : public ControllerLink {
 public:
  LockstepLink(Hello peer, std::uint64_t drop_answer_of, bool free_running)
      : peer_(std::move(peer)), drop_(drop_answer_of), free_running_(free_running) {}
  control::SensorLayout layout() const override { return peer_.layout; }
  bool activate(std::string*) override { return active_ = true; }
  void deactivate() override { active_ = false; }
  control::HandState state() const override {
    return active_ ? control::HandState::kActive : control::HandState::kInactive;
  }
  bool read(control::SensorFrame& out) override {
    if (pending_ == 0) return false;
    if (free_running_ && pending_ == 2) {
      echo_ = written_ > 0 ? written_ - 1 : 0;  // the extra frame: the previous command's
    } else {
      echo_ = written_;
    }
    --pending_;
    out.sequence = ++frames_;
    return true;
  }
  bool write(const control::HandCommand& cmd) override {
    if (!active_) return false;
    written_ = cmd.sequence;
    if (cmd.sequence != drop_) pending_ = free_running_ ? 2 : 1;
    return true;
  }
  void offer_hello(const Hello&) override {}
  std::optional<Hello> wait_peer_hello(std::chrono::nanoseconds) override {
    if (hello_given_) return std::nullopt;
    hello_given_ = true;
    return peer_;
  }
  void refuse(const std::string&) override {}
  bool peer_alive() const override { return true; }
  std::uint64_t echoed_command_sequence() const override { return echo_; }

 private:
  Hello peer_;
  std::uint64_t drop_;
  bool free_running_;
  bool active_ = false;
  bool hello_given_ = false;
  int pending_ = 1;  // the session's first frame
  std::uint64_t written_ = 0, echo_ = 0, frames_ = 0;
};

struct LockstepRun {
  ControllerResult result;
  std::vector<std::chrono::nanoseconds> t;  // the executive's t of every tick
  double rate = 0.0;
  double hold_s = 0.05;
};

LockstepRun run_lockstep(std::uint64_t drop_answer_of, bool free_running) {
  const control::LoadedScene scene = control::load_scene_file(DEXPHASE_SCENES_DIR "/grasp_cube.yaml");
  EXPECT_TRUE(scene.ok());
  control::SensorLayout layout;
  layout.dof = scene.hand->dof();
  layout.fingers = static_cast<int>(scene.hand->fingers().size());
  layout.skin_samples_per_tick = 4;
  control::Executive exec(scene.spec.task, *scene.hand, layout, control::Registry::builtin(), control::ExecutiveOptions{});
  LockstepRun run;
  run.rate = scene.spec.task.control_rate_hz;
  const Hello mine = make_hello(Role::kController, "controller (test)", *scene.hand, layout, run.rate);
  LockstepLink link(make_hello(Role::kPlant, "hand (test)", *scene.hand, layout, run.rate), drop_answer_of,
                    free_running);
  ControllerOptions o;
  o.duration_s = 0.3;
  o.state_timeout = 1ms;  // not lockstep's watchdog: a loaded machine must not end the session
  o.safe_hold_s = run.hold_s;
  o.lockstep = true;
  o.lockstep_timeout = 200ms;
  ControllerSession session(link, exec, mine, o, nullptr);
  run.t.reserve(1000);
  session.on_tick([&](std::chrono::nanoseconds t, const TimingStats&) {
    if (run.t.size() < run.t.capacity()) run.t.push_back(t);
  });
  run.result = session.run(nullptr);
  return run;
}

// Lockstep: tick k at exactly k periods, each on the frame answering the previous command,
// whatever the wall clock did; the duration in ticks; no stale cycle.
TEST(ControllerSession, LockstepTicksOnTheAnswerOfEachCommand) {
  const LockstepRun r = run_lockstep(0, false);
  EXPECT_EQ(r.result.end, SessionEnd::kDuration) << r.result.reason;
  EXPECT_TRUE(r.result.lockstep);
  ASSERT_EQ(r.result.ticks, 300u);
  ASSERT_EQ(r.t.size(), 300u);
  const auto period = std::chrono::nanoseconds(std::llround(1e9 / r.rate));
  for (std::size_t k = 0; k < r.t.size(); ++k) ASSERT_EQ(r.t[k], period * static_cast<std::int64_t>(k)) << k;
  EXPECT_EQ(r.result.stale_cycles, 0u);
  EXPECT_EQ(r.result.lockstep_unanswered, 0u);
  EXPECT_EQ(r.result.timing.skipped, 0u);
}

// A frame that does not answer the command waited for (a plant on its own clock) is counted
// and waited past: the executive still ticks on the answers only.
TEST(ControllerSession, LockstepWaitsPastFramesThatAnswerAnOlderCommand) {
  const LockstepRun r = run_lockstep(0, true);
  EXPECT_EQ(r.result.end, SessionEnd::kDuration) << r.result.reason;
  ASSERT_EQ(r.result.ticks, 300u);
  EXPECT_EQ(r.result.stale_cycles, 0u);
  // one extra frame before the answer of every command (ticks 1..299)
  EXPECT_EQ(r.result.lockstep_unanswered, 299u);
}

// A lost answer does not hang the session: after the lockstep timeout the state watchdog's
// ending, with a reason naming the command, then the safe phase held on the wall clock.
TEST(ControllerSession, LockstepLostAnswerEndsAfterTheLockstepTimeout) {
  const LockstepRun r = run_lockstep(100, false);
  EXPECT_EQ(r.result.end, SessionEnd::kStateStale);
  EXPECT_EQ(r.result.reason,
            "lockstep: no sensor frame answering command 100 within the lockstep timeout (0.200 s): a lost sample or "
            "a stalled hand");
  // ticks 0..99 answered, tick 100 timed out, then the safe hold
  EXPECT_EQ(r.result.ticks, 101u + static_cast<std::uint64_t>(std::llround(r.hold_s * r.rate)));
  EXPECT_GE(r.result.safe_phase_latency_s, 0.2);
}

TEST(Realtime, NotPermittedIsAWarningNotAFailure) {
  RtOptions o;
  EXPECT_EQ(apply_realtime(o), "") << "nothing asked";
  // in a child, so this process keeps its scheduler: either permitted (no warning) or a
  // warning that says what and why
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    RtOptions rt;
    rt.realtime = true;
    rt.priority = 10;
    const std::string w = apply_realtime(rt);
    if (write(fds[1], w.data(), w.size()) < 0) _exit(2);
    _exit(0);
  }
  close(fds[1]);
  std::string w;
  char buf[512];
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;) w.append(buf, static_cast<std::size_t>(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  if (w.empty()) {
    std::printf("SCHED_FIFO and mlockall permitted here: no warning\n");
    return;
  }
  EXPECT_TRUE(w.find("SCHED_FIFO") != std::string::npos || w.find("mlockall") != std::string::npos) << w;
  EXPECT_NE(w.find("deadlines may be missed"), std::string::npos) << w;
}

}  // namespace
}  // namespace dexphase::hil
