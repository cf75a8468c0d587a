// `dexphase plant SCENE [--set PATH=VALUE]... --transport dds [--domain N] [--realtime]`:
// the scene's Bullet world as a real-time plant, paced by the wall clock, serving the hand
// over a bus exactly where a hand's driver would sit (docs/hil.md).
//
// Exit codes: 0 the plant ended normally (the controller ended the session with --once, an
// operator stop, --max-duration); 1 its watchdog ended the session (--once), or DDS could
// not start; 2 bad input (arguments, a scene with errors, a transport that is not built).
#include <unistd.h>

#include <cmath>
#include <iostream>
#include <memory>

#include "command.hpp"
#include "dexphase/bridge/dds/dds_plant_server.hpp"
#include "dexphase/hil/operator_stop.hpp"
#include "dexphase/hil/rt_loop.hpp"
#include "dexphase/hil/session_log.hpp"
#include "dexphase/sim/sim_hand.hpp"
#include "dexphase/sim/world.hpp"

namespace dexphase::apps {
namespace {

struct PlantArgs {
  SceneArgs scene;
  std::string transport = "dds";
  int domain = 0;
  std::string prefix = "dexphase/hand";
  std::string dds_config;
  bool realtime = false;
  bool once = false;
  std::string fallback = "hold";
  double command_timeout_s = 0.05;
  double fallback_hold_s = 0.5;
  double max_duration_s = 0.0;
  std::string log;
};

int run_plant(const PlantArgs& args) {
  if (args.transport != "dds") {
    std::cerr << "dexphase plant: error: transport " << args.transport << " is not built yet (available: dds)\n";
    return kExitBadInput;
  }
  std::optional<control::LoadedScene> scene = load_checked_scene(args.scene, std::cerr);
  if (!scene) return kExitBadInput;
  if (!scene->hand) {
    std::cerr << "dexphase plant: error: " << args.scene.file << ": the scene has no hand model\n";
    return kExitBadInput;
  }
  std::unique_ptr<sim::World> world;
  try {
    world = std::make_unique<sim::World>(scene->spec, *scene->hand);
  } catch (const std::invalid_argument& e) {
    std::cerr << "dexphase plant: error: " << args.scene.file << ": " << e.what() << "\n";
    return kExitBadInput;
  }
  sim::SimHand hand(*world);
  const double rate = scene->spec.task.control_rate_hz;
  hil::Hello hello = hil::make_hello(hil::Role::kPlant,
                                     "plant " + scene->spec.name + " (pid " + std::to_string(getpid()) + ")",
                                     *scene->hand, hand.layout(), rate);

  hil::PlantOptions options;
  options.rate_hz = rate;
  options.once = args.once;
  options.fallback = args.fallback == "relax" ? hil::Fallback::kRelax : hil::Fallback::kHold;
  options.command_timeout = std::chrono::nanoseconds(std::llround(args.command_timeout_s * 1e9));
  options.fallback_hold_s = args.fallback_hold_s;
  options.max_duration_s = args.max_duration_s;
  options.pause_until_first_command = true;
  // real-time set-up before any DDS thread starts, so that they inherit it
  if (args.realtime) {
    const std::string warning = hil::apply_realtime(hil::RtOptions{true, 80});
    if (!warning.empty()) std::cerr << "dexphase plant: warning: " << warning << "\n";
  }

  bridge::dds::DdsOptions dds;
  dds.domain = args.domain;
  dds.prefix = args.prefix;
  if (!args.dds_config.empty()) dds.config = "file://" + args.dds_config;
  dds.stream_deadline = options.command_timeout;

  hil::SessionLog log;
  if (!args.log.empty()) log.open(args.log);
  const std::atomic<bool>& stop = hil::install_operator_stop();
  std::unique_ptr<bridge::dds::DdsPlantServer> server;
  try {
    server = std::make_unique<bridge::dds::DdsPlantServer>(hand, hello, options, dds, args.log.empty() ? nullptr : &log,
                                                           [&] { world->step(hand.command()); });
  } catch (const std::runtime_error& e) {
    std::cerr << "dexphase plant: error: DDS: " << e.what() << "\n";
    return kExitFailure;
  }
  std::cout << "plant " << scene->spec.name << ": serving hand " << scene->hand->name() << " ("
            << scene->hand->hash() << ") on DDS domain " << args.domain << ", " << rate << " Hz" << std::endl;
  const hil::PlantResult result = server->run(&stop);
  server.reset();
  log.close(result.reason, "\"end\":\"" + std::string(hil::to_string(result.end)) + "\",\"sessions\":" +
                               std::to_string(result.sessions) + ",\"refused\":" + std::to_string(result.refused) +
                               ",\"watchdog_latency_s\":" + std::to_string(result.watchdog_latency_s));
  std::cout << "plant ended: " << hil::to_string(result.end) << " (" << result.reason << "), " << result.sessions
            << " session(s), " << result.refused << " refused\n"
            << result.timing.table();
  std::cout.flush();
  return result.end == hil::PlantEnd::kWatchdog ? kExitFailure : kExitOk;
}

}  // namespace

Command add_plant_command(CLI::App& app) {
  auto args = std::make_shared<PlantArgs>();
  CLI::App* sub = app.add_subcommand(
      "plant", "Run the scene's Bullet world as a real-time plant serving the hand over a bus (docs/hil.md)");
  add_scene_args(*sub, args->scene);
  sub->add_option("--transport", args->transport, "Bus: dds (can is to come)")->default_val("dds");
  sub->add_option("--domain", args->domain, "DDS domain id")->default_val(0)->check(CLI::Range(0, 232));
  sub->add_option("--prefix", args->prefix, "DDS topic prefix")->default_val("dexphase/hand");
  sub->add_option("--dds-config", args->dds_config,
                  "Cyclone DDS configuration file (default: CYCLONEDDS_URI, else the loopback configuration)");
  sub->add_flag("--realtime", args->realtime, "SCHED_FIFO and mlockall (a warning when not permitted)");
  sub->add_flag("--once", args->once, "End after the first session");
  sub->add_option("--fallback", args->fallback, "What the hand does when commands stop: hold or relax")
      ->default_val("hold")
      ->check(CLI::IsMember({"hold", "relax"}));
  sub->add_option("--command-timeout", args->command_timeout_s, "Watchdog: longest time without a command (s)")
      ->default_val(0.05)
      ->check(CLI::PositiveNumber);
  sub->add_option("--fallback-hold", args->fallback_hold_s, "With --once: time in the fallback before ending (s)")
      ->default_val(0.5);
  sub->add_option("--max-duration", args->max_duration_s, "End after this much wall time in any case (s)");
  sub->add_option("--log", args->log, "Session log (JSON lines)");
  return {sub, [args]() { return run_plant(*args); }};
}

}  // namespace dexphase::apps
