#include <stdexcept>

#include "command.hpp"
#include "dexphase/control/core/registry.hpp"

namespace dexphase::apps {

void add_scene_args(CLI::App& sub, SceneArgs& args) {
  sub.add_option("SCENE", args.file, "Scene file (YAML)")->required()->check(CLI::ExistingFile);
  sub.add_option("--set", args.sets, "Override a scene value: PATH=VALUE, e.g. task.phases.Lift.timeout_s=2 "
                                     "(repeatable; VALUE is YAML)")
      ->type_name("PATH=VALUE")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}

std::optional<control::LoadedScene> load_checked_scene(const SceneArgs& args, std::ostream& err, bool load_hand) {
  control::LoadOptions options;
  options.load_hand = load_hand;
  for (const std::string& text : args.sets) {
    try {
      options.overrides.push_back(control::parse_override(text));
    } catch (const std::invalid_argument& e) {
      err << "dexphase: error: --set " << text << ": " << e.what() << "\n";
      return std::nullopt;
    }
  }
  // the loader checks the task too (check_task), against the built-in plugin types
  options.registry = &control::Registry::builtin();
  control::LoadedScene scene = control::load_scene_file(args.file, options);

  for (const control::Diagnostic& d : scene.diagnostics.items()) err << d.str() << "\n";
  if (!scene.ok()) {
    err << args.file << ": " << scene.diagnostics.error_count() << " error(s), "
        << scene.diagnostics.warning_count() << " warning(s)\n";
    return std::nullopt;
  }
  return scene;
}

}  // namespace dexphase::apps
