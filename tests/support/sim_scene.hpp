// Test support for sim/ tests: scenes from YAML text, with the hands of scenes/hands.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "dexphase/control/spec/scene_loader.hpp"

namespace dexphase::testing {

// A task that does nothing for ever, on the fingers named (a YAML list's items): for tests
// that drive the World without the executive (the loader checks it; the World only reads
// its control rate).
inline std::string idle_task(const std::string& fingers) {
  return R"(
task:
  root: Top
  control_rate_hz: 1000
  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: Idle, phases: [Idle]}
    - name: Idle
      fingers: [)" + fingers + R"(]
      law: {type: relax}
      trajectory: {type: hold}
      outcome: success
)";
}

// the idle task of the two-finger hands (fingers left and right)
inline const std::string kIdleTask = idle_task("left, right");

// Load a scene from YAML; hand URDF paths resolve against scenes/. A scene with errors
// fails the test and prints the diagnostics.
inline control::LoadedScene load_test_scene(const std::string& yaml,
                                            const std::vector<control::Override>& overrides = {}) {
  control::LoadOptions options;
  options.overrides = overrides;
  control::LoadedScene s = control::load_scene_string(yaml, "test_scene.yaml", DEXPHASE_SCENES_DIR, options);
  EXPECT_TRUE(s.ok()) << s.diagnostics.str();
  return s;
}

inline control::LoadedScene load_scene(const std::string& file, const std::vector<control::Override>& overrides = {}) {
  control::LoadOptions options;
  options.overrides = overrides;
  control::LoadedScene s = control::load_scene_file(std::string(DEXPHASE_SCENES_DIR) + "/" + file, options);
  EXPECT_TRUE(s.ok()) << s.diagnostics.str();
  return s;
}

}  // namespace dexphase::testing
