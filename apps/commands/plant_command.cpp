// `dexphase plant SCENE [--set PATH=VALUE]... --transport dds|can [--domain N] [--iface IFACE
// --fd] [--rate HZ] [--realtime] [--lockstep]`: the scene's Bullet world as a real-time
// plant serving the hand over the bus the backend table names (backends/run_plant.cpp,
// docs/hil.md, docs/can-protocol.md).
//
// Exit codes: 0 the plant ended normally (the controller ended the session with --once, an
// operator stop, --max-duration); 1 its watchdog or --max-refused refused commands ended the
// session (--once), or the bus could not be used; 2 bad input (arguments, a scene with
// errors, a rate the bus or the scene cannot run).
#include <memory>

#include "command.hpp"
#include "backends/backends.hpp"
#include "backends/run_can.hpp"

namespace dexphase::apps {

namespace {

// the first words of `dexphase plant --help`
constexpr const char* kHelp =
    "Run the scene's Bullet world as a real-time plant serving the hand over a bus (docs/hil.md)";

void add_plant_options(CLI::App& sub, PlantArgs& args) {
  add_scene_args(sub, args.scene);
  sub.add_option("--transport", args.transport, "Bus: dds (docs/hil.md) or can (SocketCAN, docs/can-protocol.md)")
      ->default_val("dds")
      ->check(CLI::IsMember(plant_backend_names()));
  sub.add_option("--iface", args.iface, "transport can: the SocketCAN interface")->default_val("vcan0");
  sub.add_flag("--fd", args.fd, "transport can: CAN FD frames (64-byte payloads); default classic CAN (8 bytes)");
  add_can_key_option(sub, args.can_key, "transport can: ");
  sub.add_option("--rate", args.rate_hz,
                 "Control rate in Hz (default: the task's control_rate_hz); the controller must run the same")
      ->check(CLI::PositiveNumber);
  sub.add_flag("--lockstep", args.lockstep,
               "Step the world once per controller tick, by the commands' sequence numbers (the controller's "
               "ticks pace the world; for machines that stall, e.g. a virtual one)");
  add_dds_options(sub, args.dds, "transport dds: ");
  sub.add_flag("--realtime", args.realtime, "SCHED_FIFO and mlockall (a warning when not permitted)");
  sub.add_flag("--once", args.once, "End after the first session");
  sub.add_option("--fallback", args.fallback, "What the hand does when commands stop: hold or relax")
      ->default_val("hold")
      ->check(CLI::IsMember({"hold", "relax"}));
  sub.add_option("--command-timeout", args.command_timeout_s, "Watchdog: longest time without a command (s)")
      ->default_val(0.05)
      ->check(CLI::PositiveNumber);
  sub.add_option("--fallback-hold", args.fallback_hold_s, "With --once: time in the fallback before ending (s)")
      ->default_val(0.5);
  sub.add_option("--max-duration", args.max_duration_s, "End after this much wall time in any case (s)");
  sub.add_option("--max-refused", args.max_refused,
                 "Consecutive refused commands (wrong session, stale sequence, non-finite or out-of-range "
                 "values) that put the hand into its fallback and end the session; 0: never")
      ->default_val(50);
  sub.add_option("--log", args.log, "Session log (JSON lines)");
  sub.add_option("--truth", args.truth,
                 "Write the world's ground truth (the gt_* columns of dexphase run, a row per step while "
                 "active) to this CSV file")
      ->type_name("FILE.csv");
}

}  // namespace

Command add_plant_command(CLI::App& app) {
  return add_command(app, "plant", kHelp, add_plant_options, run_plant);
}


}  // namespace dexphase::apps
