// Where the scene's fixed geometry is at a given time: obstacles (static, or kinematic
// along their waypoints) and the table's box. One definition shared by the controller's
// geometry (geometry.hpp) and the simulator, so that the two cannot disagree.
#pragma once

#include <Eigen/Geometry>

#include "dexphase/control/spec/scene_spec.hpp"

namespace dexphase::control {

// Pose in W of obstacle `o` at time `t_s` (s since the run started). The orientation is
// always `o.pose.rpy_rad`. Without waypoints the position is `o.pose.position_m`. With
// waypoints it is piecewise linear between them, held at the first waypoint before its
// time and at the last one after its time (realtime: no allocation).
Eigen::Isometry3d obstacle_pose_W(const ObstacleSpec& o, double t_s);

// Velocity in W (m/s) of obstacle `o` at `t_s`: the slope of the waypoint segment that
// holds `t_s` (zero when static, before the first or after the last waypoint).
Eigen::Vector3d obstacle_velocity_W(const ObstacleSpec& o, double t_s);

// Pose in W of the centre of the table's box (size `t.size`, top face at
// `t.height`, centred on `t.center`), axes aligned with W.
Eigen::Isometry3d table_pose_W(const TableSpec& t);

}  // namespace dexphase::control
