// `dexphase plant SCENE [--set PATH=VALUE]... --transport dds|can [--domain N] [--iface IFACE
// --fd] [--rate HZ] [--realtime] [--lockstep]`: the scene's Bullet world as a real-time
// plant, paced by the wall clock, serving the hand over a bus exactly where a hand's driver
// would sit (docs/hil.md, docs/can-protocol.md). Every session starts from the scene's
// initial state: an activation after the first rebuilds the world.
//
// Exit codes: 0 the plant ended normally (the controller ended the session with --once, an
// operator stop, --max-duration); 1 its watchdog or --max-refused refused commands ended the
// session (--once), or the bus
// could not be used; 2 bad input (arguments, a scene with errors, a rate the bus or the
// scene cannot run).
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>

#include "command.hpp"
#include "backends/dds_args.hpp"
#include "backends/run_can.hpp"
#include "dexphase/bridge/can/can_plant_link.hpp"
#include "dexphase/bridge/dds/dds_plant_server.hpp"
#include "dexphase/hil/operator_stop.hpp"
#include "dexphase/hil/rt_loop.hpp"
#include "dexphase/hil/session_log.hpp"
#include "dexphase/sim/sim_hand.hpp"
#include "dexphase/sim/world.hpp"

namespace dexphase::apps {
namespace {

// The scene's world and its SimHand behind one HandBackend that outlives both: restart()
// rebuilds them from the scene's initial state (a new session), advance() steps the world
// one control period under the hand's command.
class ScenePlant : public control::HandBackend {
 public:
  ScenePlant(const control::SceneSpec& spec, const control::HandModel& model, bool lockstep)
      : spec_(spec), model_(model), lockstep_(lockstep) {
    build();
  }

  // not realtime: a world that has not moved is already in its initial state
  void restart() {
    if (world_->ticks() == 0) return;
    hand_.reset();
    world_.reset();
    build();
    ++restarts_;
  }
  // One control period under the last command. With lockstep one period per controller
  // tick instead (the controller's clock paces the world, as in a simulation run): none
  // until a new command came, one per command sequence number since the last step when this
  // cycle came late and the link kept only the newest command (at most kMaxCatchUp); while
  // the hand is not active, one per cycle (its fallback runs on the plant's clock).
  void advance() {
    int steps = 1;
    if (lockstep_ && hand_->state() == control::HandState::kActive) {
      const std::uint64_t seq = hand_->command().sequence;
      if (seq == stepped_) return;
      if (stepped_ != 0 && seq > stepped_) steps = static_cast<int>(std::min<std::uint64_t>(seq - stepped_, kMaxCatchUp));
      stepped_ = seq;
    }
    for (int i = 0; i < steps; ++i) world_->step(hand_->command());
  }
  int restarts() const { return restarts_; }

  control::SensorLayout layout() const override { return hand_->layout(); }
  bool activate(std::string* why) override { return hand_->activate(why); }
  void deactivate() override { hand_->deactivate(); }
  std::string fault_reason() const override { return hand_->fault_reason(); }
  control::HandState state() const override { return hand_->state(); }
  bool read(control::SensorFrame& out) override { return hand_->read(out); }
  bool write(const control::HandCommand& cmd) override { return hand_->write(cmd); }

 private:
  void build() {
    world_ = std::make_unique<sim::World>(spec_, model_);
    hand_ = std::make_unique<sim::SimHand>(*world_);
    stepped_ = 0;
  }

  static constexpr std::uint64_t kMaxCatchUp = 8;
  const control::SceneSpec& spec_;
  const control::HandModel& model_;
  bool lockstep_;
  std::unique_ptr<sim::World> world_;
  std::unique_ptr<sim::SimHand> hand_;
  std::uint64_t stepped_ = 0;
  int restarts_ = 0;
};

struct PlantArgs {
  SceneArgs scene;
  std::string transport = "dds";
  std::string iface = "vcan0";
  bool fd = false;
  std::string can_key;
  double rate_hz = 0.0;
  bool lockstep = false;
  DdsArgs dds;
  bool realtime = false;
  bool once = false;
  std::string fallback = "hold";
  double command_timeout_s = 0.05;
  double fallback_hold_s = 0.5;
  double max_duration_s = 0.0;
  std::uint64_t max_refused = 50;
  std::string log;
};

int run_plant(const PlantArgs& args) {
  if (args.transport == "dds") {
    // DDS Security's files first: nothing starts with an identity that cannot load
    const std::string problem = dds_security_problem(args.dds);
    if (!problem.empty()) {
      std::cerr << problem << "\n";
      return kExitBadInput;
    }
  }
  std::optional<control::LoadedScene> scene = load_checked_scene(args.scene, std::cerr);
  if (!scene) return kExitBadInput;
  if (!scene->hand) {
    std::cerr << "dexphase plant: error: " << args.scene.file << ": the scene has no hand model\n";
    return kExitBadInput;
  }
  if (args.rate_hz > 0) scene->spec.task.control_rate_hz = args.rate_hz;
  std::unique_ptr<ScenePlant> plant;
  try {
    plant = std::make_unique<ScenePlant>(scene->spec, *scene->hand, args.lockstep);
  } catch (const std::invalid_argument& e) {
    std::cerr << "dexphase plant: error: " << args.scene.file << ": " << e.what() << "\n";
    return kExitBadInput;
  }
  const double rate = scene->spec.task.control_rate_hz;
  const control::SensorLayout layout = plant->layout();
  hil::Hello hello = hil::make_hello(hil::Role::kPlant,
                                     "plant " + scene->spec.name + " (pid " + std::to_string(getpid()) + ")",
                                     *scene->hand, layout, rate);

  hil::PlantOptions options;
  options.rate_hz = rate;
  options.once = args.once;
  options.fallback = args.fallback == "relax" ? hil::Fallback::kRelax : hil::Fallback::kHold;
  options.command_timeout = std::chrono::nanoseconds(std::llround(args.command_timeout_s * 1e9));
  options.fallback_hold_s = args.fallback_hold_s;
  options.max_duration_s = args.max_duration_s;
  options.pause_until_first_command = true;
  options.command_limits = control::CommandLimits::of(*scene->hand);
  options.joint_names = scene->hand->dof_names();
  options.max_refused = args.max_refused;
  // every session from the scene's initial state
  options.on_activate = [&] { plant->restart(); };

  // the CAN bus first: its budget and interface are checked before anything starts
  bridge::can::CanOptions can;
  std::unique_ptr<bridge::can::CanPlantLink> can_link;
  if (args.transport == "can") {
    can.socket.iface = args.iface;
    can.socket.fd = args.fd;
    can.liveliness_timeout = std::max<std::chrono::nanoseconds>(std::chrono::milliseconds(150),
                                                                 2 * options.command_timeout);
    if (!load_can_key(args.can_key, "dexphase plant", args.iface, can.key, std::cerr)) return kExitBadInput;
    const bridge::can::BusLayout bus = bridge::can::BusLayout::of(
        *scene->hand, layout, args.fd ? bridge::can::BusKind::kFd : bridge::can::BusKind::kClassic, !can.key.empty());
    const std::string refusal = can_budget_refusal(scene->spec, bus, can, rate);
    if (!refusal.empty()) {
      std::cerr << "dexphase plant: error: " << refusal << "\n";
      return kExitBadInput;
    }
    const std::string problem = can_interface_problem(args.iface, args.fd);
    if (!problem.empty()) {
      std::cerr << "dexphase plant: error: " << problem << "\n";
      return kExitFailure;
    }
  }
  // real-time set-up before any bus thread starts, so that they inherit it
  if (args.realtime) {
    const std::string warning = hil::apply_realtime(hil::RtOptions{true, 80});
    if (!warning.empty()) std::cerr << "dexphase plant: warning: " << warning << "\n";
  }

  hil::SessionLog log;
  if (!args.log.empty()) log.open(args.log);
  hil::SessionLog* log_ptr = args.log.empty() ? nullptr : &log;
  const std::atomic<bool>& stop = hil::install_operator_stop();
  auto advance = [&] { plant->advance(); };
  hil::PlantResult result;
  if (args.transport == "can") {
    try {
      can_link = std::make_unique<bridge::can::CanPlantLink>(*scene->hand, layout, can);
    } catch (const std::exception& e) {
      std::cerr << "dexphase plant: error: " << e.what() << "\n";
      return kExitFailure;
    }
    hil::PlantSession session(*can_link, *plant, hello, options, log_ptr, advance);
    std::cout << "plant " << scene->spec.name << ": serving hand " << scene->hand->name() << " ("
              << scene->hand->hash() << ") on " << bridge::can::to_string(can_link->bus().kind) << " " << args.iface
              << ", " << rate << " Hz, "
              << (can.key.empty() ? std::string("unauthenticated")
                                  : std::string("authenticated (") + can_link->stats().authentication + ")")
              << std::endl;
    result = session.run(&stop);
  } else {
    const bridge::dds::DdsOptions dds = dds_options(args.dds);
    std::unique_ptr<bridge::dds::DdsPlantServer> server;
    try {
      server = std::make_unique<bridge::dds::DdsPlantServer>(*plant, hello, options, dds, log_ptr, advance);
    } catch (const std::runtime_error& e) {
      std::cerr << "dexphase plant: error: DDS: " << e.what() << "\n";
      return kExitFailure;
    }
    std::cout << "plant " << scene->spec.name << ": serving hand " << scene->hand->name() << " ("
              << scene->hand->hash() << ") on DDS domain " << args.dds.domain << ", " << rate << " Hz" << std::endl;
    result = server->run(&stop);
  }
  log.close(result.reason, "\"end\":\"" + std::string(hil::to_string(result.end)) + "\",\"sessions\":" +
                               std::to_string(result.sessions) + ",\"refused\":" + std::to_string(result.refused) +
                               ",\"restarts\":" + std::to_string(plant->restarts()) +
                               ",\"watchdog_latency_s\":" + std::to_string(result.watchdog_latency_s) +
                               ",\"commands_applied\":" + std::to_string(result.commands.applied()) +
                               ",\"commands_refused\":{" + result.commands.counts_json() + "}" +
                               (can_link ? ",\"can\":{\"rejects\":" + std::to_string(can_link->stats().rejects) +
                                               ",\"error_frames\":" + std::to_string(can_link->stats().error_frames) +
                                               "," + can_link->stats().auth_json() + "}"
                                         : std::string()));
  std::cout << "plant ended: " << hil::to_string(result.end) << " (" << result.reason << "), " << result.sessions
            << " session(s), " << result.refused << " refused, world restarted " << plant->restarts() << " time(s)";
  if (can_link) {
    const bridge::can::CanStats& st = can_link->stats();
    if (st.authentication)
      std::cout << ", CAN frames refused " << st.auth.refused() << " (bad MAC " << st.auth.bad_mac << ", replay "
                << st.auth.replay << ", missing MAC " << st.auth.missing << ")";
    else
      std::cout << ", CAN unauthenticated";
  }
  std::cout << "\n"
            << "commands: " << result.commands.applied() << " applied, " << result.commands.counts_text() << "\n"
            << result.timing.table();
  if (can_link) std::cout << can_link->stats().describe() << "\n";
  std::cout.flush();
  return result.end == hil::PlantEnd::kWatchdog || result.end == hil::PlantEnd::kRefused ? kExitFailure : kExitOk;
}

}  // namespace

Command add_plant_command(CLI::App& app) {
  auto args = std::make_shared<PlantArgs>();
  CLI::App* sub = app.add_subcommand(
      "plant", "Run the scene's Bullet world as a real-time plant serving the hand over a bus (docs/hil.md)");
  add_scene_args(*sub, args->scene);
  sub->add_option("--transport", args->transport, "Bus: dds (docs/hil.md) or can (SocketCAN, docs/can-protocol.md)")
      ->default_val("dds")
      ->check(CLI::IsMember({"dds", "can"}));
  sub->add_option("--iface", args->iface, "transport can: the SocketCAN interface")->default_val("vcan0");
  sub->add_flag("--fd", args->fd, "transport can: CAN FD frames (64-byte payloads); default classic CAN (8 bytes)");
  add_can_key_option(*sub, args->can_key, "transport can: ");
  sub->add_option("--rate", args->rate_hz,
                  "Control rate in Hz (default: the task's control_rate_hz); the controller must run the same")
      ->check(CLI::PositiveNumber);
  sub->add_flag("--lockstep", args->lockstep,
                "Step the world once per controller tick, by the commands' sequence numbers (the controller's "
                "ticks pace the world; for machines that stall, e.g. a virtual one)");
  add_dds_options(*sub, args->dds, "transport dds: ");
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
  sub->add_option("--max-refused", args->max_refused,
                  "Consecutive refused commands (wrong session, stale sequence, non-finite or out-of-range "
                  "values) that put the hand into its fallback and end the session; 0: never")
      ->default_val(50);
  sub->add_option("--log", args->log, "Session log (JSON lines)");
  return {sub, [args]() { return run_plant(*args); }};
}

}  // namespace dexphase::apps
