// CAN bridge benchmark: encode and decode cost per frame (goal under 100 ns) against a
// memcpy of the same frame measured in the same run, and the bus-load table of the default
// hands (two, three and four fingers) on classic CAN and CAN FD at 333 Hz, 500 Hz and 1 kHz.
//
//   build/bin/can_bench                 the table, the per-frame figures, then Google Benchmark
//   build/bin/can_bench --table-only    the two tables only
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>
#include <utility>

#include "dexphase/bridge/can/auth.hpp"
#include "dexphase/bridge/can/bus_load.hpp"
#include "dexphase/bridge/can/codec.hpp"

namespace {

using namespace dexphase;
using namespace dexphase::bridge::can;

control::HandModel hand(const char* name) {
  return control::HandModel::from_urdf_file(std::string(DEXPHASE_SCENES_DIR) + "/hands/" + name + ".urdf");
}

// the scenes' 4 kHz skin accelerometer: 4 samples a tick at 1 kHz control, 8 at 500 Hz, 12 at 333 Hz
control::SensorLayout sensors(const control::HandModel& h, double rate_hz = 1000.0) {
  control::SensorLayout l;
  l.dof = h.dof();
  l.fingers = static_cast<int>(h.fingers().size());
  l.skin_samples_per_tick = static_cast<int>(std::lround(4000.0 / rate_hz));
  return l;
}

struct Fixture {
  control::HandModel model = hand("two_finger");
  control::SensorLayout sl = sensors(model);
  BusLayout fd = BusLayout::of(model, sl, BusKind::kFd);
  BusLayout classic = BusLayout::of(model, sl, BusKind::kClassic);
  control::SensorFrame frame, out;
  control::HandCommand cmd, cmd_out;
  CodecCounters c;
  Fixture() {
    frame.resize(sl);
    out.resize(sl);
    cmd.resize(model.dof());
    cmd_out.resize(model.dof());
    for (int i = 0; i < model.dof(); ++i) {
      frame.q[i] = 0.1 * i;
      frame.qd[i] = -0.2 * i;
      frame.tau[i] = 0.01 * i;
      cmd.q_des[i] = 0.3;
      cmd.kp[i] = 2.0;
      cmd.kd[i] = 0.05;
    }
    frame.tip_force.setConstant(0.5);
    frame.skin_accel.setConstant(1.5);
    frame.stress_rate.setConstant(10.0);
  }
};

Fixture& fx() {
  static Fixture f;
  return f;
}

// --- manual timing for the ratio table: best of 7 runs, ns per call ---
double ns_per(const std::function<void()>& body, int iterations = 200000) {
  double best = 1e30;
  for (int run = 0; run < 7; ++run) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < iterations; ++i) body();
    const auto t1 = std::chrono::steady_clock::now();
    best = std::min(best, std::chrono::duration<double, std::nano>(t1 - t0).count() / iterations);
  }
  return best;
}

void print_bus_table() {
  const BitTiming t;
  std::printf("Bus load (worst-case stuffing, interframe space; 1 Mbit/s nominal, CAN FD data 5 Mbit/s, "
              "ceiling 70%%; heartbeats and hellos included; a 4 kHz skin: 12, 10, 8, 4 samples a tick; frames, "
              "us/cycle and max rate at 1 kHz; + auth: with the hand's key)\n");
  std::printf("%-14s %-18s %7s %12s %9s %9s %9s %9s %12s\n", "hand", "bus", "frames", "us/cycle", "333 Hz", "400 Hz",
              "500 Hz", "1 kHz", "max rate");
  for (const char* name : {"two_finger", "three_finger", "four_finger"}) {
    const control::HandModel h = hand(name);
    for (const auto& [k, secured] : {std::pair{BusKind::kClassic, false}, std::pair{BusKind::kFd, false},
                                     std::pair{BusKind::kClassic, true}, std::pair{BusKind::kFd, true}}) {
      // each rate with its own skin samples per tick (CAN FD state frames carry them); with
      // a key the AUTH companions and the CAN FD commands' freshness and MAC
      const BusLayout b = BusLayout::of(h, sensors(h), k, secured);
      const BusLoad l333 = bus_load(BusLayout::of(h, sensors(h, 333.0), k, secured), t, 333.0),
                    l400 = bus_load(BusLayout::of(h, sensors(h, 400.0), k, secured), t, 400.0),
                    l500 = bus_load(BusLayout::of(h, sensors(h, 500.0), k, secured), t, 500.0), l1k = bus_load(b, t, 1000.0);
      auto cell = [](const BusLoad& l) {
        static char buf[5][16];
        static int i = 0;
        char* s = buf[i++ % 5];
        std::snprintf(s, 16, "%.1f%%%s", 100.0 * l.load, l.fits() ? "" : "!");
        return s;
      };
      const std::string bus = std::string(to_string(k)) + (secured ? " + auth" : "");
      std::printf("%-14s %-18s %7d %12.1f %9s %9s %9s %9s %9.0f Hz\n", name, bus.c_str(), l1k.frames_per_cycle,
                  l1k.cycle_time_s * 1e6, cell(l333), cell(l400), cell(l500), cell(l1k), l1k.max_rate_hz);
    }
  }
  std::printf("(! above the ceiling: refused at session start)\n\n");
}

void print_codec_table() {
  Fixture& f = fx();
  canfd_frame a[16], b[16];
  std::memset(a, 0, sizeof a);
  std::memset(b, 0, sizeof b);
  // the baseline: copying one frame
  const double copy = ns_per([&] {
    std::memcpy(&b[0], &a[0], sizeof(canfd_frame));
    benchmark::DoNotOptimize(b);
    benchmark::ClobberMemory();
  });
  std::uint8_t seq = 0;
  StateMeta meta;
  std::uint8_t s = 0;
  const int fd_state = encode_state(f.fd, 0, f.frame, 1, 0, NodeState::kActive, a, f.c);
  canfd_frame fd_state_frame = a[0];
  encode_command(f.fd, 0, f.cmd, 1, a, f.c);
  canfd_frame fd_cmd_frame = a[0];
  const int classic_state = encode_state(f.classic, 0, f.frame, 1, 0, NodeState::kActive, a, f.c);
  canfd_frame classic_state_frames[16];
  std::memcpy(classic_state_frames, a, sizeof a);
  const int classic_cmd = encode_command(f.classic, 0, f.cmd, 1, a, f.c);
  canfd_frame classic_cmd_frames[16];
  std::memcpy(classic_cmd_frames, a, sizeof a);

  struct Row {
    const char* name;
    double ns;
    int frames;
  } rows[] = {
      {"encode state, CAN FD", ns_per([&] { benchmark::DoNotOptimize(encode_state(f.fd, 0, f.frame, ++seq, 0, NodeState::kActive, b, f.c)); benchmark::ClobberMemory(); }), fd_state},
      {"decode state, CAN FD", ns_per([&] { benchmark::DoNotOptimize(decode_state(f.fd, fd_state_frame, f.out, meta, f.c)); benchmark::ClobberMemory(); }), 1},
      {"encode command, CAN FD", ns_per([&] { benchmark::DoNotOptimize(encode_command(f.fd, 0, f.cmd, ++seq, b, f.c)); benchmark::ClobberMemory(); }), 1},
      {"decode command, CAN FD", ns_per([&] { benchmark::DoNotOptimize(decode_command(f.fd, fd_cmd_frame, f.cmd_out, s, f.c)); benchmark::ClobberMemory(); }), 1},
      {"encode state, classic (node)", ns_per([&] { benchmark::DoNotOptimize(encode_state(f.classic, 0, f.frame, ++seq, 0, NodeState::kActive, b, f.c)); benchmark::ClobberMemory(); }), classic_state},
      {"decode state, classic (node)", ns_per([&] { for (int i = 0; i < classic_state; ++i) benchmark::DoNotOptimize(decode_state(f.classic, classic_state_frames[i], f.out, meta, f.c)); benchmark::ClobberMemory(); }), classic_state},
      {"encode command, classic (node)", ns_per([&] { benchmark::DoNotOptimize(encode_command(f.classic, 0, f.cmd, ++seq, b, f.c)); benchmark::ClobberMemory(); }), classic_cmd},
      {"decode command, classic (node)", ns_per([&] { for (int i = 0; i < classic_cmd; ++i) benchmark::DoNotOptimize(decode_command(f.classic, classic_cmd_frames[i], f.cmd_out, s, f.c)); benchmark::ClobberMemory(); }), classic_cmd},
  };
  // authentication: the CMAC of a CAN FD command (protect) and its check (MAC and freshness)
  Authenticator tx(parse_key_text("000102030405060708090a0b0c0d0e0f", "bench")),
      rx(parse_key_text("000102030405060708090a0b0c0d0e0f", "bench"));
  const BusLayout fds = BusLayout::of(f.model, f.sl, BusKind::kFd, true);
  canfd_frame sec{};
  encode_command(fds, 0, f.cmd, 1, &sec, f.c);
  const int at = fds.command_auth_at(0);
  std::uint64_t clock_us = freshness_clock_us();
  const double protect_ns = ns_per([&] { tx.protect_inline(sec, at, ++clock_us); benchmark::ClobberMemory(); }, 50000);
  const double check_ns = ns_per([&] {
    tx.protect_inline(sec, at, ++clock_us);
    benchmark::DoNotOptimize(rx.check_inline(sec, at, clock_us));
    benchmark::ClobberMemory();
  }, 50000) - protect_ns;
  std::printf("Codec cost per frame, two-finger hand (goal < 100 ns), against memcpy of one frame (%.1f ns) in this run\n",
              copy);
  std::printf("%-32s %10s %8s %12s\n", "", "ns/frame", "frames", "x memcpy");
  for (const Row& r : rows)
    std::printf("%-32s %10.1f %8d %12.1f\n", r.name, r.ns / r.frames, r.frames, r.ns / r.frames / copy);
  std::printf("%-32s %10.1f %8d %12.1f\n", "protect command, CAN FD (CMAC)", protect_ns, 1, protect_ns / copy);
  std::printf("%-32s %10.1f %8d %12.1f\n", "check command, CAN FD (CMAC)", check_ns, 1, check_ns / copy);
  std::printf("\n");
}

// --- Google Benchmark (the same calls) ---
void BM_Memcpy(benchmark::State& st) {
  canfd_frame a{}, b{};
  for (auto _ : st) {
    std::memcpy(&b, &a, sizeof a);
    benchmark::DoNotOptimize(b);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_Memcpy);

void BM_EncodeStateFd(benchmark::State& st) {
  Fixture& f = fx();
  canfd_frame out[4];
  std::uint8_t seq = 0;
  for (auto _ : st) benchmark::DoNotOptimize(encode_state(f.fd, 0, f.frame, ++seq, 0, NodeState::kActive, out, f.c));
}
BENCHMARK(BM_EncodeStateFd);

void BM_DecodeStateFd(benchmark::State& st) {
  Fixture& f = fx();
  canfd_frame in[4];
  encode_state(f.fd, 0, f.frame, 1, 0, NodeState::kActive, in, f.c);
  StateMeta m;
  for (auto _ : st) benchmark::DoNotOptimize(decode_state(f.fd, in[0], f.out, m, f.c));
}
BENCHMARK(BM_DecodeStateFd);

void BM_EncodeCommandFd(benchmark::State& st) {
  Fixture& f = fx();
  canfd_frame out[4];
  std::uint8_t seq = 0;
  for (auto _ : st) benchmark::DoNotOptimize(encode_command(f.fd, 0, f.cmd, ++seq, out, f.c));
}
BENCHMARK(BM_EncodeCommandFd);

void BM_DecodeCommandFd(benchmark::State& st) {
  Fixture& f = fx();
  canfd_frame in[4];
  encode_command(f.fd, 0, f.cmd, 1, in, f.c);
  std::uint8_t s;
  for (auto _ : st) benchmark::DoNotOptimize(decode_command(f.fd, in[0], f.cmd_out, s, f.c));
}
BENCHMARK(BM_DecodeCommandFd);

}  // namespace

int main(int argc, char** argv) {
  print_bus_table();
  bool table_only = false;
  for (int i = 1; i < argc; ++i) table_only = table_only || std::string(argv[i]) == "--table-only";
  print_codec_table();
  if (table_only) return 0;
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
