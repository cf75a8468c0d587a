// `dexphase run SCENE --backend dds`: the scene's task against whatever hand answers on the
// DDS bus (a `dexphase plant` process, or a hand's driver), in a HIL session paced by the
// wall clock (run_hil.hpp). Same outputs as a simulation run (docs/outputs.md) plus timing
// metrics and DIR/session.jsonl (docs/hil.md).
#pragma once

#include <string>

#include "backends/run_hil.hpp"
#include "signal_args.hpp"

namespace dexphase::apps {

// Exit codes as run_hil.
int run_dds(const SceneArgs& scene_args, double duration_s, const std::string& out_arg, const SignalArgs& signals,
            const HilArgs& args);

}  // namespace dexphase::apps
