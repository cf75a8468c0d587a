#include "dexphase/control/model/obstacle_motion.hpp"

namespace dexphase::control {

Eigen::Isometry3d obstacle_pose_W(const ObstacleSpec& o, double t_s) {
  Eigen::Isometry3d X = o.pose.isometry();
  const auto& w = o.waypoints;
  if (w.empty()) return X;
  if (t_s <= w.front().t) {
    X.translation() = w.front().position;
    return X;
  }
  if (t_s >= w.back().t) {
    X.translation() = w.back().position;
    return X;
  }
  // the segment [w[i-1], w[i]] that holds t_s (waypoint times increase strictly)
  std::size_t i = 1;
  while (w[i].t < t_s) ++i;
  const double s = (t_s - w[i - 1].t) / (w[i].t - w[i - 1].t);
  X.translation() = (1.0 - s) * w[i - 1].position + s * w[i].position;
  return X;
}

Eigen::Vector3d obstacle_velocity_W(const ObstacleSpec& o, double t_s) {
  const auto& w = o.waypoints;
  if (w.size() < 2 || t_s < w.front().t || t_s >= w.back().t) return Eigen::Vector3d::Zero();
  std::size_t i = 1;
  while (w[i].t <= t_s) ++i;
  return (w[i].position - w[i - 1].position) / (w[i].t - w[i - 1].t);
}

Eigen::Isometry3d table_pose_W(const TableSpec& t) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(t.center.x(), t.center.y(), t.height - 0.5 * t.size.z());
  return X;
}

}  // namespace dexphase::control
