#include "dexphase/control/setup/make_executive.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "dexphase/control/model/geometry_check.hpp"
#include "dexphase/control/model/world_triggers.hpp"

namespace dexphase::control {

double control_period_s(const SceneSpec& scene) { return scene.task.control_period_s(); }

Eigen::Vector3d gravity_in_base(const SceneSpec& scene) {
  return scene.hand.base.isometry().linear().transpose() * scene.physics.gravity;
}

SensorLayout sensor_layout(const SceneSpec& scene, const HandModel& hand) {
  SensorLayout layout;
  layout.dof = hand.dof();
  layout.fingers = static_cast<int>(hand.fingers().size());
  layout.skin_samples_per_tick =
      std::max(1, static_cast<int>(std::lround(scene.sensors.skin_accel_rate_hz / scene.task.control_rate_hz)));
  return layout;
}

SceneExecutive make_executive(const SceneSpec& scene, const HandModel& hand, const SensorLayout& layout,
                              const Registry& registry) {
  ExecutiveOptions options;
  options.gravity_B = gravity_in_base(scene);
  SceneExecutive out;
  out.executive = std::make_unique<Executive>(scene.task, hand, layout, registry, options);
  // the world's phase-relative parts learn their anchors' ticks from the commands' marks
  std::vector<std::pair<bool, std::string>> anchors;
  for (const WorldAnchor& a : world_anchors(scene)) anchors.emplace_back(a.kind == TriggerSpec::Anchor::kEvent, a.name);
  if (!anchors.empty()) out.executive->set_world_anchors(anchors);
  if (task_uses_geometry(scene.task)) {
    out.geometry = std::make_unique<Geometry>(hand, scene);
    out.executive->data().set_geometry(out.geometry.get(), scene.hand.base.isometry());
  }
  out.control_period_s = control_period_s(scene);
  return out;
}

SceneExecutive make_executive(const LoadedScene& scene, const Registry& registry) {
  if (!scene.ok()) throw std::invalid_argument("make_executive: the scene has errors: " + scene.spec.file);
  if (!scene.hand) throw std::invalid_argument("make_executive: the scene was loaded without its hand model");
  return make_executive(scene.spec, *scene.hand, sensor_layout(scene.spec, *scene.hand), registry);
}

}  // namespace dexphase::control
