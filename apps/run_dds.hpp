// `dexphase run SCENE --backend dds`: the scene's task against whatever hand answers on the
// DDS bus (a `dexphase plant` process, or a hand's driver), in a HIL session paced by the
// wall clock. Same outputs as a simulation run (docs/outputs.md) plus timing metrics and
// DIR/session.jsonl (docs/hil.md).
#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "command.hpp"

namespace dexphase::apps {

struct HilArgs {
  int domain = 0;
  std::string prefix = "dexphase/hand";
  std::string dds_config;
  bool realtime = false;
  double state_timeout_s = 0.05;
  double safe_hold_s = 0.25;
  double handshake_timeout_s = 10.0;
};

// The HIL options of `dexphase run` (--domain, --prefix, --dds-config, --realtime,
// --state-timeout, --safe-hold, --handshake-timeout).
void add_hil_options(CLI::App& sub, HilArgs& args);

// Exit codes as `dexphase run`: 0 success; 1 failure, aborted (duration, safe phase), no
// hand answered, outputs not written; 2 bad input or a handshake the hand refused.
int run_dds(const SceneArgs& scene_args, double duration_s, const std::string& out_arg, const HilArgs& args);

}  // namespace dexphase::apps
