// CAN integration tests on the real kernel CAN stack: run inside user-mode Linux by the
// can_uml_boot test (tests/bridge/can/uml/), with vcan0 (CAN FD, mtu 72) and vcan1 (classic, mtu 16).
// Each test forks a plant process (the Bullet world behind CanPlantLink and
// hil::PlantSession) and runs the task through CanHand and hil::ControllerSession.
// Outside user-mode Linux (no DEXPHASE_CAN_FD_IFACE) every test skips with the reason.
#include <fcntl.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <sstream>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "dexphase/bridge/can/can_hand.hpp"
#include "dexphase/bridge/can/can_plant_link.hpp"
#include "dexphase/bridge/can/dbc.hpp"
#include "dexphase/control/core/executive.hpp"
#include "dexphase/control/spec/scene_loader.hpp"
#include "dexphase/hil/controller_session.hpp"
#include "dexphase/hil/plant_session.hpp"
#include "dexphase/sim/sim_hand.hpp"
#include "dexphase/sim/simulation.hpp"
#include "support/alloc_counter.hpp"

namespace {

using namespace dexphase;
using namespace dexphase::bridge::can;
using namespace std::chrono_literals;

const char* env(const char* name) {
  const char* v = std::getenv(name);
  return v && *v ? v : nullptr;
}

#define REQUIRE_UML()                                                                                      \
  if (!env("DEXPHASE_CAN_FD_IFACE")) {                                                                     \
    GTEST_SKIP() << "needs the vcan interfaces inside user-mode Linux; ctest runs this binary there "      \
                    "through the can_uml_boot test (tests/bridge/can/uml/)";                                          \
  }

// User-mode Linux runs every guest process on one virtual CPU and switches between them
// slowly (hundreds of microseconds, tens of milliseconds when the host is loaded): the
// sessions run the task at 100 Hz (the simulation it is compared with too), with
// watchdog timeouts that tolerate such stalls, and the test plant steps its world once per
// command received (the controller's clock paces the world, as in a simulation run).
constexpr double kTestRateHz = 100.0;
constexpr auto kStateTimeout = 500ms;
// the in-process identical-chains session with its candump log: grasp_cube.yaml at 200 Hz
// (candump writing every frame to the host's file system is a third busy process on the
// guest's one CPU: acquire_lift_replace at 500 Hz then misses most deadlines and its grasp
// slips); acquire_lift_replace.yaml runs at 400 Hz through the command line (CanCli)
constexpr double kIdenticalRateHz = 200.0;

std::string fd_iface() { return env("DEXPHASE_CAN_FD_IFACE") ? env("DEXPHASE_CAN_FD_IFACE") : "vcan0"; }
std::string classic_iface() { return env("DEXPHASE_CAN_CLASSIC_IFACE") ? env("DEXPHASE_CAN_CLASSIC_IFACE") : "vcan1"; }

// The in-process identical-chains task: grasp_cube.yaml, or the scene named by DEXPHASE_CAN_TASK.
std::string task_file() {
  if (const char* t = env("DEXPHASE_CAN_TASK")) return t;
  return std::string(DEXPHASE_SCENES_DIR) + "/grasp_cube.yaml";
}

// The physics rate of a session at `rate_hz`: the scene's own where the rate divides it,
// else 4 kHz (acquire_lift_replace.yaml runs its physics at 1 kHz, and the sessions at
// 400 Hz, the classic bus's budget rate, were measured against 4 kHz physics).
constexpr double kFallbackPhysicsHz = 4000.0;
bool divides(double rate_hz, double physics_hz) {
  const double k = physics_hz / rate_hz;
  return k >= 1.0 && std::abs(k - std::round(k)) <= 1e-9 * k;
}
double physics_rate_for(double scene_physics_hz, double rate_hz) {
  if (divides(rate_hz, scene_physics_hz)) return scene_physics_hz;
  if (!divides(rate_hz, kFallbackPhysicsHz))
    throw std::runtime_error("a session at " + std::to_string(rate_hz) + " Hz divides neither the scene's physics rate nor 4 kHz");
  return kFallbackPhysicsHz;
}

control::LoadedScene load(const std::string& file, double rate_hz = kTestRateHz) {
  control::LoadedScene s = control::load_scene_file(file);
  if (!s.hand) throw std::runtime_error("no hand in " + file);
  if (rate_hz > 0.0) {
    s.spec.task.control_rate_hz = rate_hz;
    s.spec.physics.rate_hz = physics_rate_for(s.spec.physics.rate_hz, rate_hz);
  }
  return s;
}

// `--set physics.rate_hz=...` for a command line at `rate_hz` where the scene's own
// physics rate does not divide by it (as load() does in process)
std::vector<std::string> physics_args(const std::string& scene, double rate_hz) {
  const double scene_hz = control::load_scene_file(scene).spec.physics.rate_hz;
  const double hz = physics_rate_for(scene_hz, rate_hz);
  if (hz == scene_hz) return {};
  return {"--set", "physics.rate_hz=" + std::to_string(static_cast<long>(hz))};
}

// The hand's key of the authenticated sessions (both sides), and its file for the CLI cases.
constexpr const char* kTestKeyHex = "8f1c2a9d4b7e60135a2c9e8d7f4b1a06";
CanKey test_key() { return parse_key_text(kTestKeyHex, "test key"); }
std::string test_key_file() {
  const std::string path = "/tmp/dexphase_can_test.key";
  std::ofstream(path) << "# dexphase CAN key of the tests\n" << kTestKeyHex << "\n";
  ::chmod(path.c_str(), 0600);
  return path;
}

struct PlantTweaks {
  std::uint64_t silence_node_after = 0;  // > 0: node 1 falls silent after this many steps
  double max_duration_s = 30.0;
  bool key = false;  // both sides authenticate with test_key()
};

// What the plant process saw, written by it at its end (the forked plant's counters)
const char* kPlantResultFile = "/tmp/can_plant_result.txt";
struct PlantCounts {
  std::map<std::string, std::uint64_t> v;
  std::uint64_t operator[](const std::string& k) const { return v.count(k) ? v.at(k) : ~0ull; }
};
PlantCounts read_plant_counts() {
  PlantCounts c;
  std::ifstream in(kPlantResultFile);
  std::string k;
  std::uint64_t x = 0;
  while (in >> k >> x) c.v[k] = x;
  return c;
}

// The plant process: the Bullet world served over CAN. Exits 0 when its session ended.
pid_t start_plant(const control::LoadedScene& scene, const std::string& iface, bool fd, PlantTweaks tweaks = {}) {
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  int code = 0;
  try {
    sim::World world(scene.spec, *scene.hand);
    sim::SimHand hand(world);
    CanOptions o;
    o.socket.iface = iface;
    o.socket.fd = fd;
    o.liveliness_timeout = 2 * kStateTimeout;
    if (tweaks.key) o.key = test_key();
    CanPlantLink link(*scene.hand, world.layout(), o);
    const double rate = scene.spec.task.control_rate_hz;
    hil::Hello mine = hil::make_hello(hil::Role::kPlant, "plant (test)", *scene.hand, world.layout(), rate);
    hil::PlantOptions po;
    po.rate_hz = rate;
    po.once = true;
    po.pause_until_first_command = true;
    po.max_duration_s = tweaks.max_duration_s;
    po.fallback = hil::Fallback::kRelax;
    po.fallback_hold_s = 0.2;
    po.command_timeout = kStateTimeout;
    std::uint64_t steps = 0;
    std::uint64_t stepped = 0;
    hil::PlantSession session(link, hand, mine, po, nullptr, [&] {
      // one world step per controller tick: per command sequence number since the last
      // step, catching up the commands a late cycle missed, as `dexphase plant --lockstep`
      // (while the hand falls back on its own after a watchdog, one per cycle)
      const std::uint64_t seq = hand.command().sequence;
      std::uint64_t n = 1;
      if (hand.state() == control::HandState::kActive) {
        if (seq == stepped) return;
        if (stepped != 0 && seq > stepped) n = std::min<std::uint64_t>(seq - stepped, 8);
      }
      stepped = seq;
      for (std::uint64_t i = 0; i < n; ++i) world.step(hand.command());
      if (tweaks.silence_node_after && ++steps == tweaks.silence_node_after) link.silence_node(1);
    });
    const hil::PlantResult pr = session.run(nullptr);
    std::fprintf(stderr, "plant: %s (%s), %llu cycles; %s\n%s\n", hil::to_string(pr.end), pr.reason.c_str(),
                 static_cast<unsigned long long>(pr.cycles), link.stats().describe().c_str(), pr.timing.table().c_str());
    const CanStats& st = link.stats();
    std::ofstream(kPlantResultFile) << "auth_ok " << st.auth.ok << "\nbad_mac " << st.auth.bad_mac << "\nreplay "
                                    << st.auth.replay << "\nmissing " << st.auth.missing << "\nframes_late "
                                    << st.frames_late << "\nrejects " << st.rejects << "\napplied "
                                    << pr.commands.applied() << "\ncommands_refused " << pr.commands.refused()
                                    << "\nwrong_sender " << pr.commands.refused(control::CommandRefusal::kWrongSender)
                                    << "\nsessions " << pr.sessions << "\n";
  } catch (const std::exception& e) {
    std::fprintf(stderr, "plant: %s\n", e.what());
    code = 3;
  }
  ::_exit(code);
}

// A child's exit status, waiting up to `timeout_s` (then killed: -1).
int wait_child(pid_t pid, double timeout_s) {
  for (int i = 0; i < static_cast<int>(timeout_s * 100); ++i) {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
    std::this_thread::sleep_for(10ms);
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  return -1;
}

// A ControllerLink that records every frame the controller read (the session's signals).
class RecordingLink : public hil::ControllerLink {
 public:
  explicit RecordingLink(CanHand& hand) : hand_(hand) { frames_.reserve(20000); }
  control::SensorLayout layout() const override { return hand_.layout(); }
  bool activate(std::string* why) override { return hand_.activate(why); }
  void deactivate() override { hand_.deactivate(); }
  std::string fault_reason() const override { return hand_.fault_reason(); }
  control::HandState state() const override { return hand_.state(); }
  bool read(control::SensorFrame& out) override {
    const bool fresh = hand_.read(out);
    if (fresh && frames_.size() < frames_.capacity()) frames_.push_back(out);
    return fresh;
  }
  bool write(const control::HandCommand& cmd) override { return hand_.write(cmd); }
  void offer_hello(const hil::Hello& mine) override { hand_.offer_hello(mine); }
  std::optional<hil::Hello> wait_peer_hello(std::chrono::nanoseconds timeout) override { return hand_.wait_peer_hello(timeout); }
  void refuse(const std::string& reason) override { hand_.refuse(reason); }
  bool peer_alive() const override { return hand_.peer_alive(); }
  std::uint64_t echoed_command_sequence() const override { return hand_.echoed_command_sequence(); }
  std::chrono::nanoseconds received_at() const override { return hand_.received_at(); }
  std::int64_t hand_commands_refused() const override { return hand_.hand_commands_refused(); }
  const std::vector<control::SensorFrame>& frames() const { return frames_; }

 private:
  CanHand& hand_;
  std::vector<control::SensorFrame> frames_;
};

// The controller's session time (s), published by the tick hook; -1 before the loop.
std::atomic<double> g_session_t{-1.0};
// The session id of the running session (what a forged frame names)
std::atomic<std::uint64_t> g_session_id{0};

// Wait until the session has run `t_s` seconds (at most 30 s of wall time).
void wait_session_time(double t_s) {
  for (int i = 0; i < 3000 && g_session_t.load() < t_s; ++i) std::this_thread::sleep_for(10ms);
}

struct SessionRun {
  hil::ControllerResult result;
  std::unique_ptr<control::Executive> exec;
  std::unique_ptr<CanHand> hand;
  std::vector<control::SensorFrame> frames;
  std::vector<std::pair<double, double>> hand_time;  // per tick: session time, the stamp of the newest frame (hand clock)
  // per tick: session time, and the periods the controller was late up to it (missed
  // deadlines, and deadlines skipped: a tick more than a period after the previous one)
  std::vector<std::pair<double, std::uint64_t>> late;
  double period_s = 0.0;
  int plant_exit = 0;
  // seconds the controller was late up to session time t (what a loaded guest moved commits by)
  double late_s(double t) const {
    std::uint64_t n = 0;
    for (const auto& [ts, k] : late) {
      if (ts > t + 1e-9) break;
      n = k;
    }
    return static_cast<double>(n) * period_s;
  }
};

// One session: plant process + controller here. `during` runs in a thread while the
// session goes (fault injection).
SessionRun run_session(const control::LoadedScene& scene, const std::string& iface, bool fd, PlantTweaks tweaks = {},
                std::function<void()> during = {}) {
  SessionRun r;
  const double rate = scene.spec.task.control_rate_hz;
  control::SensorLayout layout;
  {
    sim::World w(scene.spec, *scene.hand);
    layout = w.layout();
  }
  CanOptions o;
  o.socket.iface = iface;
  o.socket.fd = fd;
  o.liveliness_timeout = 2 * kStateTimeout;
  if (tweaks.key) o.key = test_key();
  r.hand = std::make_unique<CanHand>(*scene.hand, layout, rate, o);
  RecordingLink link(*r.hand);
  r.exec = std::make_unique<control::Executive>(scene.spec.task, *scene.hand, layout);
  hil::Hello mine = hil::make_hello(hil::Role::kController, "controller (test)", *scene.hand, layout, rate);
  mine.session_id = (static_cast<std::uint64_t>(::getpid()) << 32) ^ static_cast<std::uint64_t>(hil::monotonic_now().count());
  g_session_id = mine.session_id;
  ::unlink(kPlantResultFile);
  hil::ControllerOptions co;
  co.duration_s = scene.spec.duration_s;
  co.state_timeout = kStateTimeout;
  co.handshake_timeout = 10s;
  g_session_t = -1.0;
  const pid_t plant = start_plant(scene, iface, fd, tweaks);
  std::thread side;
  if (during) side = std::thread(during);
  hil::ControllerSession session(link, *r.exec, mine, co, nullptr);
  r.hand_time.reserve(static_cast<std::size_t>(co.duration_s * rate) + 16);
  r.late.reserve(static_cast<std::size_t>(co.duration_s * rate) + 16);
  r.period_s = 1.0 / rate;
  std::uint64_t skipped = 0;
  session.on_tick([&](std::chrono::nanoseconds t, const hil::TimingStats& timing) {
    const double ts = std::chrono::duration<double>(t).count();
    g_session_t = ts;
    if (!link.frames().empty() && r.hand_time.size() < r.hand_time.capacity())
      r.hand_time.emplace_back(ts, std::chrono::duration<double>(link.frames().back().stamp).count());
    if (!r.late.empty()) {
      const double gap = std::round((ts - r.late.back().first) * rate);
      if (gap > 1.0) skipped += static_cast<std::uint64_t>(gap) - 1;
    }
    if (r.late.size() < r.late.capacity()) r.late.emplace_back(ts, timing.missed() + skipped);
  });
  r.result = session.run(nullptr);
  g_session_t = 1e9;  // releases any waiting injector
  if (side.joinable()) side.join();
  r.plant_exit = wait_child(plant, 5);
  r.frames = link.frames();
  std::printf("session on %s: %s after %.3f s (%llu ticks, %llu stale); plant exit %d\n  %s\n%s\n", iface.c_str(),
              hil::to_string(r.result.end), r.result.session_s, static_cast<unsigned long long>(r.result.ticks),
              static_cast<unsigned long long>(r.result.stale_cycles), r.plant_exit, r.hand->stats().describe().c_str(),
              r.result.timing.table().c_str());
  return r;
}

struct Commit {
  std::string from, to, event;
  double t;
};

std::vector<Commit> commits(const control::Executive& exec) {
  std::vector<Commit> out;
  const control::Task& task = exec.task();
  for (const control::Record& r : exec.recorder().records()) {
    if (r.kind != control::RecordKind::kCommit) continue;
    Commit c;
    c.from = task.phases()[static_cast<std::size_t>(r.phase)]->name();
    c.to = r.phase_to >= 0 ? task.phases()[static_cast<std::size_t>(r.phase_to)]->name()
                           : "outcome:" + task.outcome_name(r.outcome);
    c.event = task.event_name(r.event);
    c.t = std::chrono::duration<double>(r.t).count();
    out.push_back(c);
  }
  return out;
}

std::string show(const std::vector<Commit>& v) {
  std::ostringstream os;
  for (const Commit& c : v) os << "  " << c.t << " s  " << c.from << " -(" << c.event << ")-> " << c.to << "\n";
  return os.str();
}

// The commits of a session against those of the simulation: the same (phase left, phase
// entered, event), each within commit_tolerance of its time; in the same order, except that
// commits of parallel chains less than kSwapWindowS apart may swap (their order rests on a
// tick or two). `late_s(t)`: the seconds the controller was late up to session time t, as
// the session measured it (missed and skipped deadlines): a loaded guest moves commits by
// that much, never the phases and events. Returns the largest time difference (s).
constexpr double kSwapWindowS = 0.15;
// s: 0.1 s + 10% of the time (the guest's bus and its one CPU), plus the measured lateness
double commit_tolerance(double t, double late_s) { return 0.1 + 0.1 * t + late_s; }

double expect_same_commits(const std::vector<Commit>& want, const std::vector<Commit>& got, const char* where,
                           const std::function<double(double)>& late_s) {
  EXPECT_EQ(got.size(), want.size()) << "simulation:\n" << show(want) << where << ":\n" << show(got);
  if (got.size() != want.size()) return 1e9;
  std::vector<int> match(want.size(), -1);
  std::vector<bool> used(got.size(), false);
  for (std::size_t i = 0; i < want.size(); ++i) {
    for (std::size_t j = 0; j < got.size(); ++j) {
      if (used[j] || got[j].from != want[i].from || got[j].to != want[i].to || got[j].event != want[i].event) continue;
      match[i] = static_cast<int>(j);
      used[j] = true;
      break;
    }
    EXPECT_GE(match[i], 0) << "commit " << i << " of the simulation is missing " << where << ":\n" << show(want)
                           << where << ":\n" << show(got);
    if (match[i] < 0) return 1e9;
    const double t = got[static_cast<std::size_t>(match[i])].t;
    EXPECT_NEAR(t, want[i].t, commit_tolerance(want[i].t, late_s(std::max(t, want[i].t))))
        << i << " " << want[i].event << "\nsimulation:\n" << show(want) << where << ":\n" << show(got);
  }
  for (std::size_t i = 0; i < want.size(); ++i)
    for (std::size_t k = i + 1; k < want.size(); ++k)
      if (want[k].t - want[i].t > kSwapWindowS) {
        EXPECT_LT(match[i], match[k]) << "commits " << i << " and " << k << " swapped\nsimulation:\n" << show(want)
                                      << where << ":\n" << show(got);
      }
  double worst = 0.0;
  for (std::size_t i = 0; i < want.size(); ++i)
    worst = std::max(worst, std::abs(got[static_cast<std::size_t>(match[i])].t - want[i].t));
  return worst;
}

bool entered_safe_phase(const control::Executive& exec) {
  for (const control::Record& r : exec.recorder().records())
    if (r.kind == control::RecordKind::kSafePhase) return true;
  return false;
}

// `ip link set IFACE up|down`, as an ioctl (a shell would take a second in the guest)
void set_link(const std::string& iface, bool up) {
  SocketOptions so;
  so.iface = iface;
  so.fd = false;
  CanSocket s(so);
  ifreq r{};
  std::strncpy(r.ifr_name, iface.c_str(), IFNAMSIZ - 1);
  ASSERT_EQ(::ioctl(s.fd(), SIOCGIFFLAGS, &r), 0);
  r.ifr_flags = static_cast<short>(up ? (r.ifr_flags | IFF_UP) : (r.ifr_flags & ~IFF_UP));
  ASSERT_EQ(::ioctl(s.fd(), SIOCSIFFLAGS, &r), 0) << std::strerror(errno);
}

// ------------------------------------------------------------------------------------

// The task over CAN FD against a plant process: the same phase sequence and the same
// committed events, in the same order, as in simulation. Commit times within 0.1 s + 10% of
// the time: the controller paces itself on the wall clock, and the guest's single CPU misses
// deadlines, which the session skips.
// A candump log of the session, decoded with the DBC file through the project's decoder,
// matches the frames the controller read.
TEST(CanSession, IdenticalChainsOverCanFdAndCandumpDecodes) {
  REQUIRE_UML();
  const std::string file = task_file();
  const control::LoadedScene scene = load(file, kIdenticalRateHz);
  sim::Simulation simulation(scene);
  simulation.run();
  const std::vector<Commit> want = commits(simulation.executive());
  ASSERT_FALSE(want.empty());

  const std::string log = "/tmp/can_session_candump.log";
  const pid_t dump = ::fork();
  if (dump == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    // a large socket buffer (SO_RCVBUFFORCE, as root): on a loaded guest candump writes to
    // the host's file system more slowly than the bus delivers, and the kernel would drop
    // what does not fit the default buffer
    ::execlp("candump", "candump", "-L", "-r", "8388608", fd_iface().c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  std::this_thread::sleep_for(200ms);
  PlantTweaks authenticated;
  authenticated.key = true;
  SessionRun r = run_session(scene, fd_iface(), true, authenticated);
  std::this_thread::sleep_for(100ms);
  ::kill(dump, SIGINT);
  ::waitpid(dump, nullptr, 0);

  EXPECT_EQ(r.result.end, hil::SessionEnd::kTaskEnded) << r.result.reason;
  EXPECT_EQ(r.exec->outcome_name(), simulation.task_outcome());
  const std::vector<Commit> got = commits(*r.exec);
  const double worst = expect_same_commits(want, got, "over CAN FD", [&](double t) { return r.late_s(t); });
  std::printf("%s over CAN FD: %zu commits in the order of the simulation, largest time difference %.3f s\n",
              file.c_str(), got.size(), worst);
  EXPECT_EQ(r.hand->stats().rejects, 0u);
  EXPECT_EQ(r.plant_exit, 0);
  // authenticated both ways, nothing refused: the heartbeats here, session frames and commands there
  EXPECT_STREQ(r.hand->stats().authentication, "CMAC-AES-128");
  EXPECT_EQ(r.hand->stats().auth.refused(), 0u) << r.hand->stats().describe();
  EXPECT_GT(r.hand->stats().auth.ok, 2 * 20u);
  const PlantCounts pc = read_plant_counts();
  EXPECT_EQ(pc["bad_mac"], 0u);
  EXPECT_EQ(pc["replay"], 0u);
  EXPECT_EQ(pc["missing"], 0u);
  EXPECT_GT(pc["auth_ok"], r.result.ticks / 2 * 2) << "every command frame of both nodes, and the session frames";
  EXPECT_EQ(pc["commands_refused"], 0u);

  // the candump log through the DBC file
  const Dbc dbc = Dbc::parse(dbc_text(r.hand->bus()), "generated");
  std::ifstream in(log);
  ASSERT_TRUE(in) << log;
  std::vector<DecodedFrame> decoded;
  std::string line;
  std::size_t lines = 0, bad = 0;
  while (std::getline(in, line)) {
    ++lines;
    std::optional<canfd_frame> f = parse_candump_line(line);
    if (!f) {
      ++bad;
      continue;
    }
    if (std::optional<DecodedFrame> d = dbc.decode(*f)) decoded.push_back(*d);
  }
  EXPECT_EQ(bad, 0u);
  ASSERT_GT(lines, r.frames.size());
  // the state frames of node 0 and 1, by sequence, against what the controller read
  const BusLayout& bus = r.hand->bus();
  std::size_t matched = 0;
  std::size_t next = 0;
  for (const control::SensorFrame& fr : r.frames) {
    const auto seq = static_cast<std::uint8_t>(fr.sequence);
    for (int n = 0; n < bus.node_count(); ++n) {
      const std::string msg = "STATE_" + bus.nodes[static_cast<std::size_t>(n)].name;
      std::size_t k = next;
      for (; k < decoded.size(); ++k)
        if (decoded[k].message == msg && static_cast<std::uint8_t>(decoded[k].signal("seq")) == seq) break;
      if (k == decoded.size()) continue;
      const NodeLayout& node = bus.nodes[static_cast<std::size_t>(n)];
      for (std::size_t j = 0; j < node.dofs.size(); ++j) {
        const int d = node.dofs[j];
        EXPECT_DOUBLE_EQ(decoded[k].signal("q" + std::to_string(j)), fr.q[d]);
        EXPECT_DOUBLE_EQ(decoded[k].signal("tau" + std::to_string(j)), fr.tau[d]);
      }
      EXPECT_DOUBLE_EQ(decoded[k].signal("fz"), fr.tip_force(2, node.finger));
      EXPECT_DOUBLE_EQ(decoded[k].signal("stress_rate"), fr.stress_rate[node.finger]);
      ++matched;
      if (n == 0) next = k;
    }
  }
  EXPECT_GT(matched, r.frames.size() * static_cast<std::size_t>(bus.node_count()) * 9 / 10)
      << matched << " of " << r.frames.size() << " cycles found in the candump log";
}

// Classic CAN at 1 Mbit/s cannot carry the hand at the task's 1 kHz: refused with the
// numbers; at the rate the budget picks (400 Hz) acquire_lift_replace.yaml completes with
// the commits of its simulation at that rate, authenticated (the budget with the AUTH
// companions still fits at 400 Hz: 67.0%).
TEST(CanSession, ClassicAtTheBudgetRateCompletesTheTask) {
  REQUIRE_UML();
  const control::LoadedScene full = load(std::string(DEXPHASE_SCENES_DIR) + "/grasp_cube.yaml", 0.0);
  control::SensorLayout layout;
  {
    sim::World w(full.spec, *full.hand);
    layout = w.layout();
  }
  CanOptions o;
  o.socket.iface = classic_iface();
  o.socket.fd = false;
  try {
    CanHand refused(*full.hand, layout, full.spec.task.control_rate_hz, o);
    FAIL() << "a classic bus at 1 kHz was accepted";
  } catch (const BudgetError& e) {
    EXPECT_NE(std::string(e.what()).find("above the 70% ceiling"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("highest rate that fits"), std::string::npos) << e.what();
  }
  // the highest control rate that fits among those the plant's 4 kHz physics can run
  const BusLayout bus = BusLayout::of(*full.hand, layout, BusKind::kClassic, true);
  std::vector<double> rates;
  for (int div = 1; div <= 40; ++div)
    if (full.spec.physics.rate_hz / div <= full.spec.task.control_rate_hz)
      rates.push_back(full.spec.physics.rate_hz / div);
  const double rate = pick_rate(bus, o.timing, o.ceiling, rates);
  ASSERT_GT(rate, 0.0);
  std::printf("classic CAN: %s; running at %g Hz\n", bus_load(bus, o.timing, 1000.0).describe(bus, o.timing).c_str(), rate);
  const control::LoadedScene scene = load(std::string(DEXPHASE_SCENES_DIR) + "/acquire_lift_replace.yaml", rate);
  sim::Simulation simulation(scene);
  simulation.run();
  ASSERT_EQ(simulation.task_outcome(), "success");
  // with the hand's key: session frames and heartbeats authenticated by AUTH companions
  // (classic commands carry no MAC: docs/can-protocol.md, Authentication)
  PlantTweaks authenticated;
  authenticated.key = true;
  // As the command-line identical-chains case: the guest's stalls on a loaded host (two
  // thirds of the cycles on time) can let the grasp slip as the lift starts, a chain the
  // simulation does not have (docs/can-protocol.md, known limits); such a session is
  // reported and a second one runs, which must match.
  const std::vector<Commit> want = commits(simulation.executive());
  SessionRun r;
  for (int attempt = 1; attempt <= 2; ++attempt) {
    r = run_session(scene, classic_iface(), false, authenticated);
    RecordProperty("attempts", attempt);
    const std::vector<Commit> got = commits(*r.exec);
    if (got.size() == want.size() || attempt == 2) break;
    std::printf("attempt %d: %zu commits, not the simulation's %zu; a second session runs:\n%s", attempt, got.size(),
                want.size(), show(got).c_str());
  }
  EXPECT_EQ(r.result.end, hil::SessionEnd::kTaskEnded) << r.result.reason;
  EXPECT_EQ(r.exec->outcome_name(), "success");
  EXPECT_EQ(r.hand->stats().auth.refused(), 0u) << r.hand->stats().describe();
  EXPECT_GT(r.hand->stats().auth.ok, 20u) << "the nodes' heartbeats";
  const PlantCounts pc = read_plant_counts();
  EXPECT_EQ(pc["bad_mac"] + pc["replay"] + pc["missing"], 0u);
  EXPECT_GT(pc["auth_ok"], 5u) << "the controller's activation and alive frames";
  EXPECT_LT(pc["auth_ok"], r.result.ticks) << "classic commands are not authenticated";
  const double worst = expect_same_commits(want, commits(*r.exec), "over classic CAN",
                                           [&](double t) { return r.late_s(t); });
  std::printf("acquire_lift_replace.yaml over classic CAN at %g Hz: the simulation's commits, largest time "
              "difference %.3f s\n", rate, worst);
  EXPECT_EQ(r.hand->stats().rejects, 0u);
  std::printf("classic CAN at %g Hz: %s\n", rate, r.hand->stats().describe().c_str());
}

// A parallel gripper (tests/data/mimic_gripper_hold.yaml): both fingers hang on the
// gripper's one dof, so node 0 (left) carries the joint and node 1 (right) only its
// finger's sensor frames and heartbeat (docs/can-protocol.md). Over CAN FD with the key
// and over classic CAN the close-and-hold task gives the simulation's commits and outcome;
// a listener on the bus sees node 1's state frames every cycle and no command frame for
// it, and the right fingertip's squeeze reaches the controller through node 1.
TEST(CanSession, GripperFingersOnOneDofGiveIdenticalChains) {
  REQUIRE_UML();
  const control::LoadedScene scene = load(std::string(DEXPHASE_SOURCE_DIR) + "/tests/data/mimic_gripper_hold.yaml");
  ASSERT_EQ(scene.hand->dof(), 1);
  ASSERT_EQ(scene.hand->fingers().size(), 2u);
  sim::Simulation simulation(scene);
  simulation.run();
  ASSERT_EQ(simulation.task_outcome(), "success");
  const std::vector<Commit> want = commits(simulation.executive());
  ASSERT_EQ(want.size(), 2u) << show(want);  // Close -(contact)-> Hold -(timeout)-> success
  for (const bool fd : {true, false}) {
    SCOPED_TRACE(fd ? "CAN FD with the key" : "classic CAN");
    const std::string iface = fd ? fd_iface() : classic_iface();
    // every frame on the bus during the session, counted by identifier
    std::map<std::uint32_t, std::uint64_t> seen;
    auto listen = [&] {
      SocketOptions so;
      so.iface = iface;
      so.fd = fd;
      so.error_frames = false;
      CanSocket s(so);
      std::array<canfd_frame, CanSocket::kBatch> buf;
      while (g_session_t.load() < 1e8) {
        s.wait_readable(10ms);
        const int n = s.read_many(buf.data(), CanSocket::kBatch);
        for (int i = 0; i < n; ++i) ++seen[buf[static_cast<std::size_t>(i)].can_id & CAN_SFF_MASK];
      }
    };
    PlantTweaks tweaks;
    tweaks.key = fd;
    const SessionRun r = run_session(scene, iface, fd, tweaks, listen);
    EXPECT_EQ(r.result.end, hil::SessionEnd::kTaskEnded) << r.result.reason;
    EXPECT_EQ(r.exec->outcome_name(), "success");
    const double worst = expect_same_commits(want, commits(*r.exec), fd ? "over CAN FD" : "over classic CAN",
                                             [&](double t) { return r.late_s(t); });
    std::printf("mimic_gripper_hold.yaml over %s: the simulation's commits, largest time difference %.3f s\n",
                fd ? "CAN FD" : "classic CAN", worst);
    const BusLayout& bus = r.hand->bus();
    ASSERT_EQ(bus.node_count(), 2);
    EXPECT_EQ(bus.nodes[0].dofs, (std::vector<int>{0}));
    EXPECT_TRUE(bus.nodes[1].dofs.empty());
    EXPECT_EQ(r.hand->stats().rejects, 0u);
    EXPECT_EQ(r.hand->stats().saturated, 0u) << "the scene's commands fit the fields";
    EXPECT_EQ(r.hand->stats().auth.refused(), 0u) << r.hand->stats().describe();
    EXPECT_EQ(r.plant_exit, 0);
    const PlantCounts pc = read_plant_counts();
    EXPECT_EQ(pc["rejects"], 0u) << "the plant got no frame it could not use";
    EXPECT_EQ(pc["commands_refused"], 0u);
    // (a loaded guest applies fewer commands than the controller's ticks: one superseded
    // within a plant cycle is not applied; none would be if node 0's frames were not enough)
    EXPECT_GT(pc["applied"], 20u) << "commands complete with node 0's frames alone";
    // on the bus: node 0's commands, none for node 1; both nodes' state frames every cycle
    auto count = [&](std::uint32_t id) { return seen.count(id) ? seen.at(id) : 0u; };
    const std::uint64_t cycles = r.result.ticks;
    EXPECT_GT(count(id::command(0)), cycles / 2);
    for (int k = 0; k < 16; ++k) EXPECT_EQ(count(id::command(1, k)), 0u) << "node 1, frame " << k;
    for (std::uint32_t state : fd ? std::vector<std::uint32_t>{id::state(1)}
                                  : std::vector<std::uint32_t>{id::state(1, id::kTipFrame), id::state(1, id::kTactileFrame)})
      EXPECT_GT(count(state), cycles / 2) << std::hex << state;
    EXPECT_GT(count(id::heartbeat(1)), 5u);
    // the right fingertip squeezes the block as in simulation (about 5 N at the end of
    // the hold, at kp 800 N/m: the prismatic joint's fields), read from node 1's frames;
    // the joint's force (about 10.7 N) beyond what the rotary scale carried (3.28)
    ASSERT_FALSE(r.frames.empty());
    EXPECT_GT(r.frames.back().tip_force.col(1).norm(), 3.0) << "the right fingertip's force, carried by node 1";
    EXPECT_GT(r.frames.back().tau[0], 8.0) << "the squeeze on the gripper's joint, carried by node 0";
    EXPECT_LT(r.frames.back().tau[0], 13.0);
  }
}

// A node falls silent mid-task: its cycles never complete, the state watchdog moves the
// task to its safe phase.
TEST(CanSession, SilentNodeTripsTheWatchdog) {
  REQUIRE_UML();
  const control::LoadedScene scene = load(std::string(DEXPHASE_SCENES_DIR) + "/grasp_cube.yaml");
  PlantTweaks t;
  t.silence_node_after = static_cast<std::uint64_t>(0.5 * kTestRateHz);  // 0.5 s into the task
  SessionRun r = run_session(scene, fd_iface(), true, t);
  EXPECT_TRUE(r.result.end == hil::SessionEnd::kStateStale || r.result.end == hil::SessionEnd::kPeerLost)
      << hil::to_string(r.result.end) << ": " << r.result.reason;
  EXPECT_EQ(r.exec->status(), control::Executive::Status::kSafe);
  EXPECT_TRUE(entered_safe_phase(*r.exec));
  // the watchdog at the state timeout, late by at most what the session measured (as in
  // tests/bridge/dds/hil_dds_test.py: 3 periods, twice the largest wake latency, the largest cycle's work)
  const double timeout_s = std::chrono::duration<double>(kStateTimeout).count();
  const hil::TimingSummary& tm = r.result.timing;
  const double bound = timeout_s + 3.0 / kTestRateHz + 2e-6 * tm.wake_latency.max + 1e-6 * tm.compute.max;
  EXPECT_GT(r.result.safe_phase_latency_s, 0.0);
  EXPECT_LE(r.result.safe_phase_latency_s, bound);
  EXPECT_GE(r.result.session_s, 0.45);
  // ended by the watchdog, long before the duration: counted in ticks, not seconds (a loaded
  // guest skips deadlines, which stretches the session's time, never its tick count)
  EXPECT_LT(r.result.ticks, static_cast<std::uint64_t>(3.0 * kTestRateHz));
}

// The interface goes down mid-task: CanHand faults with the reason, the task goes to its
// safe phase.
TEST(CanSession, InterfaceDownGoesToTheSafePhase) {
  REQUIRE_UML();
  const control::LoadedScene scene = load(std::string(DEXPHASE_SCENES_DIR) + "/grasp_cube.yaml");
  const std::string iface = fd_iface();
  SessionRun r = run_session(scene, iface, true, {}, [&] {
    wait_session_time(0.4);
    set_link(iface, false);
  });
  set_link(iface, true);
  EXPECT_EQ(r.hand->state(), control::HandState::kFault);
  EXPECT_NE(r.hand->fault_reason().find(iface), std::string::npos) << r.hand->fault_reason();
  EXPECT_NE(r.hand->fault_reason().find("down"), std::string::npos) << r.hand->fault_reason();
  EXPECT_EQ(r.exec->status(), control::Executive::Status::kSafe) << hil::to_string(r.result.end);
  EXPECT_TRUE(entered_safe_phase(*r.exec));
  std::printf("interface down: %s; session end %s (%s)\n", r.hand->fault_reason().c_str(), hil::to_string(r.result.end),
              r.result.reason.c_str());
}

// Error frames on the bus are counted by class; warnings leave the task running, a bus-off
// ends it in the safe phase with the reason.
TEST(CanSession, InjectedErrorFramesAreCountedAndBusOffIsAFault) {
  REQUIRE_UML();
  const control::LoadedScene scene = load(std::string(DEXPHASE_SCENES_DIR) + "/grasp_cube.yaml");
  const std::string iface = fd_iface();
  SessionRun r = run_session(scene, iface, true, {}, [&] {
    SocketOptions so;
    so.iface = iface;
    so.fd = true;
    CanSocket s(so);
    wait_session_time(0.3);
    canfd_frame e{};
    e.len = CAN_ERR_DLC;
    for (int i = 0; i < 5; ++i) {
      e.can_id = CAN_ERR_FLAG | CAN_ERR_CRTL;
      e.data[1] = CAN_ERR_CRTL_RX_WARNING;
      s.write(e);
      std::this_thread::sleep_for(10ms);
    }
    for (int i = 0; i < 3; ++i) {
      e = canfd_frame{};
      e.len = CAN_ERR_DLC;
      e.can_id = CAN_ERR_FLAG | CAN_ERR_PROT;
      e.data[2] = CAN_ERR_PROT_STUFF;
      s.write(e);
      std::this_thread::sleep_for(10ms);
    }
    wait_session_time(1.0);
    e = canfd_frame{};
    e.len = CAN_ERR_DLC;
    e.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
    s.write(e);
  });
  const CanStats& st = r.hand->stats();
  std::printf("error frames: %s\n", st.describe().c_str());
  EXPECT_EQ(st.errors_controller, 5u);
  EXPECT_EQ(st.errors_protocol, 3u);
  EXPECT_EQ(st.errors_bus_off, 1u);
  EXPECT_EQ(st.error_frames, 9u);
  EXPECT_NE(r.hand->fault_reason().find("bus-off"), std::string::npos) << r.hand->fault_reason();
  EXPECT_EQ(r.exec->status(), control::Executive::Status::kSafe) << hil::to_string(r.result.end);
  EXPECT_TRUE(entered_safe_phase(*r.exec));
  // the warnings did not stop the task: the bus-off did, 1 s into the session
  EXPECT_GT(r.result.session_s, 0.95);
}

SocketOptions raw_fd_socket(const std::string& iface) {
  SocketOptions so;
  so.iface = iface;
  so.fd = true;
  so.error_frames = false;
  return so;
}

// ------------------------------------------------------------------------------------
// Hello offers on the bus: every new nonce is one offer, delivered once.

// Two hand sides' HELLOs on 0x082, interleaved frame by frame: CanHand::wait_peer_hello
// returns each of them once, whole (each with its own nonce and fields), then no more while
// they only repeat; a hand side with a new nonce is a new offer.
TEST(CanSession, WaitPeerHelloReturnsEachNewOfferOnce) {
  REQUIRE_UML();
  const control::LoadedScene scene = load(std::string(DEXPHASE_SCENES_DIR) + "/grasp_cube.yaml");
  control::SensorLayout layout;
  {
    sim::World w(scene.spec, *scene.hand);
    layout = w.layout();
  }
  CanOptions o;
  o.socket.iface = fd_iface();
  o.socket.fd = true;
  CanHand hand(*scene.hand, layout, kTestRateHz, o);
  CanSocket s(raw_fd_socket(fd_iface()));
  auto msg = [](std::uint64_t nonce, std::uint8_t dof) {
    HelloMsg m;
    m.protocol_version = 1;
    m.dof = dof;
    m.fingers = 2;
    m.rate_mhz = 100000;
    m.nonce = nonce;
    return m;
  };
  canfd_frame a[kHelloFrames], b[kHelloFrames], c[kHelloFrames];
  encode_hello(id::kPlantHello, msg(0x1111222233334444ull, 4), a);
  encode_hello(id::kPlantHello, msg(0x5555666677778888ull, 6), b);
  encode_hello(id::kPlantHello, msg(0x9999aaaabbbbccccull, 4), c);
  auto send_interleaved = [&] {
    for (int k = 0; k < kHelloFrames; ++k) {
      s.write(a[k]);
      s.write(b[k]);
    }
  };
  send_interleaved();
  std::optional<hil::Hello> first = hand.wait_peer_hello(2s), second = hand.wait_peer_hello(2s);
  ASSERT_TRUE(first && second);
  EXPECT_NE(first->nonce, second->nonce);
  for (const hil::Hello& h : {*first, *second}) {
    EXPECT_TRUE(h.nonce == 0x1111222233334444ull || h.nonce == 0x5555666677778888ull) << std::hex << h.nonce;
    EXPECT_EQ(h.layout.dof, h.nonce == 0x1111222233334444ull ? 4 : 6) << "the fields of one sender";
    EXPECT_NE(h.name.find("(nonce " + std::string(h.nonce == 0x1111222233334444ull ? "1111222233334444" : "5555666677778888") + ")"),
              std::string::npos) << h.name;
  }
  send_interleaved();  // the same two again: no new offer
  EXPECT_FALSE(hand.wait_peer_hello(300ms));
  for (const canfd_frame& f : c) s.write(f);  // a restarted hand side: a new nonce
  std::optional<hil::Hello> third = hand.wait_peer_hello(2s);
  ASSERT_TRUE(third);
  EXPECT_EQ(third->nonce, 0x9999aaaabbbbccccull);
}

// Two hand sides on one bus (two plant processes on vcan0, each its own nonce): their
// HELLOs on 0x082 reach the controller as two offers and the session refuses both, naming
// both (hil::ControllerSession), each by its nonce; the controller never activates.
TEST(CanSession, TwoHandSidesOnOneBusAreBothRefused) {
  REQUIRE_UML();
  const control::LoadedScene scene = load(std::string(DEXPHASE_SCENES_DIR) + "/grasp_cube.yaml");
  control::SensorLayout layout;
  {
    sim::World w(scene.spec, *scene.hand);
    layout = w.layout();
  }
  PlantTweaks t;
  t.key = true;
  t.max_duration_s = 20;
  const pid_t p1 = start_plant(scene, fd_iface(), true, t), p2 = start_plant(scene, fd_iface(), true, t);
  CanOptions o;
  o.socket.iface = fd_iface();
  o.socket.fd = true;
  o.liveliness_timeout = 2 * kStateTimeout;
  o.key = test_key();
  CanHand hand(*scene.hand, layout, kTestRateHz, o);
  control::Executive exec(scene.spec.task, *scene.hand, layout);
  hil::ControllerOptions co;
  co.duration_s = scene.spec.duration_s;
  co.state_timeout = kStateTimeout;
  co.handshake_timeout = 10s;
  co.second_plant_window = 1500ms;  // both plants' HELLOs repeat at 2 Hz
  hil::Hello mine = hil::make_hello(hil::Role::kController, "controller (test)", *scene.hand, layout, kTestRateHz);
  hil::ControllerSession session(hand, exec, mine, co, nullptr);
  const hil::ControllerResult r = session.run(nullptr);
  ::kill(p1, SIGKILL);
  ::kill(p2, SIGKILL);
  ::waitpid(p1, nullptr, 0);
  ::waitpid(p2, nullptr, 0);
  std::printf("two hand sides: %s: %s\n", hil::to_string(r.end), r.reason.c_str());
  EXPECT_EQ(r.end, hil::SessionEnd::kRefused) << r.reason;
  EXPECT_NE(r.reason.find("two hand sides answered"), std::string::npos) << r.reason;
  // each named by its nonce (two different ones)
  const std::size_t a = r.reason.find("(nonce "), b = r.reason.find("(nonce ", a + 1);
  ASSERT_NE(a, std::string::npos) << r.reason;
  ASSERT_NE(b, std::string::npos) << r.reason;
  EXPECT_NE(r.reason.substr(a, 24), r.reason.substr(b, 24)) << r.reason;
  EXPECT_EQ(r.ticks, 0u);
}

// CanPlantLink::poll_peer_hello: a controller Hello once per new session id, nonce or peer
// nonce; repeats are not handed out again; both nonces arrive in full.
TEST(CanSession, PollPeerHelloDeliversEachNewControllerHello) {
  REQUIRE_UML();
  const control::LoadedScene scene = load(std::string(DEXPHASE_SCENES_DIR) + "/grasp_cube.yaml");
  control::SensorLayout layout;
  {
    sim::World w(scene.spec, *scene.hand);
    layout = w.layout();
  }
  CanOptions o;
  o.socket.iface = fd_iface();
  o.socket.fd = true;
  CanPlantLink link(*scene.hand, layout, o);
  CanSocket s(raw_fd_socket(fd_iface()));
  HelloMsg m;
  m.protocol_version = 1;
  m.dof = 4;
  m.session_id = 0x0102030405060708ull;
  m.nonce = 0xa1a2a3a4a5a6a7a8ull;
  m.peer_nonce = 0xb1b2b3b4b5b6b7b8ull;
  auto send = [&](const HelloMsg& h) {
    canfd_frame f[kHelloFrames];
    encode_hello(id::kControllerHello, h, f);
    for (const canfd_frame& x : f) s.write(x);
  };
  auto poll = [&](std::chrono::milliseconds within) {
    std::optional<hil::Hello> got;
    for (int i = 0; i < within.count() / 5 && !got; ++i) {
      got = link.poll_peer_hello();
      std::this_thread::sleep_for(5ms);
    }
    return got;
  };
  send(m);
  std::optional<hil::Hello> h = poll(2000ms);
  ASSERT_TRUE(h);
  EXPECT_EQ(h->session_id, m.session_id);
  EXPECT_EQ(h->nonce, m.nonce);
  EXPECT_EQ(h->peer_nonce, m.peer_nonce);
  send(m);  // a repeat
  EXPECT_FALSE(poll(300ms));
  m.peer_nonce = 0xc1c2c3c4c5c6c7c8ull;  // the same controller now answers another nonce
  send(m);
  h = poll(2000ms);
  ASSERT_TRUE(h);
  EXPECT_EQ(h->peer_nonce, 0xc1c2c3c4c5c6c7c8ull);
  m.nonce = 0xd1d2d3d4d5d6d7d8ull;  // a new controller
  send(m);
  h = poll(2000ms);
  ASSERT_TRUE(h);
  EXPECT_EQ(h->nonce, 0xd1d2d3d4d5d6d7d8ull);
}

// ------------------------------------------------------------------------------------
// Authentication (both sides with the hand's key): forged, replayed and random frames are
// refused, counted by reason, and change nothing the hand does.

// A session whose task and outcome must be those of a clean run; the plant's counters.
PlantCounts expect_clean_session(const SessionRun& r) {
  EXPECT_EQ(r.result.end, hil::SessionEnd::kTaskEnded) << hil::to_string(r.result.end) << ": " << r.result.reason;
  EXPECT_EQ(r.exec->outcome_name(), "success");
  EXPECT_FALSE(entered_safe_phase(*r.exec));
  EXPECT_EQ(r.plant_exit, 0);
  const PlantCounts pc = read_plant_counts();
  EXPECT_EQ(pc["sessions"], 1u);
  // the hand applied every command it took: the only refusals are the frames the link kept
  // from it (wrong_sender, counted by the tests)
  EXPECT_EQ(pc["commands_refused"], pc["wrong_sender"]) << "the hand applied every command it took";
  // the hand was commanded through the task (whose success is checked above); a loaded guest
  // applies fewer commands than the controller sent (one superseded within a plant cycle is
  // not applied), so the bound is what no run of the task can go under
  EXPECT_GT(pc["applied"], 20u);
  EXPECT_EQ(r.hand->stats().auth.refused(), 0u) << r.hand->stats().describe();
  std::printf("plant: auth ok %llu, bad MAC %llu, replay %llu, missing %llu, commands applied %llu\n",
              static_cast<unsigned long long>(pc["auth_ok"]), static_cast<unsigned long long>(pc["bad_mac"]),
              static_cast<unsigned long long>(pc["replay"]), static_cast<unsigned long long>(pc["missing"]),
              static_cast<unsigned long long>(pc["applied"]));
  return pc;
}

// A forged SESSION stop naming the running session, 0.5 s into the task: once without an
// AUTH companion, once with a companion carrying a made-up MAC. Without authentication the
// plant would stop the session (the task's safe phase); with it both are refused and
// counted, and the task completes as without them.
TEST(CanAuthSession, ForgedStopChangesNothing) {
  REQUIRE_UML();
  const control::LoadedScene scene = load(std::string(DEXPHASE_SCENES_DIR) + "/grasp_cube.yaml");
  const std::string iface = fd_iface();
  PlantTweaks t;
  t.key = true;
  SessionRun r = run_session(scene, iface, true, t, [&] {
    CanSocket s(raw_fd_socket(iface));
    wait_session_time(0.5);
    SessionMsg stop;
    stop.kind = SessionMsg::Kind::kStop;
    stop.session_id = static_cast<std::uint32_t>(g_session_id.load());
    canfd_frame f[2];
    encode_session(id::kSession, stop, f[0]);
    EXPECT_TRUE(s.write(f[0]));  // no MAC at all
    std::this_thread::sleep_for(100ms);
    f[1] = canfd_frame{};
    f[1].can_id = id::kSessionAuth;
    f[1].len = 8;
    const std::uint64_t fv = freshness_clock_us();
    for (int i = 0; i < 4; ++i) f[1].data[i] = static_cast<std::uint8_t>(fv >> (8 * i));
    for (int i = 4; i < 8; ++i) f[1].data[i] = static_cast<std::uint8_t>(0x5a + i);  // a guessed MAC
    EXPECT_EQ(s.write_many(f, 2), 2);
  });
  const PlantCounts pc = expect_clean_session(r);
  EXPECT_EQ(pc["wrong_sender"], 0u) << "no command frame was forged";
  EXPECT_EQ(pc["missing"], 1u) << "the stop without a companion";
  EXPECT_EQ(pc["bad_mac"], 1u) << "the stop with a guessed MAC";
  EXPECT_EQ(pc["replay"], 0u);
}

// A genuine CAN FD command captured 0.4 s into the task and sent again three times at 0.8 s:
// each is refused as a replay before the plant looks at its sequence (no late frame), the
// hand's commands are the controller's alone.
TEST(CanAuthSession, ReplayedCommandIsRefused) {
  REQUIRE_UML();
  const control::LoadedScene scene = load(std::string(DEXPHASE_SCENES_DIR) + "/grasp_cube.yaml");
  const std::string iface = fd_iface();
  PlantTweaks t;
  t.key = true;
  bool captured = false;
  SessionRun r = run_session(scene, iface, true, t, [&] {
    CanSocket s(raw_fd_socket(iface));
    wait_session_time(0.4);
    canfd_frame rx[CanSocket::kBatch], copy{};
    for (int i = 0; i < 500 && !captured && g_session_t.load() < 1e8; ++i) {
      s.wait_readable(10ms);
      const int n = s.read_many(rx, CanSocket::kBatch);
      for (int k = 0; k < n && !captured; ++k)
        if ((rx[k].can_id & CAN_SFF_MASK) == id::command(0) && g_session_t.load() >= 0.4) {
          copy = rx[k];
          captured = true;
        }
    }
    wait_session_time(0.8);
    for (int i = 0; i < 3 && captured; ++i) {
      EXPECT_TRUE(s.write(copy));
      std::this_thread::sleep_for(20ms);
    }
  });
  ASSERT_TRUE(captured) << "no command frame seen on the bus";
  const PlantCounts pc = expect_clean_session(r);
  EXPECT_EQ(pc["replay"], 3u);
  EXPECT_EQ(pc["wrong_sender"], 3u) << "the plant's own count: commands kept from the hand";
  EXPECT_EQ(pc["bad_mac"], 0u);
  EXPECT_EQ(pc["missing"], 0u);
  EXPECT_EQ(pc["frames_late"], 0u) << "a replay never reaches the sequence check";
}

// 200 CAN FD frames of the command layout's length with random payloads on both nodes'
// command identifiers, over about 200 ms: every one is refused as a bad MAC, the task
// completes as without them.
TEST(CanAuthSession, RandomCommandFloodChangesNothing) {
  REQUIRE_UML();
  const control::LoadedScene scene = load(std::string(DEXPHASE_SCENES_DIR) + "/grasp_cube.yaml");
  const std::string iface = fd_iface();
  PlantTweaks t;
  t.key = true;
  constexpr int kFlood = 200;
  int sent = 0;
  SessionRun r = run_session(scene, iface, true, t, [&] {
    CanSocket s(raw_fd_socket(iface));
    wait_session_time(0.5);
    std::mt19937_64 rng(2024);
    const int len = BusLayout::of(*scene.hand, control::SensorLayout{}, BusKind::kFd, true).command_len(0);
    for (int burst = 0; burst < kFlood / 10; ++burst) {
      for (int i = 0; i < 10; ++i) {
        canfd_frame f{};
        f.can_id = id::command((burst * 10 + i) % 2);
        f.len = static_cast<std::uint8_t>(len);
        f.flags = CANFD_FDF | CANFD_BRS;
        for (int b = 0; b < len; ++b) f.data[b] = static_cast<std::uint8_t>(rng());
        while (!s.write(f)) std::this_thread::sleep_for(1ms);  // a full queue: try again
        ++sent;
      }
      std::this_thread::sleep_for(10ms);
    }
  });
  EXPECT_EQ(sent, kFlood);
  const PlantCounts pc = expect_clean_session(r);
  EXPECT_EQ(pc["bad_mac"], static_cast<std::uint64_t>(kFlood));
  EXPECT_EQ(pc["wrong_sender"], static_cast<std::uint64_t>(kFlood)) << "the plant's own count";
  EXPECT_EQ(pc["replay"], 0u);
  EXPECT_EQ(pc["missing"], 0u);
  // and the controller learned it from the hand side's heartbeats (summary.json's
  // hil.hand_commands_refused)
  EXPECT_EQ(r.result.hand_commands_refused, kFlood);
}

// Both real-time loops over the authenticated CAN FD bus allocate nothing (as
// hil_dds_alloc_test over DDS): the plant in a thread of this process (CanPlantLink and
// hil::PlantSession), the controller here (CanHand and hil::ControllerSession). The
// per-thread counter is armed on the controller from tick 50 to tick 250 (clock wait, read:
// the socket drained, heartbeats and their AUTH frames verified; the executive's tick;
// write: both nodes' commands encoded and MACed; timing), and on the plant for its cycles
// in that window, without the Bullet world's own step (session polls, the commands
// authenticated and taken, the state and the heartbeats with their AUTH frames sent).
struct TickWindow {
  std::uint64_t cycles = 0, counted = 0, allocations = 0;
  bool open = false;
  void cycle(std::uint64_t from, std::uint64_t to) {
    ++cycles;
    if (cycles == from) {
      open = true;
      dexphase::testing::AllocCounter::count = 0;
      dexphase::testing::AllocCounter::armed = true;
    } else if (cycles == to) {
      close(from);
    }
  }
  void close(std::uint64_t from) {
    if (!open) return;
    dexphase::testing::AllocCounter::armed = false;
    allocations = dexphase::testing::AllocCounter::count;
    counted = cycles - from;
    open = false;
  }
};

TEST(CanAuthSession, AuthenticatedLoopsAllocateNothing) {
  REQUIRE_UML();
  if (!dexphase::testing::AllocCounter::available()) GTEST_SKIP() << "allocation counter unavailable (sanitizer build)";
  const control::LoadedScene scene = load(std::string(DEXPHASE_SCENES_DIR) + "/grasp_cube.yaml", kIdenticalRateHz);
  const double rate = scene.spec.task.control_rate_hz;
  CanOptions o;
  o.socket.iface = fd_iface();
  o.socket.fd = true;
  o.liveliness_timeout = 2 * kStateTimeout;
  o.key = test_key();
  // 100 ticks from the 30th: a loaded guest skips deadlines, and the session (about 400
  // ticks on a quiet machine) ran only 228 under load
  constexpr std::uint64_t kFrom = 30, kTo = 130;

  sim::World world(scene.spec, *scene.hand);
  sim::SimHand sim_hand(world);
  CanPlantLink plant_link(*scene.hand, world.layout(), o);
  hil::PlantOptions po;
  po.rate_hz = rate;
  po.once = true;
  po.pause_until_first_command = true;
  po.max_duration_s = 30;
  po.command_timeout = kStateTimeout;
  TickWindow plant_window;
  std::atomic<bool> controller_closed{false};
  std::uint64_t stepped = 0;
  hil::PlantSession plant_session(plant_link, sim_hand,
                                  hil::make_hello(hil::Role::kPlant, "plant", *scene.hand, world.layout(), rate), po,
                                  nullptr, [&] {
                                    if (controller_closed.load(std::memory_order_acquire)) plant_window.close(kFrom);
                                    plant_window.cycle(kFrom, ~0ull);
                                    // the world's step is not the transport's loop (Bullet allocates at contact onset)
                                    const bool armed = dexphase::testing::AllocCounter::armed;
                                    dexphase::testing::AllocCounter::armed = false;
                                    const std::uint64_t seq = sim_hand.command().sequence;
                                    if (sim_hand.state() != control::HandState::kActive || seq != stepped) {
                                      stepped = seq;
                                      world.step(sim_hand.command());
                                    }
                                    dexphase::testing::AllocCounter::armed = armed;
                                  });
  std::thread plant([&] { plant_session.run(nullptr); });

  const control::SensorLayout layout = world.layout();
  CanHand hand(*scene.hand, layout, rate, o);
  control::Executive exec(scene.spec.task, *scene.hand, layout);
  hil::ControllerOptions co;
  co.duration_s = scene.spec.duration_s;
  co.state_timeout = kStateTimeout;
  hil::Hello mine = hil::make_hello(hil::Role::kController, "controller", *scene.hand, layout, rate);
  mine.session_id = (static_cast<std::uint64_t>(::getpid()) << 32) ^ 0x5a5a5a5aull;
  hil::ControllerSession session(hand, exec, mine, co, nullptr);
  TickWindow window;
  session.on_tick([&](std::chrono::nanoseconds, const hil::TimingStats&) {
    window.cycle(kFrom, kTo);
    if (window.counted > 0) controller_closed.store(true, std::memory_order_release);
  });
  const hil::ControllerResult r = session.run(nullptr);
  plant.join();
  EXPECT_EQ(r.end, hil::SessionEnd::kTaskEnded) << r.reason;
  EXPECT_EQ(exec.outcome_name(), "success");
  std::printf("controller: %llu ticks, window %llu, %llu allocations; plant: window %llu cycles, %llu allocations\n"
              "controller %s\nplant %s\n",
              static_cast<unsigned long long>(r.ticks), static_cast<unsigned long long>(window.counted),
              static_cast<unsigned long long>(window.allocations), static_cast<unsigned long long>(plant_window.counted),
              static_cast<unsigned long long>(plant_window.allocations), hand.stats().describe().c_str(),
              plant_link.stats().describe().c_str());
  ASSERT_EQ(window.counted, kTo - kFrom);
  EXPECT_EQ(window.allocations, 0u) << "allocations in the controller's ticks";
  ASSERT_GE(plant_window.counted, 50u) << "the plant's window holds cycles";
  EXPECT_EQ(plant_window.allocations, 0u) << "allocations in the plant's cycles";
  EXPECT_GT(hand.stats().auth.ok, 0u);
  EXPECT_GT(plant_link.stats().auth.ok, window.counted) << "the commands were authenticated";
  EXPECT_EQ(hand.stats().auth.refused() + plant_link.stats().auth.refused(), 0u);
}

// ------------------------------------------------------------------------------------
// The command line inside user-mode Linux: `dexphase plant --transport can` and `dexphase
// run --backend can` as two processes, as a user starts them.

// Run DEXPHASE_BIN with `args`, stdout and stderr into `log`; returns its pid.
pid_t start_cli(const std::vector<std::string>& args, const std::string& log) {
  std::vector<std::string> argv = {DEXPHASE_BIN};
  argv.insert(argv.end(), args.begin(), args.end());
  std::string line = "$ dexphase";
  for (const std::string& a : args) line += " " + a;
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  ::dup2(fd, 1);
  ::dup2(fd, 2);
  std::vector<char*> c;
  for (std::string& a : argv) c.push_back(a.data());
  c.push_back(nullptr);
  ::execv(c[0], c.data());
  ::_exit(127);
}

std::string slurp(const std::string& file) {
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

nlohmann::json read_json(const std::string& file) {
  std::ifstream in(file);
  if (!in) return nlohmann::json();
  return nlohmann::json::parse(in, nullptr, false);
}

std::vector<nlohmann::json> read_jsonl(const std::string& file) {
  std::vector<nlohmann::json> out;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) out.push_back(nlohmann::json::parse(line, nullptr, false));
  return out;
}

// summary.json's transitions as commits
std::vector<Commit> commits_of(const nlohmann::json& summary) {
  std::vector<Commit> out;
  if (!summary.is_object() || !summary.contains("transitions")) return out;
  for (const auto& t : summary["transitions"])
    out.push_back({t["from"].get<std::string>(), t["to"].get<std::string>(), t["event"].get<std::string>(),
                   t["t"].get<double>()});
  return out;
}

// events.jsonl's commits (event, phase left, phase entered), in file order
std::vector<std::string> event_commits(const std::string& file) {
  std::vector<std::string> out;
  for (const nlohmann::json& e : read_jsonl(file))
    if (e.is_object() && e.value("kind", "") == "commit")
      out.push_back(e.value("event", "") + " " + e.value("phase", "") + "->" + e.value("to", ""));
  return out;
}

// Rows of a growing signals.csv (the session is running once it has some)
std::size_t csv_rows(const std::string& file) {
  std::ifstream in(file);
  std::size_t n = 0;
  std::string line;
  while (std::getline(in, line)) ++n;
  return n > 0 ? n - 1 : 0;
}

std::string fixed_rate(double hz) { return std::to_string(static_cast<int>(hz)); }

// The rate of the identical-chains run through the command line: the highest divisor of the
// scene's 4 kHz physics the guest sustains reliably (docs/can-protocol.md, "Rates inside
// user-mode Linux": the guest runs every process on one virtual CPU; at 1 kHz it keeps a
// third of its cycles on time and the grasp slips; at 500 Hz it slips in one run of four or
// five on a loaded host; at 400 Hz 82-98% of the cycles are on time).
constexpr double kCliRateHz = 400.0;
constexpr const char* kCliStateTimeout = "0.5";

// A case's folder on the guest's tmpfs (/tmp): the processes' outputs and logs stay off the
// host's file system while the session runs (each hostfs write is a slow system call of the
// guest's one CPU); keep() copies it into the job folder (cli_NAME) afterwards.
std::string make_dir(const std::string& name) {
  const std::string dir = "/tmp/dexphase_cli/" + name;
  std::string cmd = "rm -rf '" + dir + "' && mkdir -p '" + dir + "'";
  if (std::system(cmd.c_str()) != 0) return "";
  return dir;
}

void keep(const std::string& dir) {
  const std::string name = dir.substr(dir.rfind('/') + 1);
  const std::string cmd = "rm -rf 'cli_" + name + "' && cp -r '" + dir + "' 'cli_" + name + "'";
  if (std::system(cmd.c_str()) != 0) std::printf("could not keep %s\n", dir.c_str());
}

struct CliSession {
  int run_exit = -1, plant_exit = -1;
  std::string dir;
  nlohmann::json summary;
  std::string run_log, plant_log;
};

// A plant process and a controller process over `iface`; `during` runs while they do.
CliSession cli_session(const std::string& scene, const std::string& dir, const std::string& iface, bool fd,
                       double rate, std::function<void(const std::string& dir)> during = {},
                       const std::vector<std::string>& both = {}, const std::vector<std::string>& run_only = {},
                       const std::vector<std::string>& plant_only = {}) {
  CliSession r;
  r.dir = dir;
  std::vector<std::string> bus = {"--iface", iface, "--rate", fixed_rate(rate)};
  if (fd) bus.push_back("--fd");
  const std::vector<std::string> physics = physics_args(scene, rate);
  bus.insert(bus.end(), physics.begin(), physics.end());
  bus.insert(bus.end(), both.begin(), both.end());
  std::vector<std::string> plant = {"plant", scene, "--transport", "can", "--once", "--lockstep",
                                    "--command-timeout", kCliStateTimeout, "--fallback-hold", "0.2", "--max-duration", "600",
                                    "--log", dir + "/plant.jsonl"};
  plant.insert(plant.end(), bus.begin(), bus.end());
  plant.insert(plant.end(), plant_only.begin(), plant_only.end());
  const pid_t p = start_cli(plant, dir + "/plant.log");
  std::vector<std::string> run = {"run", scene, "--backend", "can", "--state-timeout", kCliStateTimeout,
                                  "--out", dir + "/can"};
  run.insert(run.end(), bus.begin(), bus.end());
  run.insert(run.end(), run_only.begin(), run_only.end());
  const pid_t c = start_cli(run, dir + "/run.log");
  std::thread side;
  if (during) side = std::thread(during, dir);
  // a lockstep session on a loaded guest runs at a fraction of real time (about 20 ms a
  // tick measured under load): generous bounds, the harness's own timeout is the last one
  r.run_exit = wait_child(c, 600);
  if (side.joinable()) side.join();
  r.plant_exit = wait_child(p, 10);
  r.summary = read_json(dir + "/can/summary.json");
  r.run_log = slurp(dir + "/run.log");
  r.plant_log = slurp(dir + "/plant.log");
  keep(dir);
  std::printf("run exit %d, plant exit %d\n---- run\n%s---- plant\n%s", r.run_exit, r.plant_exit, r.run_log.c_str(),
              r.plant_log.c_str());
  return r;
}

// `dexphase run SCENE` in simulation at `rate` into DIR/sim; its exit code
int cli_simulation(const std::string& scene, const std::string& dir, double rate,
                   const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {"run", scene, "--set", "task.control_rate_hz=" + fixed_rate(rate), "--out",
                                   dir + "/sim"};
  const std::vector<std::string> physics = physics_args(scene, rate);
  args.insert(args.end(), physics.begin(), physics.end());
  args.insert(args.end(), extra.begin(), extra.end());
  return wait_child(start_cli(args, dir + "/sim.log"), 120);
}

// The session time of the first commit of `got` whose time is off the simulation's by more
// than commit_tolerance (matched as expect_same_commits matches, without its failures); -1
// when every one is within it or the commits do not match.
double first_commit_off(const std::vector<Commit>& want, const std::vector<Commit>& got, double late_s) {
  if (got.size() != want.size()) return -1;
  std::vector<bool> used(got.size(), false);
  double first = -1;
  for (const Commit& w : want) {
    for (std::size_t j = 0; j < got.size(); ++j) {
      if (used[j] || got[j].from != w.from || got[j].to != w.to || got[j].event != w.event) continue;
      used[j] = true;
      if (std::abs(got[j].t - w.t) > commit_tolerance(w.t, late_s)) {
        const double t = std::min(got[j].t, w.t);
        if (first < 0 || t < first) first = t;
      }
      break;
    }
  }
  return first;
}

std::vector<std::vector<std::string>> masked_csv(const std::string& file, const std::string& drop);

// A stall of the plant as the controller saw it: ticks on which no new frame came, so that
// its measured joint positions (every q.* column of signals.csv) repeat the previous tick's
// exactly (the encoders' noise makes two fresh frames differ). The longest such run of
// ticks that ended within `window_s` before session time `t`.
int stale_run_before(const std::string& signals_csv, double t, double window_s) {
  const auto rows = masked_csv(signals_csv, "hil.");
  if (rows.size() < 2) return 0;
  std::vector<std::size_t> q;
  for (std::size_t i = 0; i < rows[0].size(); ++i)
    if (rows[0][i].rfind("q.", 0) == 0) q.push_back(i);
  if (q.empty()) return 0;
  int run = 0, longest = 0;
  for (std::size_t k = 2; k < rows.size(); ++k) {
    const double tk = std::atof(rows[k][0].c_str());
    if (tk > t) break;
    bool same = true;
    for (std::size_t i : q) same = same && i < rows[k].size() && rows[k][i] == rows[k - 1][i];
    run = same ? run + 1 : 0;
    if (run > 0 && tk >= t - window_s) longest = std::max(longest, run);
  }
  return longest;
}

// acquire_lift_replace.yaml through the command line over CAN FD, against `dexphase run` in
// simulation at the same rate: the same phase sequence and committed events in the same order
// (commits of parallel chains less than 0.15 s apart may swap), commit times within 0.1 s +
// 10% of the time; the outputs of a DDS run plus the CAN counters.
TEST(CanCli, IdenticalChainsThroughTheCommandLineOverCanFd) {
  REQUIRE_UML();
  const std::string scene = std::string(DEXPHASE_SCENES_DIR) + "/acquire_lift_replace.yaml";
  const std::string dir = make_dir("identical");
  ASSERT_FALSE(dir.empty());
  const int sim_exit = cli_simulation(scene, dir, kCliRateHz);
  ASSERT_EQ(sim_exit, 0) << slurp(dir + "/sim.log");
  const nlohmann::json sim_summary = read_json(dir + "/sim/summary.json");

  // The guest's timing (one virtual CPU for both sessions, stalls of tens of milliseconds
  // when the host is loaded) can change a session's chain; before the object law's squeeze
  // low-pass the grasp slipped as the lift started in about one session in five
  // (docs/can-protocol.md, known limits). And a plant that stalls while the controller
  // ticks on with its last frame jolts the grasp when it runs again; the skin feels that
  // as it feels a landing, so a stall shortly before the table can commit the table early
  // (docs/hil.md, known limits). A session whose chain differs, or one whose commit comes
  // off the simulation's time within 0.2 s after a stall the controller saw (3 ticks or
  // more without a new frame), is reported and a second one runs; the second must match.
  const std::vector<Commit> want = commits_of(sim_summary);
  CliSession r;
  for (int attempt = 1; attempt <= 2; ++attempt) {
    // with the hand's key on both sides: the authenticated bus
    r = cli_session(scene, attempt == 1 ? dir : make_dir("identical_retry"), fd_iface(), true, kCliRateHz, {},
                    {"--can-key", test_key_file()});
    RecordProperty("attempts", attempt);
    const std::vector<Commit> got = commits_of(r.summary);
    if (attempt == 2) break;
    if (got.size() != want.size()) {
      std::printf("attempt %d: %zu commits, not the simulation's %zu; a second session runs:\n%s", attempt,
                  got.size(), want.size(), show(got).c_str());
      continue;
    }
    const double late_s = r.summary.is_object()
                              ? r.summary["metrics"].value("timing.missed_deadlines", 0.0) / kCliRateHz
                              : 0.0;
    const double off = first_commit_off(want, got, late_s);
    const int stale = off < 0 ? 0 : stale_run_before(r.dir + "/can/signals.csv", off, 0.2);
    if (off < 0 || stale < 3) break;
    std::printf("attempt %d: a commit at %.4f s is off the simulation's time, and within 0.2 s before it the "
                "controller got no new frame for %d ticks (%.1f ms: the plant stalled); a second session runs:\n%s",
                attempt, off, stale, 1e3 * stale / kCliRateHz, show(got).c_str());
    RecordProperty("stall_ticks", stale);
  }
  ASSERT_TRUE(r.summary.is_object()) << "no summary.json";
  EXPECT_EQ(r.run_exit, sim_exit);
  EXPECT_EQ(r.plant_exit, 0);
  EXPECT_EQ(r.summary.value("outcome", ""), sim_summary.value("outcome", "?"));
  EXPECT_EQ(r.summary.value("backend", ""), "can");
  EXPECT_EQ(r.summary.value("session_end", ""), "task_ended");
  // the whole run's missed and skipped deadlines (summary.json): a bound for every commit
  const double cli_late_s = r.summary["metrics"].value("timing.missed_deadlines", 0.0) / kCliRateHz;
  const double worst =
      expect_same_commits(want, commits_of(r.summary), "over CAN FD (CLI)", [&](double) { return cli_late_s; });
  // events.jsonl: the same committed events (the parallel chains' first contacts may swap)
  const std::vector<std::string> ev_sim = event_commits(dir + "/sim/events.jsonl");
  const std::vector<std::string> ev_can = event_commits(r.dir + "/can/events.jsonl");
  EXPECT_EQ(ev_sim.size(), ev_can.size());
  std::vector<std::string> a = ev_sim, b = ev_can;
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  EXPECT_EQ(a, b) << "the same committed events in events.jsonl";
  std::printf("acquire_lift_replace.yaml through the CLI over CAN FD at %g Hz: %zu commits as in simulation, largest "
              "time difference %.3f s (tolerance 0.1 s + 10%%)\n",
              kCliRateHz, ev_can.size(), worst);
  // the outputs of a HIL run and the CAN counters
  const nlohmann::json& m = r.summary["metrics"];
  for (const char* k : {"timing.on_time_share", "timing.wake_latency_p99_us", "timing.round_trip_p50_us", "ticks",
                        "can.frames_rx", "can.frames_tx", "can.rejects", "can.error_frames", "can.bus_load"})
    EXPECT_TRUE(m.contains(k)) << k;
  EXPECT_EQ(m.value("can.rejects", -1.0), 0.0);
  EXPECT_EQ(m.value("can.error_frames", -1.0), 0.0);
  // the budget's load of the two-finger hand on CAN FD at this rate (10 skin samples a tick at 400 Hz)
  const control::LoadedScene loaded = load(scene, kCliRateHz);
  control::SensorLayout sensors;
  {
    sim::World w(loaded.spec, *loaded.hand);
    sensors = w.layout();
  }
  const double want_load =
      bus_load(BusLayout::of(*loaded.hand, sensors, BusKind::kFd, true), BitTiming{}, kCliRateHz).load;
  EXPECT_NEAR(m.value("can.bus_load", 0.0), want_load, 1e-9);
  char load_text[64];
  std::snprintf(load_text, sizeof load_text, "bus load %.1f%% of CAN FD (authenticated)", 100.0 * want_load);
  // authenticated, nothing refused, both sides
  EXPECT_EQ(m.value("can.authenticated", -1.0), 1.0);
  EXPECT_EQ(m.value("can.auth_refused", -1.0), 0.0);
  EXPECT_GT(m.value("can.auth_ok", 0.0), 0.0);
  EXPECT_NE(r.plant_log.find("authenticated (CMAC-AES-128)"), std::string::npos) << r.plant_log;
  EXPECT_NE(r.plant_log.find("CAN frames refused 0 (bad MAC 0, replay 0, missing MAC 0)"), std::string::npos)
      << r.plant_log;
  EXPECT_EQ(r.plant_log.find("unauthenticated"), std::string::npos) << r.plant_log;
  const std::vector<nlohmann::json> plant_log = read_jsonl(r.dir + "/plant.jsonl");
  ASSERT_FALSE(plant_log.empty());
  const nlohmann::json& plant_end = plant_log.back();
  ASSERT_TRUE(plant_end.contains("can")) << plant_end.dump();
  EXPECT_EQ(plant_end["can"].value("auth", ""), "CMAC-AES-128");
  EXPECT_EQ(plant_end["can"].value("auth_refused", -1), 0);
  EXPECT_GT(plant_end["can"].value("auth_ok", 0), 1000);
  EXPECT_GT(m.value("can.frames_rx", 0.0), m.value("ticks", 0.0));
  // a tick that missed its deadline may miss its answer too: judged against what the
  // session measured, not against a quiet machine
  EXPECT_GT(m.value("timing.round_trips", 0.0),
            0.5 * (m.value("ticks", 0.0) - m.value("timing.missed_deadlines", 0.0)));
  EXPECT_GT(csv_rows(r.dir + "/can/signals.csv"), 100u);
  const std::vector<nlohmann::json> log = read_jsonl(r.dir + "/can/session.jsonl");
  ASSERT_FALSE(log.empty());
  EXPECT_EQ(log.back().value("kind", ""), "end");
  EXPECT_EQ(log.back().value("end", ""), "task_ended");
  EXPECT_NE(r.run_log.find(load_text), std::string::npos) << "the CAN stats on the terminal: " << load_text;
  EXPECT_NE(r.run_log.find("wake latency"), std::string::npos) << "the timing table";
  EXPECT_NE(r.plant_log.find("the controller ended the session"), std::string::npos);
}

// signals.csv as rows of fields, without the columns whose names start with `drop` (the
// simulation's ground truth gt_*, a session's wall-clock timing hil.*)
std::vector<std::vector<std::string>> masked_csv(const std::string& file, const std::string& drop) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(file);
  std::vector<bool> keep;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> fields;
    std::stringstream ss(line);
    for (std::string f; std::getline(ss, f, ',');) fields.push_back(f);
    if (keep.empty())
      for (const std::string& f : fields) keep.push_back(f.rfind(drop, 0) != 0);
    std::vector<std::string> kept;
    for (std::size_t i = 0; i < fields.size() && i < keep.size(); ++i)
      if (keep[i]) kept.push_back(fields[i]);
    rows.push_back(std::move(kept));
  }
  return rows;
}

// The first row where two masked signal logs differ, with its differing columns; empty when
// they are the same bytes
std::string first_difference(const std::vector<std::vector<std::string>>& a,
                             const std::vector<std::vector<std::string>>& b) {
  if (a.empty() || b.empty()) return "an empty signals.csv";
  if (a[0] != b[0]) return "different columns";
  for (std::size_t k = 1; k < std::min(a.size(), b.size()); ++k) {
    if (a[k] == b[k]) continue;
    std::string d = "row " + std::to_string(k) + " (t = " + a[k][0] + "):";
    int n = 0;
    for (std::size_t i = 0; i < a[k].size() && i < b[k].size() && n < 6; ++i)
      if (a[k][i] != b[k][i]) d += " " + a[0][i] + " " + a[k][i] + " | " + b[k][i], ++n;
    return d;
  }
  if (a.size() != b.size()) return "rows " + std::to_string(a.size() - 1) + " against " + std::to_string(b.size() - 1);
  return "";
}

// `scene` (under scenes/) at its own 1 kHz over CAN FD, both sides in lockstep (`dexphase
// plant --lockstep`, `dexphase run --lockstep`): the guest's single CPU and its stalls no
// longer matter. Two sessions give the same signals.csv (but the wall-clock hil.* columns)
// and the same events.jsonl, byte for byte; against the simulation run, the same exit code
// and the same transitions at the same times (summary.json). The signals themselves are the
// simulation's only to the CAN codec's resolution (fixed point on the wire, both ways:
// docs/can-protocol.md), so they are not compared with the simulation's bytes (the first
// difference is printed).
constexpr double kLockstepCodecShiftS = 0.02;
void expect_lockstep_sessions_byte_identical(const std::string& scene_name) {
  const std::string scene = std::string(DEXPHASE_SCENES_DIR) + "/" + scene_name;
  std::string name = "lockstep_" + scene_name.substr(scene_name.rfind('/') + 1);
  name = name.substr(0, name.rfind('.'));
  const std::string dir = make_dir(name);
  ASSERT_FALSE(dir.empty());
  const control::LoadedScene loaded = load(scene, 0.0);
  const double rate = loaded.spec.task.control_rate_hz;
  const int sim_exit = cli_simulation(scene, dir, rate);
  ASSERT_TRUE(sim_exit == 0 || sim_exit == 1) << slurp(dir + "/sim.log");
  const nlohmann::json sim_summary = read_json(dir + "/sim/summary.json");
  const std::vector<Commit> want = commits_of(sim_summary);
  ASSERT_FALSE(want.empty());
  std::vector<CliSession> runs;
  double worst_shift = 0.0;
  for (const char* session : {"", "_b"}) {
    const std::string d = *session ? make_dir(name + session) : dir;
    runs.push_back(cli_session(scene, d, fd_iface(), true, rate, {}, {}, {"--lockstep"}));
  }
  for (const CliSession& r : runs) {
    ASSERT_TRUE(r.summary.is_object()) << "no summary.json in " << r.dir;
    EXPECT_EQ(r.run_exit, sim_exit);
    EXPECT_EQ(r.plant_exit, 0);
    const nlohmann::json& m = r.summary["metrics"];
    EXPECT_EQ(m.value("hil.lockstep", 0.0), 1.0);
    // no deadlines in lockstep: a slow cycle of the guest is no missed deadline
    EXPECT_EQ(m.value("timing.missed_deadlines", -1.0), 0.0);
    EXPECT_EQ(m.value("timing.skipped_deadlines", -1.0), 0.0);
    const std::vector<Commit> got = commits_of(r.summary);
    EXPECT_EQ(got.size(), want.size()) << "simulation:\n" << show(want) << "over CAN FD:\n" << show(got);
    for (std::size_t i = 0; i < std::min(got.size(), want.size()); ++i) {
      EXPECT_EQ(got[i].from + " -(" + got[i].event + ")-> " + got[i].to,
                want[i].from + " -(" + want[i].event + ")-> " + want[i].to)
          << i;
      // quantized commands move the world a little differently (docs/hil.md, Lockstep):
      // measured, the cube is carried 25 um higher and, lowered at 3.6 mm/s, lands 12 ms
      // later in every session; the commits after the landing move with it
      EXPECT_NEAR(got[i].t, want[i].t, kLockstepCodecShiftS) << i << " " << want[i].event;
      worst_shift = std::max(worst_shift, std::abs(got[i].t - want[i].t));
    }
    const std::string vs_sim =
        first_difference(masked_csv(dir + "/sim/signals.csv", "gt_"), masked_csv(r.dir + "/can/signals.csv", "hil."));
    std::printf("%s against the simulation's signals.csv (the codec's resolution): %s\n", r.dir.c_str(),
                vs_sim.empty() ? "the same bytes" : vs_sim.c_str());
  }
  ASSERT_EQ(runs.size(), 2u);
  const auto a = masked_csv(runs[0].dir + "/can/signals.csv", "hil.");
  const auto b = masked_csv(runs[1].dir + "/can/signals.csv", "hil.");
  EXPECT_GT(a.size(), 100u);
  EXPECT_EQ(first_difference(a, b), "") << "two lockstep sessions, signals.csv";
  const std::string events = slurp(runs[0].dir + "/can/events.jsonl");
  EXPECT_FALSE(events.empty());
  EXPECT_EQ(events, slurp(runs[1].dir + "/can/events.jsonl")) << "two lockstep sessions, events.jsonl";
  std::printf("%s in lockstep over CAN FD: two sessions the same bytes (%zu rows), %zu transitions as in "
              "simulation, largest time difference %.4f s\n",
              scene_name.c_str(), a.size() - 1, want.size(), worst_shift);
}

// the paper's task (sensor-based events: contacts, the lift, the replace)
TEST(CanCli, LockstepAcquireLiftReplaceIsByteIdenticalOverCanFd) {
  REQUIRE_UML();
  expect_lockstep_sessions_byte_identical("acquire_lift_replace.yaml");
}

// event detection on a carried object (slip and contact events within a second)
TEST(CanCli, LockstepCarryIsByteIdenticalOverCanFd) {
  REQUIRE_UML();
  expect_lockstep_sessions_byte_identical("event_detection/carry.yaml");
}

// Phase-relative parts over CAN FD (docs/scene-format.md, "Phase-relative timing"): the
// lift with a knock 0.1 s into Hold, a pull 0.05 s after the first trajectory_done and an
// intruder that starts 0.2 s into Lift. The plant's world learns the anchors from the world
// marks of the commands (CAN FD byte 3), so in lockstep each part starts on the
// simulation's tick: the controller's triggers are the simulation's, the intruder's path
// in the plant's ground truth is the simulation's to the bit, and the knock moves the cube
// as in simulation (to the codec's resolution).
TEST(CanCli, LockstepPhaseRelativePartsStartOnTheSimulationsTicksOverCanFd) {
  REQUIRE_UML();
  const std::string scene = std::string(DEXPHASE_SCENES_DIR) + "/suites/lift.yaml";
  const std::vector<std::string> sets = {
      "--set",
      "disturbances=[{name: knock, type: impulse, impulse: [0, 0.004, 0], at: {phase: Hold, after_s: 0.1}}, "
      "{name: tug, type: pull, force: [0, 0, -0.3], duration: 0.05, at: {event: trajectory_done, after_s: 0.05}}]",
      "--set", "obstacles.intruder.at={phase: Lift, after_s: 0.2}",
      "--set", "obstacles.intruder.waypoints=[{t: 0, position: [-0.12, 0, 0.07]}, {t: 0.4, position: [-0.078, 0, 0.07]}]"};
  const std::string dir = make_dir("lockstep_phase_relative");
  ASSERT_FALSE(dir.empty());
  const double rate = load(scene, 0.0).spec.task.control_rate_hz;
  const int sim_exit = cli_simulation(scene, dir, rate, sets);
  ASSERT_EQ(sim_exit, 0) << slurp(dir + "/sim.log");
  const nlohmann::json sim_summary = read_json(dir + "/sim/summary.json");
  ASSERT_EQ(sim_summary["triggers"].size(), 3u) << sim_summary.dump(1);
  const CliSession r = cli_session(scene, dir, fd_iface(), true, rate, {}, sets, {"--lockstep"},
                                   {"--truth", dir + "/plant_truth.csv"});
  keep(dir);
  ASSERT_TRUE(r.summary.is_object()) << "no summary.json\n" << r.run_log << r.plant_log;
  EXPECT_EQ(r.run_exit, 0);
  EXPECT_EQ(r.plant_exit, 0);
  EXPECT_EQ(r.summary["metrics"].value("hil.lockstep", 0.0), 1.0);
  for (const nlohmann::json& t : sim_summary["triggers"]) EXPECT_TRUE(t.value("started", false)) << t.dump();
  EXPECT_EQ(r.summary["triggers"], sim_summary["triggers"]) << "the controller's triggers are the simulation's";

  // the plant's ground truth against the simulation's gt_* columns, row by row
  const auto sim = masked_csv(dir + "/sim/signals.csv", "\x01");
  const auto truth = masked_csv(dir + "/plant_truth.csv", "\x01");
  ASSERT_GT(truth.size(), 100u);
  auto column = [](const std::vector<std::vector<std::string>>& rows, const std::string& name) {
    const auto it = std::find(rows[0].begin(), rows[0].end(), name);
    return it == rows[0].end() ? -1 : static_cast<int>(it - rows[0].begin());
  };
  const int sx = column(sim, "gt_obstacle.intruder.x"), tx = column(truth, "gt_obstacle.intruder.x");
  const int sy = column(sim, "gt_object.object.y"), ty = column(truth, "gt_object.object.y");
  ASSERT_TRUE(sx >= 0 && tx >= 0 && sy >= 0 && ty >= 0) << "gt_obstacle.intruder.x and gt_object.object.y";
  // the ground truth's t is the simulation's tick time (the plant steps no tick after the
  // task's last command): the rows of the same t compared
  std::map<std::string, std::size_t> sim_row;
  for (std::size_t k = 1; k < sim.size(); ++k) sim_row[sim[k][0]] = k;
  EXPECT_GE(truth.size() + 1, sim.size()) << "a ground-truth row per tick";
  int moving = 0;
  std::size_t compared = 0, last = 0;
  for (std::size_t k = 1; k < truth.size(); ++k) {
    const auto it = sim_row.find(truth[k][0]);
    EXPECT_NE(it, sim_row.end()) << "t = " << truth[k][0] << " is a tick of the simulation";
    if (it == sim_row.end()) continue;
    EXPECT_EQ(truth[k][static_cast<std::size_t>(tx)], sim[it->second][static_cast<std::size_t>(sx)]) << "t " << truth[k][0];
    ++compared;
    last = it->second;
    if (k > 1 && truth[k][static_cast<std::size_t>(tx)] != truth[k - 1][static_cast<std::size_t>(tx)]) ++moving;
  }
  EXPECT_GT(compared, sim.size() - 3);
  EXPECT_GT(moving, 100) << "the intruder moved in the plant's world";
  const double sim_y = std::atof(sim[last][static_cast<std::size_t>(sy)].c_str());
  const double can_y = std::atof(truth.back()[static_cast<std::size_t>(ty)].c_str());
  EXPECT_GT(sim_y, 2e-5) << "the knock moves the cube sideways in simulation";
  EXPECT_NEAR(can_y, sim_y, 0.2 * sim_y) << "and in the plant's world";
  std::printf("phase-relative parts over CAN FD in lockstep: the simulation's 3 triggers; the intruder's path "
              "the simulation's in %zu rows (%d moving); the knock's sideways shift %.2f um (simulation %.2f um)\n",
              compared, moving, 1e6 * can_y, 1e6 * sim_y);
}

// The shipped suites against plants over CAN FD (docs/suites.md, "Against a plant"):
// `dexphase suite SUITE --backend can --iface vcan0,vcan2 --fd --jobs 2` runs each case
// against its own `dexphase plant` in lockstep, a bus per job slot, and gives the
// simulation's verdicts: every case the same status, every check the same expectation and
// verdict. (Not the same detail: the commands cross the bus in fixed point, so the values a
// check finds differ in their last digits; the differing details are counted and printed.)
std::string fd_iface2() { return env("DEXPHASE_CAN_FD_IFACE2") ? env("DEXPHASE_CAN_FD_IFACE2") : "vcan2"; }

void expect_suite_verdicts_over_can_fd(const std::string& name) {
  const std::string file = std::string(DEXPHASE_SCENES_DIR) + "/suites/" + name + ".suite.yaml";
  const std::string dir = make_dir("suite_" + name);
  ASSERT_FALSE(dir.empty());
  const int sim_exit = wait_child(start_cli({"suite", file, "--jobs", "1", "--out", dir + "/sim"}, dir + "/sim.log"), 900);
  const auto t0 = std::chrono::steady_clock::now();
  const int can_exit = wait_child(start_cli({"suite", file, "--backend", "can", "--iface", fd_iface() + "," + fd_iface2(),
                                             "--fd", "--jobs", "2", "--out", dir + "/can"},
                                            dir + "/can.log"),
                                  1500);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  keep(dir);  // the cases' logs (plant.jsonl, plant.log, run.log) into the job folder, whatever follows
  const nlohmann::json sim = read_json(dir + "/sim/results.json"), can = read_json(dir + "/can/results.json");
  ASSERT_TRUE(sim.is_object()) << slurp(dir + "/sim.log");
  ASSERT_TRUE(can.is_object()) << slurp(dir + "/can.log");
  EXPECT_EQ(can_exit, sim_exit) << slurp(dir + "/can.log");
  EXPECT_EQ(can.value("backend", ""), "can");
  std::map<std::string, nlohmann::json> by_name;
  for (const nlohmann::json& c : can["cases"]) by_name[c.value("name", "")] = c;
  ASSERT_EQ(by_name.size(), sim["cases"].size());
  int passed = 0, checks = 0, details = 0;
  for (const nlohmann::json& c : sim["cases"]) {
    const std::string n = c.value("name", "");
    ASSERT_TRUE(by_name.count(n)) << n << " did not run over CAN";
    const nlohmann::json& d = by_name[n];
    EXPECT_EQ(d.value("status", ""), c.value("status", "?")) << n << "\nsimulation: " << c.dump(1) << "\nCAN: " << d.dump(1);
    ASSERT_EQ(d["checks"].size(), c["checks"].size()) << n;
    for (std::size_t i = 0; i < c["checks"].size(); ++i) {
      const nlohmann::json &a = c["checks"][i], &b = d["checks"][i];
      EXPECT_EQ(b.value("expectation", ""), a.value("expectation", "?")) << n;
      EXPECT_EQ(b.value("ok", !a.value("ok", false)), a.value("ok", false))
          << n << ": " << a.value("expectation", "") << "\nsimulation: " << a.dump() << "\nCAN: " << b.dump();
      ++checks;
      if (b.value("detail", "") != a.value("detail", "")) ++details;
    }
    const nlohmann::json summary = read_json(d.value("run_dir", "") + "/summary.json");
    EXPECT_EQ(summary.value("backend", ""), "can") << n;
    EXPECT_EQ(summary["metrics"].value("hil.lockstep", 0.0), 1.0) << n;
    if (c.value("status", "") == "pass") ++passed;
  }
  std::printf("%s suite over CAN FD: %zu cases, %d pass in both, %d checks with the simulation's verdicts (%d "
              "details differ in their values); %.1f s for the CAN run (2 jobs)\n",
              name.c_str(), sim["cases"].size(), passed, checks, details, wall);
}

TEST(CanCli, ObstacleSuiteGivesTheSimulationsVerdictsOverCanFd) {
  REQUIRE_UML();
  expect_suite_verdicts_over_can_fd("obstacles");
}

TEST(CanCli, ConstraintSuiteGivesTheSimulationsVerdictsOverCanFd) {
  REQUIRE_UML();
  expect_suite_verdicts_over_can_fd("constraints");
}

// A CAN fault through the command line: the reason of the safe-phase entry in events.jsonl,
// summary.json's session_reason and the session log is the CAN bridge's own.
void expect_fault_reason(const CliSession& r, const std::string& reason) {
  ASSERT_TRUE(r.summary.is_object()) << "no summary.json";
  EXPECT_EQ(r.run_exit, 1);
  EXPECT_EQ(r.summary.value("outcome", ""), "aborted");
  EXPECT_NE(r.summary.value("session_reason", "").find(reason), std::string::npos) << r.summary.dump(1);
  bool safe = false;
  for (const nlohmann::json& e : read_jsonl(r.dir + "/can/events.jsonl"))
    if (e.value("kind", "") == "safe_phase") {
      safe = true;
      EXPECT_NE(e["reason"].is_string() ? e["reason"].get<std::string>().find(reason) : std::string::npos,
                std::string::npos)
          << e.dump();
    }
  EXPECT_TRUE(safe) << "a safe_phase record in events.jsonl";
  bool logged = false;
  const std::vector<nlohmann::json> log = read_jsonl(r.dir + "/can/session.jsonl");
  for (const nlohmann::json& e : log)
    if (e.value("kind", "") == "session" && e.value("state", "") == "fault" && e["reason"].is_string() &&
        e["reason"].get<std::string>().find(reason) != std::string::npos)
      logged = true;
  EXPECT_TRUE(logged) << "a session line {state: fault, reason} in session.jsonl";
  ASSERT_FALSE(log.empty());
  EXPECT_NE(log.back().value("reason", "").find(reason), std::string::npos) << log.back().dump();
}

// grasp_cube.yaml through the command line over CAN FD at 100 Hz; `inject` runs once the
// controller logged 30 rows (0.3 s into the task)
CliSession cli_fault_session(const std::string& name, const std::string& iface, std::function<void()> inject) {
  const std::string dir = make_dir(name);
  EXPECT_FALSE(dir.empty());
  return cli_session(std::string(DEXPHASE_SCENES_DIR) + "/grasp_cube.yaml", dir, iface, true, kTestRateHz,
                     [&](const std::string& d) {
                       for (int i = 0; i < 3000 && csv_rows(d + "/can/signals.csv") < 30; ++i)
                         std::this_thread::sleep_for(10ms);
                       inject();
                     });
}

TEST(CanCli, InterfaceDownIsTheSafePhaseReason) {
  REQUIRE_UML();
  const std::string iface = fd_iface();
  const CliSession r = cli_fault_session("down", iface, [&] { set_link(iface, false); });
  set_link(iface, true);
  expect_fault_reason(r, "CAN interface went down: " + iface);
}

TEST(CanCli, BusOffIsTheSafePhaseReason) {
  REQUIRE_UML();
  const std::string iface = fd_iface();
  const CliSession r = cli_fault_session("busoff", iface, [&] {
    SocketOptions so;
    so.iface = iface;
    so.fd = true;
    CanSocket s(so);
    canfd_frame e{};
    e.len = CAN_ERR_DLC;
    e.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
    s.write(e);
  });
  expect_fault_reason(r, "bus-off on CAN interface " + iface);
  ASSERT_TRUE(r.summary.is_object());
  EXPECT_EQ(r.summary["metrics"].value("can.errors_bus_off", -1.0), 1.0);
  EXPECT_EQ(r.summary["metrics"].value("can.error_frames", -1.0), 1.0);
}

// The joint positions of a run's first signals.csv row (the q.* columns, as written).
std::vector<std::string> first_q(const std::string& csv) {
  std::ifstream in(csv);
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  auto split = [](const std::string& line) {
    std::vector<std::string> out;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) out.push_back(cell);
    return out;
  };
  const std::vector<std::string> h = split(header), r = split(row);
  std::vector<std::string> q;
  for (std::size_t i = 0; i < h.size() && i < r.size(); ++i)
    if (h[i].rfind("q.", 0) == 0) q.push_back(r[i]);
  return q;
}

// One CAN plant (no --once), two controllers after each other: each session starts from the
// scene's initial state (its first frame is the simulation's first) and succeeds; the plant
// rebuilt its world once.
TEST(CanCli, EverySessionStartsFromTheInitialState) {
  REQUIRE_UML();
  const std::string scene = std::string(DEXPHASE_SCENES_DIR) + "/grasp_cube.yaml";
  const std::string dir = make_dir("restart");
  ASSERT_FALSE(dir.empty());
  const std::string rate = fixed_rate(kTestRateHz);
  ASSERT_EQ(cli_simulation(scene, dir, kTestRateHz), 0) << slurp(dir + "/sim.log");
  const std::vector<std::string> q0 = first_q(dir + "/sim/signals.csv");
  ASSERT_FALSE(q0.empty());
  const pid_t plant = start_cli({"plant", scene, "--transport", "can", "--iface", fd_iface(), "--fd", "--rate", rate,
                                 "--lockstep", "--command-timeout", kCliStateTimeout, "--max-duration", "600", "--log",
                                 dir + "/plant.jsonl"},
                                dir + "/plant.log");
  for (int k = 1; k <= 2; ++k) {
    const std::string out = dir + "/can" + std::to_string(k);
    const pid_t run = start_cli({"run", scene, "--backend", "can", "--iface", fd_iface(), "--fd", "--rate", rate,
                                 "--state-timeout", kCliStateTimeout, "--out", out},
                                out + ".log");
    EXPECT_EQ(wait_child(run, 300), 0) << slurp(out + ".log");
    EXPECT_EQ(read_json(out + "/summary.json").value("outcome", ""), "success") << slurp(out + ".log");
    // equal to the CAN FD resolution of q (1e-6 rad); the first session ends with the
    // fingers closed on the cube, 0.13 rad and more from where they start
    const std::vector<std::string> q = first_q(out + "/signals.csv");
    ASSERT_EQ(q.size(), q0.size());
    for (std::size_t j = 0; j < q.size(); ++j)
      EXPECT_NEAR(std::stod(q[j]), std::stod(q0[j]), 1e-6) << "session " << k << " starts from the initial state";
  }
  ::kill(plant, SIGINT);
  EXPECT_EQ(wait_child(plant, 10), 0);
  const std::string plant_log = slurp(dir + "/plant.log");
  keep(dir);
  EXPECT_NE(plant_log.find("2 session(s)"), std::string::npos) << plant_log;
  EXPECT_NE(plant_log.find("world restarted 1 time(s)"), std::string::npos) << plant_log;
}

}  // namespace
