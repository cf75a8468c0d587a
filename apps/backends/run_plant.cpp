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

#include "backends/backends.hpp"
#include "backends/ground_truth_columns.hpp"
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

  // Write the world's ground truth to `csv` (not realtime): a row per world step taken
  // while the hand is active, `t` the step's start (the controller's tick time in
  // lockstep) and the `gt_*` columns of `dexphase run` (end of the step). Throws
  // std::runtime_error when the file cannot be made.
  void open_truth(const std::string& csv) {
    truth_log_ = std::make_unique<record::SignalLog>();
    truth_t_ = truth_log_->add_column("t");
    truth_ = std::make_unique<GroundTruthColumns>(*world_, *truth_log_);
    truth_log_->open(csv);
  }
  void close_truth() {
    if (truth_log_) truth_log_->close();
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
  // the hand is not active, one per cycle (its fallback runs on the plant's clock). A new
  // command is one the hand took, not the one it applies: with the scene's
  // physics.command_delay_periods those differ, and the world steps per command received.
  void advance() {
    int steps = 1;
    if (lockstep_ && hand_->state() == control::HandState::kActive) {
      const std::uint64_t seq = received_;
      if (seq == stepped_) return;
      if (stepped_ != 0 && seq > stepped_) steps = static_cast<int>(std::min<std::uint64_t>(seq - stepped_, kMaxCatchUp));
      stepped_ = seq;
    }
    const bool active = hand_->state() == control::HandState::kActive;
    for (int i = 0; i < steps; ++i) {
      const double t0 = world_->time_s();
      world_->step(hand_->command());
      if (truth_log_ && active) {
        truth_log_->set(truth_t_, t0);
        truth_->sample(world_->ground_truth());
        truth_log_->commit();
      }
    }
  }
  int restarts() const { return restarts_; }

  control::SensorLayout layout() const override { return hand_->layout(); }
  bool activate(std::string* why) override { return hand_->activate(why); }
  void deactivate() override { hand_->deactivate(); }
  std::string fault_reason() const override { return hand_->fault_reason(); }
  control::HandState state() const override { return hand_->state(); }
  bool read(control::SensorFrame& out) override { return hand_->read(out); }
  bool write(const control::HandCommand& cmd) override {
    if (!hand_->write(cmd)) return false;
    received_ = cmd.sequence;
    return true;
  }

 private:
  void build() {
    world_ = std::make_unique<sim::World>(spec_, model_);
    hand_ = std::make_unique<sim::SimHand>(*world_);
    stepped_ = 0;
    received_ = 0;
  }

  static constexpr std::uint64_t kMaxCatchUp = 8;
  const control::SceneSpec& spec_;
  const control::HandModel& model_;
  bool lockstep_;
  std::unique_ptr<sim::World> world_;
  std::unique_ptr<sim::SimHand> hand_;
  std::uint64_t stepped_ = 0;
  std::uint64_t received_ = 0;  // the sequence of the last command the hand took
  int restarts_ = 0;
  std::unique_ptr<record::SignalLog> truth_log_;
  std::unique_ptr<GroundTruthColumns> truth_;
  int truth_t_ = -1;
};

}  // namespace

int run_plant(const PlantArgs& args) {
  const Backend* backend = find_plant_backend(args.transport);
  if (!backend) {
    std::cerr << "dexphase plant: error: " << unknown_backend("--transport", args.transport, plant_backend_names())
              << "\n";
    return kExitBadInput;
  }
  const std::unique_ptr<PlantBus> bus = backend->plant();
  if (const int code = bus->check_args(args); code != kExitOk) return code;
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
  if (!args.truth.empty()) {
    try {
      plant->open_truth(args.truth);
    } catch (const std::exception& e) {
      std::cerr << "dexphase plant: error: --truth: " << e.what() << "\n";
      return kExitFailure;
    }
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

  // the bus first: its budget and interface are checked before anything starts
  if (const int code = bus->prepare(args, scene->spec, *scene->hand, layout, options, rate); code != kExitOk)
    return code;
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
  if (const int code = bus->serve(args, PlantServe{scene->spec, *scene->hand, layout, *plant, hello, options, log_ptr,
                                                   advance, stop},
                                  result);
      code != kExitOk)
    return code;
  try {
    plant->close_truth();
  } catch (const std::exception& e) {
    std::cerr << "dexphase plant: error: --truth: " << e.what() << "\n";
  }
  log.close(result.reason, "\"end\":\"" + std::string(hil::to_string(result.end)) + "\",\"sessions\":" +
                               std::to_string(result.sessions) + ",\"refused\":" + std::to_string(result.refused) +
                               ",\"restarts\":" + std::to_string(plant->restarts()) +
                               ",\"watchdog_latency_s\":" + std::to_string(result.watchdog_latency_s) +
                               ",\"commands_applied\":" + std::to_string(result.commands.applied()) +
                               ",\"commands_refused\":{" + result.commands.counts_json() + "}" + bus->log_fields());
  std::cout << "plant ended: " << hil::to_string(result.end) << " (" << result.reason << "), " << result.sessions
            << " session(s), " << result.refused << " refused, world restarted " << plant->restarts() << " time(s)";
  std::cout << bus->end_note();
  std::cout << "\n"
            << "commands: " << result.commands.applied() << " applied, " << result.commands.counts_text() << "\n"
            << result.timing.table();
  std::cout << bus->stats();
  std::cout.flush();
  return result.end == hil::PlantEnd::kWatchdog || result.end == hil::PlantEnd::kRefused ? kExitFailure : kExitOk;
}

}  // namespace dexphase::apps
