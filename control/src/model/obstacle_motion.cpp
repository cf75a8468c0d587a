#include "dexphase/control/model/obstacle_motion.hpp"

namespace dexphase::control {

Eigen::Isometry3d obstacle_pose_W(const ObstacleSpec& o, double t_s) {
  Eigen::Isometry3d X = o.pose.isometry();
  const auto& w = o.waypoints;
  if (w.empty()) return X;
  if (t_s <= w.front().t_s) {
    X.translation() = w.front().position_m;
    return X;
  }
  if (t_s >= w.back().t_s) {
    X.translation() = w.back().position_m;
    return X;
  }
  // the segment [w[i-1], w[i]] that holds t_s (waypoint times increase strictly)
  std::size_t i = 1;
  while (w[i].t_s < t_s) ++i;
  const double s = (t_s - w[i - 1].t_s) / (w[i].t_s - w[i - 1].t_s);
  X.translation() = (1.0 - s) * w[i - 1].position_m + s * w[i].position_m;
  return X;
}

Eigen::Vector3d obstacle_velocity_W(const ObstacleSpec& o, double t_s) {
  const auto& w = o.waypoints;
  if (w.size() < 2 || t_s < w.front().t_s || t_s >= w.back().t_s) return Eigen::Vector3d::Zero();
  std::size_t i = 1;
  while (w[i].t_s <= t_s) ++i;
  return (w[i].position_m - w[i - 1].position_m) / (w[i].t_s - w[i - 1].t_s);
}

Eigen::Isometry3d table_pose_W(const TableSpec& t) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(t.center_xy_m.x(), t.center_xy_m.y(), t.height_m - 0.5 * t.size_m.z());
  return X;
}

}  // namespace dexphase::control
