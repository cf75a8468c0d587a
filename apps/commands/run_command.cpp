// `dexphase run SCENE [--set PATH=VALUE]... [--seed N] [--duration S] [--out DIR]
// [--backend sim|dds|can]`: run the scene's task in closed loop against the hand the
// backend names (backends/backends.hpp): the Bullet world in this process (run_sim.cpp) or
// whatever hand answers on a bus (run_hil.hpp), and write DIR/summary.json,
// DIR/events.jsonl and DIR/signals.csv (docs/outputs.md).
//
// Exit codes: 0 the task ended in success; 1 it ended in failure or was aborted (its
// duration ran out, the safe phase, a fault), or the outputs could not be written; 2 bad
// input; 130 stopped by SIGINT or SIGTERM.
#include <iostream>
#include <limits>
#include <memory>

#include "command.hpp"
#include "backends/backends.hpp"
#include "backends/run_can.hpp"
#include "lab/run_report.hpp"

namespace dexphase::apps {
namespace {

// the first words of `dexphase run --help`
constexpr const char* kHelp =
    "Run the scene's task in closed loop (the Bullet world) and write summary.json, events.jsonl and "
    "signals.csv; exit 0 on success, 1 on failure or abort, 2 on bad input";

// the longest --duration: a day
constexpr double kMaxDurationS = 86400.0;

int run(const RunRequest& args) {
  const Backend* backend = find_run_backend(args.backend);
  if (!backend) {
    std::cerr << "dexphase run: error: " << unknown_backend("--backend", args.backend, run_backend_names()) << "\n";
    return kExitBadInput;
  }
  return backend->run(args);
}

void add_run_options(CLI::App& sub, RunRequest& args) {
  add_scene_args(sub, args.scene);
  sub.add_option("--seed", args.seed, "Physics and sensor-noise seed (default: the scene's physics.seed)")
      ->check(whole_number_in(0, std::numeric_limits<std::uint64_t>::max()));
  sub.add_option("--duration", args.duration_s, "Longest simulated time in s (default: the scene's duration_s)")
      ->check(number_in(0.0, kMaxDurationS, true, "s"));
  sub.add_option("--out", args.out, "Output folder (default: runs/<scene>-<YYYYmmdd-HHMMSS>)");
  sub.add_option("--backend", args.backend,
                 "Where the hand is: sim (the Bullet world), dds (whatever hand answers on the DDS bus: a "
                 "`dexphase plant` process or a hand's driver; docs/hil.md) or can (the same over SocketCAN, "
                 "--iface, --fd, --rate; docs/can-protocol.md)")
      ->default_val("sim")
      ->check(CLI::IsMember(run_backend_names()));
  add_signal_options(sub, args.signals);
  add_hil_options(sub, args.hil);
  add_can_key_option(sub, args.hil.can_key, "backend can: ");
}

}  // namespace

Command add_run_command(CLI::App& app) {
  return add_command(app, "run", kHelp, add_run_options, run);
}


}  // namespace dexphase::apps
