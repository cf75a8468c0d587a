// Where the hand is, by name: the one table behind `dexphase run --backend NAME` (the
// task against the Bullet world, or against whatever hand answers on a bus) and
// `dexphase plant --transport NAME` (the scene's world served over a bus).
//
//   name  run                               plant
//   sim   in this process (run_sim.cpp)     -
//   dds   run_dds.cpp (DdsHand)             DdsPlantServer (plant_buses.cpp)
//   can   run_can.cpp (CanHand)             CanPlantLink (plant_buses.cpp)
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "command.hpp"
#include "backends/run_hil.hpp"
#include "signal_args.hpp"
#include "dexphase/control/core/hand_backend.hpp"
#include "dexphase/hil/handshake.hpp"
#include "dexphase/hil/plant_session.hpp"
#include "dexphase/hil/session_log.hpp"

namespace dexphase::apps {

// `dexphase run`'s arguments, whichever backend runs them.
struct RunRequest {
  SceneArgs scene;
  std::optional<std::uint64_t> seed;  // sim
  double duration_s = 0.0;
  std::string out;
  std::string backend = "sim";
  SignalArgs signals;
  HilArgs hil;  // dds, can
};

// `dexphase plant`'s arguments.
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
  std::string truth;  // the world's ground truth (CSV), empty: none
};

// What a plant bus serves: the scene (its task's rate already set to --rate) and its hand.
struct PlantServe {
  const control::SceneSpec& spec;
  const control::HandModel& model;
  const control::SensorLayout& layout;
  control::HandBackend& plant;
  const hil::Hello& hello;
  const hil::PlantOptions& options;
  hil::SessionLog* log;
  std::function<void()> advance;
  const std::atomic<bool>& stop;
};

// One bus on the plant's side. Each step prints "dexphase plant: error: ..." and returns
// the exit code when it cannot go on (kExitOk: go on).
class PlantBus {
 public:
  virtual ~PlantBus() = default;
  // before the scene loads: nothing starts with arguments the bus cannot use
  virtual int check_args(const PlantArgs&) { return kExitOk; }
  // once the plant's layout is known, before any bus thread starts (the bus's budget)
  virtual int prepare(const PlantArgs&, const control::SceneSpec&, const control::HandModel&,
                      const control::SensorLayout&, const hil::PlantOptions&, double /*rate_hz*/) {
    return kExitOk;
  }
  // serve sessions until the plant ends; `result` is set when it returns kExitOk
  virtual int serve(const PlantArgs& args, const PlantServe& s, hil::PlantResult& result) = 0;
  // the session log's end record, more of it: `,"name":...` or empty
  virtual std::string log_fields() const { return {}; }
  // the end line, more of it: `, ...` or empty
  virtual std::string end_note() const { return {}; }
  // printed after the timing table, with its newline; may be empty
  virtual std::string stats() const { return {}; }
};

struct Backend {
  const char* name;
  // `dexphase run --backend NAME`; null: the backend has no controller's side
  int (*run)(const RunRequest&);
  // `dexphase plant --transport NAME`; null: the backend serves no plant
  std::unique_ptr<PlantBus> (*plant)();
};

// Every backend, in the order their names are listed.
const std::vector<Backend>& backends();
// The names of the backends that can `run` / serve a plant.
std::vector<std::string> run_backend_names();
std::vector<std::string> plant_backend_names();
// The backend `name` that can run (serve a plant), or null.
const Backend* find_run_backend(const std::string& name);
const Backend* find_plant_backend(const std::string& name);
// "OPTION NAME: unknown backend (expected one of a, b, c)"
std::string unknown_backend(const std::string& option, const std::string& name, const std::vector<std::string>& names);

// The runners and buses of the table.
int run_sim(const RunRequest& request);
int run_plant(const PlantArgs& args);  // the scene's world served over args.transport
std::unique_ptr<PlantBus> make_dds_plant_bus();
std::unique_ptr<PlantBus> make_can_plant_bus();

}  // namespace dexphase::apps
