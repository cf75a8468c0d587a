// The DDS bridge's timing, against baselines measured in the same run.
//
// 1. Round trip: DdsHand::write(command) -> a pong process (DdsPlantLink) -> the state
//    that echoes the command's sequence back in the controller process. What is timed:
//    from just before DdsHand::write (encode + dds_write on the calling thread; no thread
//    hand-off) to the arrival of the echoing state in DdsHand's listener (its receive
//    stamp, DdsHand::received_at(), Cyclone's receive thread): the same interval a HIL
//    session records as its command -> state round trip. The pong answers from its
//    listener (DdsPlantLink::set_command_hook, on Cyclone's receive thread: take_command +
//    publish_state), as ddsperf's pong does and as an event-driven driver would; a driver
//    that answers on its own clock adds up to one period. A second row adds the wake-up
//    of the thread that waits for the state (futex) and reads it.
//    Baseline: `ddsperf ping` / `ddsperf pong` (listener mode, keep-last 1) on another
//    domain with samples of the same size, both on the shipped loopback configuration,
//    best-effort (-u, the streams' QoS) and reliable (ddsperf's default); ddsperf's
//    round trip is from its ping's write (time stamp in the sample) to its ping listener's
//    receipt of the pong's echo: per round trip two listener wake-ups, as ours. ddsperf
//    prints half of that interval (a one-way estimate); the bench doubles it and checks the
//    factor against ddsperf's echo count (its pings go back to back). The ratio is the
//    bridge's median over the median of the best-effort ddsperf per-second medians, taken
//    between the bridge's blocks. Both run with the normal scheduler.
//    Also counted: heap allocations on the writing thread in all the bridge's writes
//    (cross-process: serialisation, Cyclone's write and send path).
// 2. Timing of a 1 kHz session against the bare machine: a bare loop (clock_nanosleep on
//    absolute deadlines, no work: what cyclictest measures) at the same priority for the
//    same duration, in a thread of its own alongside the session (--baseline-first: before
//    it), and the grasp_cube task held for --session-s seconds at 1 kHz by the controller
//    (DdsHand + hil::ControllerSession) in this process against the Bullet plant
//    (DdsPlantServer) in a child process, all with SCHED_FIFO 80 and mlockall when
//    permitted (Cyclone's threads at 79). One table: share of cycles on time, p50/p99/max
//    wake latency and period jitter of each loop, its involuntary context switches and
//    page faults, the machine's CPU use in each phase (/proc/stat, with steal), and the
//    ratio of each loop's on-time share to the bare loop's.
//
//    With DDS Security (docs/hil.md): the same round trip with the streams' protection
//    ENCRYPT, SIGN and NONE (authentication and access control only; identities made at run time by scripts/make-lab-identities.sh in a
//    temporary directory, or the plant/ and controller/ of --security-ids DIR, which must
//    allow domain D+4), each rig on its own domain, blocks alternating with the plain one;
//    the ratio of the medians to the plain round trip and the writing thread's allocations.
//
// Usage: dds_bench [--samples N] [--session-s S] [--no-session] [--no-round-trip] [--baseline-first] [--domain D]
//                  [--security-ids DIR|none]
// Not part of ctest (shared, noisy machines).
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "dexphase/bridge/dds/codec.hpp"
#include "dexphase/bridge/dds/dds_hand.hpp"
#include "dexphase/bridge/dds/dds_plant_server.hpp"
#include "dexphase/control/spec/scene_loader.hpp"
#include "dexphase/hil/controller_session.hpp"
#include "dexphase/hil/rt_loop.hpp"
#include "dexphase/sim/sim_hand.hpp"
#include "dexphase/sim/world.hpp"
#include "support/alloc_counter.hpp"

namespace {

using namespace dexphase;
using std::chrono::nanoseconds;

const std::string kLoopback = std::string("file://") + DEXPHASE_DDS_LOOPBACK_CONFIG_FILE;

control::SensorLayout grasp_layout() {
  control::SensorLayout l;
  l.dof = 4;
  l.fingers = 2;
  l.skin_samples_per_tick = 4;
  return l;
}

// the pong side: answers every command from its listener (Cyclone's receive thread),
// until killed
struct Pong {
  bridge::dds::DdsPlantLink* link = nullptr;
  control::HandCommand cmd;
  control::SensorFrame frame;
};

void answer(void* arg) {
  auto* p = static_cast<Pong*>(arg);
  if (p->link->take_command(p->cmd)) {
    p->frame.stamp = hil::monotonic_now();  // when the pong had it (CLOCK_MONOTONIC is system-wide)
    p->frame.sequence = p->cmd.sequence;
    p->link->publish_state(p->frame, p->cmd.sequence, control::HandState::kActive);
  }
}

[[noreturn]] void pong(int domain, const std::string& security_dir) {
  bridge::dds::DdsOptions o;
  o.domain = domain;
  o.config = kLoopback;
  o.security_dir = security_dir;
  bridge::dds::DdsPlantLink link(o, grasp_layout());
  link.accept_session(1);
  Pong p;
  p.link = &link;
  p.cmd.resize(4);
  p.frame.resize(grasp_layout());
  link.set_command_hook(answer, &p);
  for (;;) pause();
}

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5))];
}

// bridge round trips (us)
// a child of this program in another mode: a fresh process image (Cyclone's threads do not
// survive a fork)
pid_t spawn(const std::vector<std::string>& args) {
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv("/proc/self/exe", argv.data());
    _exit(127);
  }
  return pid;
}

struct RoundTrips {
  std::vector<double> arrival;  // write -> the echo's arrival in the listener (us)
  std::vector<double> read;     // write -> the echo read by the waiting thread (us)
  std::vector<double> call, there, back;  // the write call; write -> the pong has it; -> back here
  std::uint64_t writes = 0, allocations = 0;
};

// A DdsHand here and a pong process on `domain`, both with the identities under
// `security_root` (its controller/ and plant/ directories; empty: no security).
class RoundTripRig {
 public:
  RoundTripRig(int domain, const std::string& security_root) {
    std::vector<std::string> args = {"dds_bench", "--pong", std::to_string(domain)};
    if (!security_root.empty()) args.push_back(security_root + "/plant");
    child_ = spawn(args);
    bridge::dds::DdsOptions o;
    o.domain = domain;
    o.config = kLoopback;
    if (!security_root.empty()) o.security_dir = security_root + "/controller";
    hand_ = std::make_unique<bridge::dds::DdsHand>(o, grasp_layout());
    hand_->activate_without_handshake(1);
    cmd_.resize(4);
    frame_.resize(grasp_layout());
    // until the pong answers (discovery; with security, authentication and key exchange too)
    for (int i = 0; i < 500; ++i) {
      cmd_.sequence = 1;
      const std::uint64_t seen = hand_->states_received();
      hand_->write(cmd_);
      if (hand_->wait_for_state(seen, std::chrono::milliseconds(20))) break;
    }
    hand_->read(frame_);
    RoundTrips warm_up;
    block(200, warm_up);
  }
  ~RoundTripRig() {
    hand_.reset();
    kill(child_, SIGKILL);
    waitpid(child_, nullptr, 0);
  }
  // n round trips, one after the other, added to `rt`
  void block(int n, RoundTrips& rt) {
    for (int i = 0; i < n; ++i) {
      cmd_.sequence = ++seq_;
      const std::uint64_t seen = hand_->states_received();
      const nanoseconds t0 = hil::monotonic_now();
      {
        testing::CountAllocations count;
        hand_->write(cmd_);
        rt.allocations += count.count();
        ++rt.writes;
      }
      const nanoseconds tw = hil::monotonic_now();
      bool got = false;
      for (int tries = 0; tries < 100 && !got; ++tries) {
        hand_->wait_for_state(seen, std::chrono::milliseconds(100));
        got = hand_->read(frame_) && hand_->echoed_command_sequence() == cmd_.sequence;
      }
      const nanoseconds t2 = hil::monotonic_now();
      if (!got) continue;
      rt.arrival.push_back(static_cast<double>((hand_->received_at() - t0).count()) * 1e-3);
      rt.read.push_back(static_cast<double>((t2 - t0).count()) * 1e-3);
      rt.call.push_back(static_cast<double>((tw - t0).count()) * 1e-3);
      rt.there.push_back(static_cast<double>((frame_.stamp - t0).count()) * 1e-3);
      rt.back.push_back(static_cast<double>((hand_->received_at() - frame_.stamp).count()) * 1e-3);
    }
  }

 private:
  pid_t child_ = 0;
  std::unique_ptr<bridge::dds::DdsHand> hand_;
  control::HandCommand cmd_;
  control::SensorFrame frame_;
  std::uint64_t seq_ = 1;
};

// One set of identities: what the governance protects with, where the files are.
struct SecurityVariant {
  std::string name;  // e.g. "ENCRYPT"
  std::string root;  // its plant/ and controller/ directories
  RoundTrips rt;
};

// `rounds` blocks of samples / rounds round trips without security, each followed by a
// block as large with each security variant (every rig on a domain of its own, all alive
// at once: the blocks alternate on the same machine), `between()` before each round and
// after the last (the ddsperf baseline, interleaved so that all see the same machine)
RoundTrips bridge_round_trips(int domain, int samples, int rounds, const std::function<void()>& between,
                              std::vector<SecurityVariant>& secure) {
  RoundTrips rt;
  {
    RoundTripRig plain(domain, "");
    std::vector<std::unique_ptr<RoundTripRig>> rigs;
    for (std::size_t k = 0; k < secure.size(); ++k)
      rigs.push_back(std::make_unique<RoundTripRig>(domain + 4 + static_cast<int>(k), secure[k].root));
    const int block = std::max(1, samples / rounds);
    rt.arrival.reserve(static_cast<std::size_t>(samples));
    rt.read.reserve(static_cast<std::size_t>(samples));
    for (int r = 0; r < rounds; ++r) {
      between();
      plain.block(block, rt);
      for (std::size_t k = 0; k < rigs.size(); ++k) rigs[k]->block(block, secure[k].rt);
    }
  }
  between();
  return rt;
}

// Identities for the secure rigs: made with scripts/make-lab-identities.sh (the streams
// ENCRYPT, SIGN and NONE; the rest ENCRYPT) under a temporary directory for domains
// domain+4..6, or the one set under `given` (its plant/ and controller/ must allow domain+4).
std::vector<SecurityVariant> security_variants(int domain, const std::string& given, std::string& made) {
  if (given == "none") return {};
  if (!given.empty()) return {SecurityVariant{"given (" + given + ")", given, {}}};
  char tmpl[] = "/tmp/dds_bench_ids.XXXXXX";
  if (!mkdtemp(tmpl)) return {};
  made = tmpl;
  std::vector<SecurityVariant> v;
  const char* kinds[] = {"ENCRYPT", "SIGN", "NONE"};
  for (int k = 0; k < 3; ++k) {
    const std::string root = made + "/" + kinds[k];
    const std::string cmd = std::string("bash " DEXPHASE_SCENES_DIR "/../scripts/make-lab-identities.sh ") + root +
                            " --domain " + std::to_string(domain + 4 + k) + " --streams " + kinds[k] + " >/dev/null";
    if (std::system(cmd.c_str()) != 0) {
      std::printf("warning: %s failed: no round trip with security\n", cmd.c_str());
      return {};
    }
    v.push_back(SecurityVariant{std::string("streams ") + kinds[k], root, {}});
  }
  return v;
}

// ddsperf's figures, one per second of its ping (the first second skipped).
// `ddsperf ping` prints (t_receipt - t_write) / 2 for each echo: half the round trip, an
// estimate of the one-way latency (ddsperf.c, process_pong: update_roundtrip(..., (tnow -
// source_timestamp) / 2, ...)). The round trip is twice its figures. Its ping writes the
// next ping as soon as the echo arrives, so the count of echoes per second gives the mean
// round trip independently: 1 s / cnt, printed next to 2 x mean as a check of the factor.
struct DdsperfSecond {
  double p50 = 0, p99 = 0, mean = 0;  // round trip (us): twice ddsperf's printed figures
  double per_count = 0;               // 1 s / echoes that second (us)
};

std::vector<DdsperfSecond> ddsperf_seconds(int domain, int size, int seconds, bool best_effort) {
  setenv("CYCLONEDDS_URI", kLoopback.c_str(), 1);
  const std::string d = std::to_string(domain);
  std::fflush(stdout);
  const pid_t pong_pid = fork();
  if (pong_pid == 0) {
    if (FILE* null = std::freopen("/dev/null", "w", stdout)) (void)null;  // its per-second statistics
    if (best_effort)
      execlp("ddsperf", "ddsperf", "-u", "-i", d.c_str(), "pong", static_cast<char*>(nullptr));
    else
      execlp("ddsperf", "ddsperf", "-i", d.c_str(), "pong", static_cast<char*>(nullptr));
    _exit(127);
  }
  const std::string cmd = std::string("ddsperf ") + (best_effort ? "-u " : "") + "-i " + d + " -D " + std::to_string(seconds) + " ping size " + std::to_string(size) +
                          " 2>&1";
  std::vector<DdsperfSecond> out;
  if (FILE* p = popen(cmd.c_str(), "r")) {
    char line[1024];
    int n = 0;
    // "... size 1444 mean 16.161us min 11.005us 50% 15.604us 90% 16.105us 99% 30.006us max 2032.918us cnt 30762"
    while (fgets(line, sizeof line, p)) {
      const char* mean = std::strstr(line, " mean ");
      const char* p50 = std::strstr(line, " 50% ");
      const char* p99 = std::strstr(line, " 99% ");
      const char* cnt = std::strstr(line, " cnt ");
      if (!std::strstr(line, " size ") || !mean || !p50 || !p99 || !cnt || ++n == 1) continue;  // skip the first second
      DdsperfSecond s;
      s.mean = 2.0 * std::atof(mean + 6);
      s.p50 = 2.0 * std::atof(p50 + 5);
      s.p99 = 2.0 * std::atof(p99 + 5);
      const double c = std::atof(cnt + 5);
      s.per_count = c > 0 ? 1e6 / c : std::nan("");
      out.push_back(s);
    }
    pclose(p);
  }
  kill(pong_pid, SIGKILL);
  waitpid(pong_pid, nullptr, 0);
  unsetenv("CYCLONEDDS_URI");
  return out;
}

// one figure of every second
std::vector<double> field(const std::vector<DdsperfSecond>& v, double DdsperfSecond::*figure) {
  std::vector<double> r;
  for (const DdsperfSecond& s : v) r.push_back(s.*figure);
  return r;
}

// --- what the machine and a thread did during a phase
struct CpuTimes {
  unsigned long long user = 0, nice = 0, system = 0, idle = 0, iowait = 0, irq = 0, softirq = 0, steal = 0;
  unsigned long long total() const { return user + nice + system + idle + iowait + irq + softirq + steal; }
};

CpuTimes cpu_times() {
  CpuTimes c;
  if (FILE* f = std::fopen("/proc/stat", "r")) {
    if (std::fscanf(f, "cpu %llu %llu %llu %llu %llu %llu %llu %llu", &c.user, &c.nice, &c.system, &c.idle, &c.iowait,
                    &c.irq, &c.softirq, &c.steal) != 8)
      c = CpuTimes{};
    std::fclose(f);
  }
  return c;
}

// "busy 97 % (steal 0.0 %, iowait 0.1 %), load 3.1" between two snapshots
std::string cpu_use(const CpuTimes& a, const CpuTimes& b) {
  const double all = static_cast<double>(b.total() - a.total());
  if (all <= 0) return "?";
  auto pc = [&](unsigned long long x, unsigned long long y) { return 100.0 * static_cast<double>(y - x) / all; };
  double load = 0;
  if (FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &load) != 1) load = 0;
    std::fclose(f);
  }
  char buf[160];
  std::snprintf(buf, sizeof buf, "busy %.0f %% (steal %.1f %%, iowait %.1f %%), load %.1f", 100.0 - pc(a.idle, b.idle) - pc(a.iowait, b.iowait),
                pc(a.steal, b.steal), pc(a.iowait, b.iowait), load);
  return buf;
}

struct ThreadUsage {
  long nivcsw = 0, minflt = 0, majflt = 0;
};

ThreadUsage thread_usage() {
  rusage u{};
  getrusage(RUSAGE_THREAD, &u);
  return ThreadUsage{u.ru_nivcsw, u.ru_minflt, u.ru_majflt};
}

// one loop's row of the timing table
struct LoopRow {
  std::string name;
  hil::TimingSummary timing;
  ThreadUsage usage;  // during the loop (differences)
  std::string machine;
};

// the row as one line of numbers (the plant child sends its row through a pipe)
std::string encode_row(const hil::TimingSummary& t, const ThreadUsage& u) {
  char buf[512];
  std::snprintf(buf, sizeof buf, "%llu %llu %llu %.9f %.3f %.3f %.3f %.3f %.3f %.3f %.3f %.3f %.3f %ld %ld %ld",
                static_cast<unsigned long long>(t.cycles), static_cast<unsigned long long>(t.missed),
                static_cast<unsigned long long>(t.skipped), t.on_time_share, t.wake_latency.p50, t.wake_latency.p99,
                t.wake_latency.max, t.period_error.p50, t.period_error.p99, t.period_error.max, t.compute.p50,
                t.compute.p99, t.compute.max, u.nivcsw, u.minflt, u.majflt);
  return buf;
}

bool decode_row(const std::string& line, hil::TimingSummary& t, ThreadUsage& u) {
  unsigned long long cycles = 0, missed = 0, skipped = 0;
  const int n = std::sscanf(line.c_str(), "%llu %llu %llu %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %ld %ld %ld", &cycles,
                            &missed, &skipped, &t.on_time_share, &t.wake_latency.p50, &t.wake_latency.p99,
                            &t.wake_latency.max, &t.period_error.p50, &t.period_error.p99, &t.period_error.max,
                            &t.compute.p50, &t.compute.p99, &t.compute.max, &u.nivcsw, &u.minflt, &u.majflt);
  t.cycles = cycles;
  t.missed = missed;
  t.skipped = skipped;
  return n == 16;
}

void print_table(const std::vector<LoopRow>& rows, double seconds, double rate) {
  std::printf("\n%.0f s at %.0f Hz, SCHED_FIFO 80 (us)\n", seconds, rate);
  std::printf("%-30s %9s %8s %8s %8s %8s %8s %8s %8s %8s %7s %7s\n", "loop", "on time", "wake p50", "p99", "max",
              "jit p50", "p99", "max", "comp p99", "vs bare", "invcsw", "minflt");
  const double bare = rows.empty() ? 1.0 : rows[0].timing.on_time_share;
  for (const LoopRow& r : rows) {
    const hil::TimingSummary& t = r.timing;
    std::printf("%-30s %8.3f%% %8.1f %8.1f %8.1f %8.1f %8.1f %8.1f %8.1f %8.4f %7ld %7ld\n", r.name.c_str(),
                100.0 * t.on_time_share, t.wake_latency.p50, t.wake_latency.p99, t.wake_latency.max, t.period_error.p50,
                t.period_error.p99, t.period_error.max, t.compute.p99, bare > 0 ? t.on_time_share / bare : 0.0,
                r.usage.nivcsw, r.usage.minflt);
  }
  for (const LoopRow& r : rows)
    std::printf("  %s: %llu cycles, missed %llu (skipped %llu); machine: %s\n", r.name.c_str(),
                static_cast<unsigned long long>(r.timing.cycles), static_cast<unsigned long long>(r.timing.missed),
                static_cast<unsigned long long>(r.timing.skipped), r.machine.c_str());
}

// the bare loop: absolute 1 kHz deadlines, no work, SCHED_FIFO at `priority` (cyclictest's
// measurement); on time = woke before the next deadline, as for the session's loops
LoopRow bare_loop(double seconds, double rate, int priority) {
  LoopRow row;
  row.name = "bare clock_nanosleep loop";
  std::thread t([&] {
    const std::string w = hil::apply_realtime(hil::RtOptions{true, priority});
    if (!w.empty()) std::printf("warning: bare loop: %s\n", w.c_str());
    const nanoseconds period(std::llround(1e9 / rate));
    const auto n = static_cast<std::uint64_t>(std::llround(seconds * rate));
    hil::TimingStats stats(period, static_cast<std::size_t>(n) + 16);
    hil::PeriodicClock clock(period);
    clock.start(hil::monotonic_now() + period);
    std::uint64_t skipped_seen = 0;
    const CpuTimes c0 = cpu_times();
    const ThreadUsage u0 = thread_usage();
    while (stats.cycles() < n) {
      const nanoseconds deadline = clock.wait();
      if (clock.skipped() != skipped_seen) {
        stats.add_skipped(clock.skipped() - skipped_seen);
        skipped_seen = clock.skipped();
      }
      hil::CycleTiming ct;
      ct.deadline = deadline;
      ct.woke = clock.woke();
      ct.done = hil::monotonic_now();
      stats.record(ct);
    }
    const ThreadUsage u1 = thread_usage();
    row.machine = cpu_use(c0, cpu_times());
    row.usage = ThreadUsage{u1.nivcsw - u0.nivcsw, u1.minflt - u0.minflt, u1.majflt - u0.majflt};
    row.timing = stats.summary();
  });
  t.join();
  return row;
}

control::LoadedScene held_scene(double seconds) {
  control::LoadOptions lo;
  lo.overrides = {{"task.phases.Hold.timeout_s", std::to_string(seconds)}, {"duration_s", std::to_string(seconds + 5)}};
  return control::load_scene_file(DEXPHASE_SCENES_DIR "/grasp_cube.yaml", lo);
}

// the plant child: the Bullet world served over DDS; its row goes to `fd`
int plant_main(int domain, double seconds, int fd) {
  control::LoadedScene scene = held_scene(seconds);
  if (!scene.ok()) return 1;
  bridge::dds::DdsOptions dds;
  dds.domain = domain;
  dds.config = kLoopback;
  const double rate = scene.spec.task.control_rate_hz;
  // before any DDS thread: Cyclone's threads then run one step below (thread_priority auto)
  const std::string w = hil::apply_realtime(hil::RtOptions{true, 80});
  sim::World world(scene.spec, *scene.hand);
  sim::SimHand hand(world);
  hil::PlantOptions po;
  po.rate_hz = rate;
  po.once = true;
  po.pause_until_first_command = true;
  po.command_timeout = std::chrono::milliseconds(100);
  po.max_duration_s = seconds + 30;
  hil::PlantResult r;
  ThreadUsage u0, u1;
  bool first = true;
  CpuTimes c0, c1;
  {
    bridge::dds::DdsPlantServer server(hand, hil::make_hello(hil::Role::kPlant, "bench plant", *scene.hand, hand.layout(), rate),
                                       po, dds, nullptr, [&] {
                                         if (first) {
                                           u0 = thread_usage();
                                           first = false;
                                         }
                                         world.step(hand.command());
                                       });
    c0 = cpu_times();
    r = server.run(nullptr);
    u1 = thread_usage();
    c1 = cpu_times();
  }
  const std::string out = std::string(w.empty() ? "fifo" : "normal") + "\n" + hil::to_string(r.end) + "\n" +
                          encode_row(r.timing, ThreadUsage{u1.nivcsw - u0.nivcsw, u1.minflt - u0.minflt, u1.majflt - u0.majflt}) +
                          "\n" + cpu_use(c0, c1) + "\n";
  if (write(fd, out.data(), out.size()) < 0) return 2;
  return 0;
}

int session(int domain, double seconds, bool baseline_first) {
  control::LoadedScene scene = held_scene(seconds);
  if (!scene.ok()) {
    std::fprintf(stderr, "grasp_cube.yaml does not load\n");
    return 1;
  }
  const double rate = scene.spec.task.control_rate_hz;
  std::vector<LoopRow> rows(1);
  std::thread bare;
  if (baseline_first) {
    std::printf("\nbare loop: %.0f s at %.0f Hz ...\n", seconds, rate);
    std::fflush(stdout);
    rows[0] = bare_loop(seconds, rate, 80);
  } else {
    // alongside the session: both see the same moments of the machine
    bare = std::thread([&] { rows[0] = bare_loop(seconds, rate, 80); });
  }

  bridge::dds::DdsOptions dds;
  dds.domain = domain;
  dds.config = kLoopback;
  hil::RtOptions rt;
  rt.realtime = true;
  int fds[2];
  if (pipe(fds) != 0) return 1;
  std::printf("session: %.0f s at %.0f Hz, plant in another process ...\n", seconds, rate);
  std::fflush(stdout);
  const pid_t child = spawn({"dds_bench", "--plant", std::to_string(domain), std::to_string(seconds),
                             std::to_string(fds[1])});
  close(fds[1]);
  // before any DDS thread: Cyclone's threads then run one step below (thread_priority auto)
  const std::string w = hil::apply_realtime(rt);
  if (!w.empty()) std::printf("warning: %s\n", w.c_str());
  control::SensorLayout layout;
  layout.dof = scene.hand->dof();
  layout.fingers = static_cast<int>(scene.hand->fingers().size());
  layout.skin_samples_per_tick = static_cast<int>(std::lround(scene.spec.sensors.skin_accel_rate_hz / rate));
  control::ExecutiveOptions eo;
  eo.gravity_B = scene.spec.hand.base.isometry().linear().transpose() * scene.spec.physics.gravity;
  control::Executive exec(scene.spec.task, *scene.hand, layout, control::Registry::builtin(), eo);
  hil::ControllerResult r;
  ThreadUsage u0, u1;
  CpuTimes c0, c1;
  {
    bridge::dds::DdsHand hand(dds, layout);
    hil::ControllerOptions co;
    co.duration_s = seconds + 5;
    co.state_timeout = std::chrono::milliseconds(100);
    hil::ControllerSession s(hand, exec, hil::make_hello(hil::Role::kController, "bench controller", *scene.hand, layout, rate),
                             co, nullptr);
    std::uint64_t ticks = 0;
    s.on_tick([&](nanoseconds, const hil::TimingStats&) {
      if (++ticks == 1) {
        u0 = thread_usage();
        c0 = cpu_times();
      }
    });
    r = s.run(nullptr);
    u1 = thread_usage();
    c1 = cpu_times();
  }
  if (bare.joinable()) bare.join();
  // back to the normal scheduler for the rest
  sched_param sp{};
  sched_setscheduler(0, SCHED_OTHER, &sp);
  std::string plant_out;
  char buf[4096];
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;) plant_out.append(buf, static_cast<std::size_t>(n));
  close(fds[0]);
  waitpid(child, nullptr, 0);

  LoopRow ctl;
  ctl.name = std::string("controller (DdsHand") + (w.empty() ? ")" : ", normal sched)");
  ctl.timing = r.timing;
  ctl.usage = ThreadUsage{u1.nivcsw - u0.nivcsw, u1.minflt - u0.minflt, u1.majflt - u0.majflt};
  ctl.machine = cpu_use(c0, c1);
  rows.push_back(ctl);
  // the plant's lines: scheduling, ending, its row, the machine
  std::vector<std::string> lines;
  for (std::size_t a = 0, b; (b = plant_out.find('\n', a)) != std::string::npos; a = b + 1)
    lines.push_back(plant_out.substr(a, b - a));
  LoopRow pl;
  pl.name = "plant (other process)";
  if (lines.size() >= 4 && decode_row(lines[2], pl.timing, pl.usage)) {
    if (lines[0] != "fifo") pl.name += ", normal sched";
    pl.machine = lines[3] + "; " + lines[1];
    rows.push_back(pl);
  } else {
    std::printf("the plant sent no timing (%s)\n", plant_out.c_str());
  }
  std::printf("\nsession: %s, task %s, %.1f s; command->state round trip p50 %.1f us, p99 %.1f us\n",
              hil::to_string(r.end), exec.outcome_name().c_str(), r.session_s, r.timing.round_trip.p50,
              r.timing.round_trip.p99);
  print_table(rows, seconds, rate);
  std::printf("goal: 99.9 %% of cycles on time -> controller %.3f %%, plant %.3f %%, bare loop %.3f %%\n",
              100.0 * r.timing.on_time_share, rows.size() > 2 ? 100.0 * rows[2].timing.on_time_share : 0.0,
              100.0 * rows[0].timing.on_time_share);
  return r.end == hil::SessionEnd::kTaskEnded ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  int samples = 20000;
  double session_s = 60.0;
  bool run_session = true, run_rtt = true, baseline_first = false;
  int domain = 150;
  std::string security_ids;  // empty: made at run time; "none": no round trip with security
  if ((argc == 3 || argc == 4) && std::string(argv[1]) == "--pong") pong(std::atoi(argv[2]), argc == 4 ? argv[3] : "");
  if (argc == 5 && std::string(argv[1]) == "--plant") return plant_main(std::atoi(argv[2]), std::atof(argv[3]), std::atoi(argv[4]));
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--samples" && i + 1 < argc) samples = std::atoi(argv[++i]);
    else if (a == "--session-s" && i + 1 < argc) session_s = std::atof(argv[++i]);
    else if (a == "--no-session") run_session = false;
    else if (a == "--no-round-trip") run_rtt = false;
    else if (a == "--baseline-first") baseline_first = true;
    else if (a == "--domain" && i + 1 < argc) domain = std::atoi(argv[++i]);
    else if (a == "--security-ids" && i + 1 < argc) security_ids = argv[++i];
    else {
      std::fprintf(stderr, "usage: dds_bench [--samples N] [--session-s S] [--no-session] [--no-round-trip] [--baseline-first] [--domain D] [--security-ids DIR|none]\n");
      return 2;
    }
  }
  if (run_rtt) {
    const int size = static_cast<int>((sizeof(dexphase_msg_HandState) + sizeof(dexphase_msg_HandCommand)) / 2);
    std::printf("round trip on loopback, %d samples (state %zu B, command %zu B; ddsperf size %d B)\n", samples,
                sizeof(dexphase_msg_HandState), sizeof(dexphase_msg_HandCommand), size);
    std::fflush(stdout);
    // ddsperf best-effort interleaved with the bridge's blocks; reliable before and after
    std::string made;
    std::vector<SecurityVariant> secure = security_variants(domain, security_ids, made);
    std::vector<DdsperfSecond> be, rel = ddsperf_seconds(domain + 3, size, 4, false);
    const RoundTrips ours = bridge_round_trips(domain, samples, 5, [&] {
      const std::vector<DdsperfSecond> v = ddsperf_seconds(domain + 1, size, 3, true);
      be.insert(be.end(), v.begin(), v.end());
    }, secure);
    if (!made.empty()) std::filesystem::remove_all(made);
    const std::vector<DdsperfSecond> rel_after = ddsperf_seconds(domain + 3, size, 4, false);
    rel.insert(rel.end(), rel_after.begin(), rel_after.end());
    const double b = median(field(be, &DdsperfSecond::p50)), r = median(field(rel, &DdsperfSecond::p50));
    const double m = median(ours.arrival), be_mean = median(field(be, &DdsperfSecond::mean));
    auto row = [](const char* name, const std::vector<double>& v) {
      std::printf("%-52s %10.1f %10.1f %10.1f\n", name, median(v), percentile(v, 0.99),
                  v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()));
    };
    std::printf("%-52s %10s %10s %10s\n", "round trip (us)", "p50", "p99", "max");
    row("bridge: DdsHand write -> pong -> state arrives", ours.arrival);
    row("bridge: ... -> read by the waiting thread", ours.read);
    row("  of which: the write call (encode, dds_write)", ours.call);
    row("  write -> the pong's listener has the command", ours.there);
    row("  the pong's listener -> our listener has the state", ours.back);
    std::printf("%-52s %10.1f %10.1f %10s   (medians of %zu seconds, interleaved)\n",
                "ddsperf ping/pong, best-effort (-u)", b, median(field(be, &DdsperfSecond::p99)), "-", be.size());
    std::printf("%-52s %10.1f %10.1f %10s   (medians of %zu seconds, before/after)\n", "ddsperf ping/pong, reliable", r,
                median(field(rel, &DdsperfSecond::p99)), "-", rel.size());
    std::printf("ddsperf prints half the round trip; the round trip is twice it. Check, best-effort: mean 2 x %.1f = %.1f us,\n"
                "1 s / echoes per second = %.1f us\n",
                be_mean / 2, be_mean, median(field(be, &DdsperfSecond::per_count)));
    std::printf("ratio bridge / ddsperf best-effort (round-trip medians): %.2f   (goal: within 1.5); / reliable: %.2f\n", m / b,
                m / r);
    std::printf("heap allocations on the writing thread: %llu in %llu bridge writes\n",
                static_cast<unsigned long long>(ours.allocations), static_cast<unsigned long long>(ours.writes));
    if (!secure.empty()) {
      // the same round trip with DDS Security, in blocks alternating with the plain one
      std::printf("\nwith DDS Security (the streams' protection kind; blocks alternating with the rows above)\n");
      std::printf("%-52s %10s %10s %10s\n", "round trip (us)", "p50", "p99", "max");
      for (const SecurityVariant& v : secure) {
        row(("security " + v.name + ": write -> pong -> state arrives").c_str(), v.rt.arrival);
        row("  of which: the write call (encode, protect, dds_write)", v.rt.call);
        row("  write -> the pong's listener has the command", v.rt.there);
        row("  the pong's listener -> our listener has the state", v.rt.back);
      }
      for (const SecurityVariant& v : secure)
        std::printf("ratio security %s / none (round-trip medians): %.2f; heap allocations on the writing thread: %llu "
                    "in %llu writes\n",
                    v.name.c_str(), median(v.rt.arrival) / m, static_cast<unsigned long long>(v.rt.allocations),
                    static_cast<unsigned long long>(v.rt.writes));
    }
  }
  if (!run_session) return 0;
  return session(domain + 2, session_s, baseline_first);
}
