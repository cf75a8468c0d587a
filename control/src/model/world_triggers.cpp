#include "dexphase/control/model/world_triggers.hpp"

#include <algorithm>

namespace dexphase::control {

namespace {

int find_or_add(std::vector<WorldAnchor>& anchors, const TriggerSpec& at) {
  const WorldAnchor a{at.anchor, at.name};
  const auto it = std::find(anchors.begin(), anchors.end(), a);
  if (it != anchors.end()) return static_cast<int>(it - anchors.begin());
  anchors.push_back(a);
  return static_cast<int>(anchors.size()) - 1;
}

}  // namespace

std::vector<WorldAnchor> world_anchors(const SceneSpec& scene) {
  std::vector<WorldAnchor> out;
  for (const DisturbanceSpec& d : scene.disturbances)
    if (d.at.present()) find_or_add(out, d.at);
  for (const ObstacleSpec& o : scene.obstacles)
    if (o.at.present()) find_or_add(out, o.at);
  return out;
}

std::string to_string(const WorldAnchor& a) {
  return std::string(a.kind == TriggerSpec::Anchor::kEvent ? "event " : "phase ") + a.name;
}

WorldTriggers::WorldTriggers(const SceneSpec& scene) {
  std::vector<WorldAnchor> anchors;
  for (const DisturbanceSpec& d : scene.disturbances) {
    const int a = d.at.present() ? find_or_add(anchors, d.at) : -1;
    disturbance_anchor_.push_back(a);
    disturbance_t_.push_back(a < 0 ? d.t : d.at.after_s);
  }
  for (const ObstacleSpec& o : scene.obstacles) {
    const int a = o.at.present() ? find_or_add(anchors, o.at) : -1;
    obstacle_anchor_.push_back(a);
    obstacle_after_.push_back(a < 0 ? 0.0 : o.at.after_s);
  }
  // the loader refuses more; a scene built in code keeps the first kMaxWorldAnchors
  const std::size_t n = std::min(anchors.size(), kMaxWorldAnchors);
  anchor_t_s_.assign(anchors.size(), kNever);
  valid_ = n >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << n) - 1;
}

}  // namespace dexphase::control
