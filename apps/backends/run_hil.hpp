// `dexphase run SCENE --backend dds|can`: the scene's task against whatever hand answers on
// a bus (a `dexphase plant` process, or a hand's driver), in a HIL session paced by the wall
// clock. The transport-independent part lives here (the scene, the executive, the logs,
// the session, the outputs: docs/outputs.md plus timing metrics and DIR/session.jsonl,
// docs/hil.md); a transport only opens its hil::ControllerLink and reports its counters.
#pragma once

#include <CLI/CLI.hpp>

#include <memory>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "command.hpp"
#include "backends/dds_args.hpp"
#include "dexphase/control/model/hand_model.hpp"
#include "dexphase/control/spec/scene_spec.hpp"
#include "dexphase/control/core/task.hpp"
#include "dexphase/hil/link.hpp"
#include "signal_args.hpp"

namespace dexphase::apps {

struct HilArgs {
  // --backend dds
  DdsArgs dds;
  // --backend can
  std::string iface = "vcan0";
  bool fd = false;
  std::string can_key;  // --can-key FILE (run_can.hpp)
  // every backend
  double rate_hz = 0.0;  // > 0: the control rate over the bus (default: the task's control_rate_hz)
  bool realtime = false;
  double state_timeout_s = 0.05;
  double safe_hold_s = 0.25;
  double handshake_timeout_s = 10.0;
  // against a plant in lockstep (`dexphase plant --lockstep`): tick on the frame answering
  // each command instead of the wall clock (hil::ControllerOptions::lockstep)
  bool lockstep = false;
  double lockstep_timeout_s = 5.0;
};

// The HIL options of `dexphase run` (--domain, --prefix, --dds-config, --iface, --fd, --rate,
// --realtime, --state-timeout, --safe-hold, --handshake-timeout, --lockstep, --lockstep-timeout).
void add_hil_options(CLI::App& sub, HilArgs& args);

// What a transport gets to open its link: the scene (its task's rate already set to --rate),
// the hand model, the sensor layout the controller expects, and the task.
struct HilSession {
  const control::SceneSpec& spec;
  const control::HandModel& model;
  const control::SensorLayout& layout;
  const control::Task& task;
  const HilArgs& args;
};

// One bus: opens the controller's link and reports what only it knows.
class HilTransport {
 public:
  virtual ~HilTransport() = default;
  // "dds", "can": summary.json's backend
  virtual std::string backend() const = 0;
  // The link, or null after printing "dexphase run: error: ..." with `exit_code` set (1 the
  // bus could not be used, 2 bad input). Called after the real-time set-up, before any output
  // is written.
  virtual hil::ControllerLink* open(const HilSession& session, int& exit_code) = 0;
  // "DDS domain 7", "CAN FD on vcan0 (...)": where the controller waits for a hand
  virtual std::string where() const = 0;
  // the transport's counters for summary.json (after the session)
  virtual void add_metrics(std::vector<std::pair<std::string, double>>& metrics) const = 0;
  // printed after the timing table (after the session); may be empty
  virtual std::string stats() const { return {}; }
};

// Exit codes as `dexphase run`: 0 success; 1 failure, aborted (duration, safe phase), no
// hand answered, the bus could not be used, outputs not written; 2 bad input or a handshake
// the hand refused.
int run_hil(const SceneArgs& scene_args, double duration_s, const std::string& out_arg, const SignalArgs& signals,
            const HilArgs& args,
            HilTransport& transport);

}  // namespace dexphase::apps
