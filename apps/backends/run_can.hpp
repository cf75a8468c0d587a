// `dexphase run SCENE --backend can --iface IFACE [--fd] [--rate HZ]`: the scene's task
// against whatever hand answers on a SocketCAN bus (a `dexphase plant --transport can`
// process, or a hand's nodes), in a HIL session (run_hil.hpp, docs/can-protocol.md). The
// bus-load budget is checked first: a rate above the ceiling is refused (exit 2) with the
// load, the ceiling and the highest rate that fits.
#pragma once

#include <chrono>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "backends/run_hil.hpp"
#include "signal_args.hpp"
#include "dexphase/bridge/can/can_hand.hpp"

namespace dexphase::apps {

// Exit codes as run_hil.
int run_can(const SceneArgs& scene_args, double duration_s, const std::string& out_arg, const SignalArgs& signals,
            const HilArgs& args);

// The control rates a scene's plant can run, highest first: the divisors of its physics
// rate (up to the task's rate) of which the skin accelerometer rate is a whole multiple.
std::vector<double> plant_rates(const control::SceneSpec& spec, double up_to_hz);

// The bus-load check of both sides: empty when `rate_hz` fits the bus, else the refusal
// (the load, the ceiling, the highest rate that fits, and the highest rate this scene can
// run that fits, e.g. "... use --rate 400").
std::string can_budget_refusal(const control::SceneSpec& spec, const bridge::can::BusLayout& bus,
                               const bridge::can::CanOptions& options, double rate_hz);

// `--can-key FILE` (docs/can-protocol.md, "Authentication").
void add_can_key_option(CLI::App& sub, std::string& file, const std::string& label);

// The key of a CAN side: the file of --can-key, else of DEXPHASE_CAN_KEY, else none (the
// bus is unauthenticated: a warning naming the interface). A file that cannot be used is an
// error naming it and what is expected: false (exit 2). `prog` prefixes the messages
// ("dexphase plant"); a key file readable by group or others gets a warning.
bool load_can_key(const std::string& option_file, const std::string& prog, const std::string& iface,
                  bridge::can::CanKey& key, std::ostream& err);

// The interface check of both sides: empty when IFACE exists and carries the frames asked
// for, else the error naming the interface (and why: no such interface, no CAN in this
// kernel, FD frames on a classic interface).
std::string can_interface_problem(const std::string& iface, bool fd);

}  // namespace dexphase::apps
