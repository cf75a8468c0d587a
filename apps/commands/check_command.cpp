// `dexphase check SCENE [--set PATH=VALUE]...`: load a scene, check its task, report.
// `dexphase check --list-types [--format text|markdown]`: every plugin type and its params.
#include <iostream>
#include <string>

#include "command.hpp"
#include "dexphase/control/core/registry.hpp"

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
  auto list_types = std::make_shared<bool>(false);
  auto format = std::make_shared<std::string>("text");
  sub->get_option("SCENE")->required(false);
  sub->add_flag("--list-types", *list_types,
                "Print every plugin type by kind with its parameters (from the types' manifests) and exit");
  sub->add_option("--format", *format, "Format of --list-types: text or markdown (docs/scene-format.md's tables)")
      ->check(CLI::IsMember({"text", "markdown"}));

  auto run = [sub, args, list_types, format]() {
    if (*list_types) {
      std::cout << control::Registry::builtin().describe_types(*format == "markdown"
                                                                   ? control::Registry::ListFormat::kMarkdown
                                                                   : control::Registry::ListFormat::kText);
      return kExitOk;
    }
    if (args->file.empty()) {
      std::cerr << "dexphase: error: check: SCENE is required (or --list-types)\n" << sub->help(sub->get_parent()->get_name());
      return kExitBadInput;
    }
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
