#include <Eigen/Geometry>

#include "dexphase/control/spec/scene_spec.hpp"
#include "dexphase/control/spec/task_spec.hpp"

namespace dexphase::control {

namespace {

// the first element named `name`, or null
template <class T>
const T* find_named(const std::vector<T>& items, const std::string& name) {
  for (const auto& item : items)
    if (item.name == name) return &item;
  return nullptr;
}

}  // namespace

const PhaseSpec* TaskSpec::find_phase(const std::string& name) const { return find_named(phases, name); }
std::string alert_cancel(const PluginSpec& alert) {
  if (!alert.params.IsMap()) return "none";
  const YAML::Node node = alert.params["cancel"];
  if (!node.IsDefined() || node.IsNull()) return "none";
  return node.IsScalar() ? node.Scalar() : std::string();
}

const EventSpec* TaskSpec::find_event(const std::string& name) const { return find_named(events, name); }
const FeatureSpec* TaskSpec::find_feature(const std::string& name) const { return find_named(features, name); }

// URDF convention: fixed-axis roll about x, then pitch about y, then yaw about z
Eigen::Isometry3d PoseSpec::isometry() const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = position;
  X.linear() = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return X;
}

}  // namespace dexphase::control
