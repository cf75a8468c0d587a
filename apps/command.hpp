// The parts every `dexphase` subcommand shares: how a subcommand registers with the app,
// and the scene argument with its `--set` overrides.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "dexphase/control/spec/scene_loader.hpp"

namespace dexphase::apps {

// Process exit codes of every subcommand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;   // the input was fine, running failed (I/O, a missing tool)
inline constexpr int kExitBadInput = 2;  // bad arguments or a scene with errors

// A registered subcommand: its CLI11 app and the body to run once it was parsed.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;  // returns the exit code
};

// The subcommand `name` of `app` whose options fill one Args: `options` declares them on
// the new subcommand, `body` runs with them once they were parsed (the exit code).
template <class Args>
Command add_command(CLI::App& app, const std::string& name, const std::string& description,
                    void (*options)(CLI::App& sub, Args& args), int (*body)(const Args& args)) {
  auto args = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand(name, description);
  options(*sub, *args);
  return {sub, [args, body]() { return body(*args); }};
}

// One `add_<name>_command` per file: adds the subcommand and its options to `app`.
Command add_check_command(CLI::App& app);
Command add_graph_command(CLI::App& app);
Command add_run_command(CLI::App& app);
Command add_plot_command(CLI::App& app);
Command add_experiment_command(CLI::App& app);
Command add_plant_command(CLI::App& app);
Command add_suite_command(CLI::App& app);
Command add_monitor_command(CLI::App& app);

// SCENE and `--set path=value` (repeatable), as several subcommands take them.
struct SceneArgs {
  std::string file;
  std::vector<std::string> sets;
};
void add_scene_args(CLI::App& sub, SceneArgs& args);

// Load the scene and check its task (scene_loader.hpp runs check_task) against the
// built-in registry. Every diagnostic
// (warnings too) goes to `err`, one per line. Returns the scene when it has no errors,
// nothing otherwise (a malformed `--set` is an error too).
std::optional<control::LoadedScene> load_checked_scene(const SceneArgs& args, std::ostream& err,
                                                      bool load_hand = true);

}  // namespace dexphase::apps
