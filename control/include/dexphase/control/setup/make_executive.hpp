// Building an executive from a loaded scene, the same way for every runner (the Bullet
// simulation, `dexphase run --backend dds|can`, the experiments): the sensor layout the
// scene's hand delivers, gravity in the hand's base frame, the workspace geometry attached
// when the task reads it, and the task's control period, all taken from the scene.
#pragma once

#include <memory>

#include <Eigen/Geometry>

#include "dexphase/control/core/executive.hpp"
#include "dexphase/control/core/registry.hpp"
#include "dexphase/control/model/geometry.hpp"
#include "dexphase/control/spec/scene_loader.hpp"

namespace dexphase::control {

// The scene task's control period (s): one over task.control_rate_hz.
double control_period_s(const SceneSpec& scene);

// The scene's gravity (physics.gravity, in W) in the hand's base frame (hand.base: X_WB).
Eigen::Vector3d gravity_in_base(const SceneSpec& scene);

// The sensor layout of the scene's hand: its joints and fingertips, and the skin
// accelerometer's samples per control tick (at least one).
SensorLayout sensor_layout(const SceneSpec& scene, const HandModel& hand);

// An executive with what it reads besides the sensor frames. The geometry is declared
// first so that it outlives the executive that points at it.
struct SceneExecutive {
  std::unique_ptr<Geometry> geometry;    // the workspace, when the task reads it; else null
  std::unique_ptr<Executive> executive;  // set up, ready for its first tick
  double control_period_s = 0.0;
};

// Compile the scene's task for `hand` with `layout`. Throws LoadError (the task) and
// std::invalid_argument (the geometry's meshes).
SceneExecutive make_executive(const SceneSpec& scene, const HandModel& hand, const SensorLayout& layout,
                              const Registry& registry = Registry::builtin());
// Same, for a scene loaded with its hand and without errors, with sensor_layout(scene);
// throws std::invalid_argument otherwise.
SceneExecutive make_executive(const LoadedScene& scene, const Registry& registry = Registry::builtin());

}  // namespace dexphase::control
