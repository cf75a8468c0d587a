// `dexphase check SCENE [--set PATH=VALUE]...`: load a scene, check its task, report.
#include <iostream>
#include <string>

#include "command.hpp"

namespace dexphase::apps {
namespace {

// "1 phase", "3 phases"
std::string count(std::size_t n, const std::string& noun) {
  return std::to_string(n) + " " + noun + (n == 1 ? "" : "s");
}

}  // namespace

Command add_check_command(CLI::App& app) {
  auto args = std::make_shared<SceneArgs>();
  CLI::App* sub = app.add_subcommand("check", "Load a scene and check its task: print every error and warning "
                                              "(FILE:LINE:COL: ...); exit 2 when there are errors");
  add_scene_args(*sub, *args);

  auto run = [args]() {
    std::optional<control::LoadedScene> scene = load_checked_scene(*args, std::cerr);
    if (!scene) return kExitBadInput;

    // one line: what the task is made of
    const control::TaskSpec& task = scene->spec.task;
    std::size_t managers = 0, chains = 0;
    for (const control::PhaseSpec& p : task.phases) {
      if (p.type == control::PhaseType::kManager) ++managers;
      chains += p.chains.size();
    }
    std::cout << args->file << ": ok: " << count(task.phases.size(), "phase") << " (" << count(managers, "manager")
              << "), " << count(task.events.size(), "event") << ", " << count(task.features.size(), "feature")
              << ", " << count(chains, "chain") << ", " << count(scene->diagnostics.warning_count(), "warning")
              << "\n";
    return kExitOk;
  };
  return {sub, run};
}

}  // namespace dexphase::apps
