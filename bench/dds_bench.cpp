// The DDS bridge's timing, against Cyclone's own `ddsperf` measured in the same run.
//
// 1. Round trip: DdsHand::write(command) -> a pong process (DdsPlantLink) takes it and
//    publishes a state echoing its sequence -> DdsHand::read() sees the echo. Both sides
//    block (no spinning), as ddsperf's listener mode does. Baseline: `ddsperf ping` /
//    `ddsperf pong` with samples of the same size (the state and command samples are about
//    1.5 kB), on another domain, both on the shipped loopback configuration. Prints the
//    medians and their ratio.
// 2. A session: the grasp_cube task held for --session-s seconds at 1 kHz by the
//    controller (DdsHand + hil::ControllerSession) in this process against the Bullet plant
//    (DdsPlantServer) in a child process, both with SCHED_FIFO when permitted. Prints the
//    share of cycles on time and the p50/p99/max jitter of both loops as tables.
//
// Usage: dds_bench [--samples N] [--session-s S] [--no-session] [--domain D]
// Not part of ctest (shared, noisy machines).
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "dexphase/bridge/dds/codec.hpp"
#include "dexphase/bridge/dds/dds_hand.hpp"
#include "dexphase/bridge/dds/dds_plant_server.hpp"
#include "dexphase/control/scene_loader.hpp"
#include "dexphase/hil/controller_session.hpp"
#include "dexphase/hil/rt_loop.hpp"
#include "dexphase/sim/sim_hand.hpp"
#include "dexphase/sim/world.hpp"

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

// the pong side: echo every command as a state, until killed
[[noreturn]] void pong(int domain) {
  bridge::dds::DdsOptions o;
  o.domain = domain;
  o.config = kLoopback;
  bridge::dds::DdsPlantLink link(o, grasp_layout());
  link.accept_session(1);
  control::HandCommand cmd;
  cmd.resize(4);
  control::SensorFrame frame;
  frame.resize(grasp_layout());
  std::uint64_t seen = 0;
  for (;;) {
    link.wait_for_command(seen, std::chrono::seconds(1));
    seen = link.commands_received();
    if (link.take_command(cmd)) {
      frame.sequence = cmd.sequence;
      link.publish_state(frame, cmd.sequence, control::HandState::kActive);
    }
  }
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

std::vector<double> bridge_round_trips(int domain, int samples) {
  const pid_t child = spawn({"dds_bench", "--pong", std::to_string(domain)});
  bridge::dds::DdsOptions o;
  o.domain = domain;
  o.config = kLoopback;
  std::vector<double> rtt;
  {
    bridge::dds::DdsHand hand(o, grasp_layout());
    hand.activate_without_handshake(1);
    control::HandCommand cmd;
    cmd.resize(4);
    control::SensorFrame frame;
    frame.resize(grasp_layout());
    // until the pong answers (discovery)
    for (int i = 0; i < 500; ++i) {
      cmd.sequence = 1;
      const std::uint64_t seen = hand.states_received();
      hand.write(cmd);
      if (hand.wait_for_state(seen, std::chrono::milliseconds(20))) break;
    }
    hand.read(frame);
    rtt.reserve(static_cast<std::size_t>(samples));
    for (int i = 0; i < samples + 200; ++i) {
      cmd.sequence = static_cast<std::uint64_t>(i + 2);
      const std::uint64_t seen = hand.states_received();
      const nanoseconds t0 = hil::monotonic_now();
      hand.write(cmd);
      bool got = false;
      for (int tries = 0; tries < 100 && !got; ++tries) {
        hand.wait_for_state(seen, std::chrono::milliseconds(100));
        got = hand.read(frame) && hand.echoed_command_sequence() == cmd.sequence;
      }
      const nanoseconds t1 = hil::monotonic_now();
      if (got && i >= 200) rtt.push_back(static_cast<double>((t1 - t0).count()) * 1e-3);  // 200 warm-up
    }
  }
  kill(child, SIGKILL);
  waitpid(child, nullptr, 0);
  return rtt;
}

// ddsperf's per-second medians (us), sample size `size`
std::vector<double> ddsperf_medians(int domain, int size, int seconds) {
  setenv("CYCLONEDDS_URI", kLoopback.c_str(), 1);
  const std::string d = std::to_string(domain);
  const pid_t pong_pid = fork();
  if (pong_pid == 0) {
    execlp("ddsperf", "ddsperf", "-i", d.c_str(), "pong", static_cast<char*>(nullptr));
    _exit(127);
  }
  const std::string cmd = "ddsperf -i " + d + " -D " + std::to_string(seconds) + " ping size " + std::to_string(size) +
                          " 2>&1";
  std::vector<double> medians;
  if (FILE* p = popen(cmd.c_str(), "r")) {
    char line[1024];
    int n = 0;
    while (fgets(line, sizeof line, p)) {
      const char* m = std::strstr(line, " 50% ");
      if (std::strstr(line, " size ") && m && ++n > 1) medians.push_back(std::atof(m + 5));  // skip the first second
    }
    pclose(p);
  }
  kill(pong_pid, SIGKILL);
  waitpid(pong_pid, nullptr, 0);
  unsetenv("CYCLONEDDS_URI");
  return medians;
}

control::LoadedScene held_scene(double seconds) {
  control::LoadOptions lo;
  lo.overrides = {{"task.phases.Hold.timeout_s", std::to_string(seconds)}, {"duration_s", std::to_string(seconds + 5)}};
  return control::load_scene_file(DEXPHASE_SCENES_DIR "/grasp_cube.yaml", lo);
}

// the plant child: the Bullet world served over DDS; its timing table goes to `fd`
int plant_main(int domain, double seconds, int fd) {
  control::LoadedScene scene = held_scene(seconds);
  if (!scene.ok()) return 1;
  bridge::dds::DdsOptions dds;
  dds.domain = domain;
  dds.config = kLoopback;
  dds.stream_deadline = std::chrono::milliseconds(100);
  const double rate = scene.spec.task.control_rate_hz;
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
  {
    bridge::dds::DdsPlantServer server(hand, hil::make_hello(hil::Role::kPlant, "bench plant", *scene.hand, hand.layout(), rate),
                                       po, dds, nullptr, [&] { world.step(hand.command()); });
    r = server.run(nullptr);
  }
  const std::string out = "plant (another process" + std::string(w.empty() ? ", SCHED_FIFO" : ", normal scheduler") +
                          "): " + hil::to_string(r.end) + "\n" + r.timing.table();
  if (write(fd, out.data(), out.size()) < 0) return 2;
  return 0;
}

int session(int domain, double seconds) {
  control::LoadedScene scene = held_scene(seconds);
  if (!scene.ok()) {
    std::fprintf(stderr, "grasp_cube.yaml does not load\n");
    return 1;
  }
  bridge::dds::DdsOptions dds;
  dds.domain = domain;
  dds.config = kLoopback;
  dds.stream_deadline = std::chrono::milliseconds(100);
  const double rate = scene.spec.task.control_rate_hz;
  hil::RtOptions rt;
  rt.realtime = true;
  int fds[2];
  if (pipe(fds) != 0) return 1;
  const pid_t child = spawn({"dds_bench", "--plant", std::to_string(domain), std::to_string(seconds),
                             std::to_string(fds[1])});
  close(fds[1]);
  const std::string w = hil::apply_realtime(rt);
  if (!w.empty()) std::printf("warning: %s\n", w.c_str());
  control::SensorLayout layout;
  layout.dof = scene.hand->dof();
  layout.fingers = static_cast<int>(scene.hand->fingers().size());
  layout.skin_samples_per_tick = static_cast<int>(std::lround(scene.spec.sensors.skin_accel_rate_hz / rate));
  control::ExecutiveOptions eo;
  eo.gravity_B = scene.spec.hand.base.isometry().linear().transpose() * scene.spec.physics.gravity_m_per_s2;
  control::Executive exec(scene.spec.task, *scene.hand, layout, control::Registry::builtin(), eo);
  hil::ControllerResult r;
  {
    bridge::dds::DdsHand hand(dds, layout);
    hil::ControllerOptions co;
    co.duration_s = seconds + 5;
    co.state_timeout = std::chrono::milliseconds(100);
    hil::ControllerSession s(hand, exec, hil::make_hello(hil::Role::kController, "bench controller", *scene.hand, layout, rate),
                             co, nullptr);
    r = s.run(nullptr);
  }
  std::string plant_out;
  char buf[4096];
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;) plant_out.append(buf, static_cast<std::size_t>(n));
  close(fds[0]);
  waitpid(child, nullptr, 0);
  std::printf("\n%.0f s session at %.0f Hz, plant in another process (%s)\n", r.session_s, rate,
              hil::to_string(r.end));
  std::printf("controller (this process%s): task %s\n%s", w.empty() ? ", SCHED_FIFO" : ", normal scheduler",
              exec.outcome_name().c_str(), r.timing.table().c_str());
  std::printf("%s", plant_out.c_str());
  std::printf("goal: 99.9 %% of cycles on time -> controller %.3f %%\n", 100.0 * r.timing.on_time_share);
  return r.end == hil::SessionEnd::kTaskEnded ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  int samples = 20000;
  double session_s = 60.0;
  bool run_session = true;
  int domain = 150;
  if (argc == 3 && std::string(argv[1]) == "--pong") pong(std::atoi(argv[2]));
  if (argc == 5 && std::string(argv[1]) == "--plant") return plant_main(std::atoi(argv[2]), std::atof(argv[3]), std::atoi(argv[4]));
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--samples" && i + 1 < argc) samples = std::atoi(argv[++i]);
    else if (a == "--session-s" && i + 1 < argc) session_s = std::atof(argv[++i]);
    else if (a == "--no-session") run_session = false;
    else if (a == "--domain" && i + 1 < argc) domain = std::atoi(argv[++i]);
    else {
      std::fprintf(stderr, "usage: dds_bench [--samples N] [--session-s S] [--no-session] [--domain D]\n");
      return 2;
    }
  }
  const int size = static_cast<int>((sizeof(dexphase_msg_HandState) + sizeof(dexphase_msg_HandCommand)) / 2);
  std::printf("round trip on loopback, %d samples (state %zu B, command %zu B; ddsperf size %d B)\n", samples,
              sizeof(dexphase_msg_HandState), sizeof(dexphase_msg_HandCommand), size);
  const std::vector<double> base = ddsperf_medians(domain + 1, size, 6);
  const std::vector<double> ours = bridge_round_trips(domain, samples);
  const std::vector<double> base_after = ddsperf_medians(domain + 1, size, 6);
  std::vector<double> all_base = base;
  all_base.insert(all_base.end(), base_after.begin(), base_after.end());
  const double b = median(all_base), m = median(ours);
  std::printf("%-44s %10s %10s %10s\n", "(us)", "p50", "p99", "max");
  std::printf("%-44s %10.1f %10.1f %10.1f\n", "bridge: DdsHand write -> pong -> read", m, percentile(ours, 0.99),
              ours.empty() ? 0.0 : *std::max_element(ours.begin(), ours.end()));
  std::printf("%-44s %10.1f %10s %10s   (median of %zu per-second medians, before and after)\n", "ddsperf ping/pong", b,
              "-", "-", all_base.size());
  std::printf("ratio bridge / ddsperf (medians): %.2f   (goal: within 1.5)\n", m / b);
  if (!run_session) return 0;
  return session(domain + 2, session_s);
}
