// DataManager: everything the phases of one tick read, computed once per tick.
//
// `update()` takes the tick's sensor frame and computes the hand's kinematics
// (link poses, fingertip positions, velocities and Jacobians, gravity torques) and then
// every feature, in declaration order. Phases, events and constraints read from here;
// nothing on this path allocates once the manager is built.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <chrono>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "dexphase/control/core/hand_backend.hpp"
#include "dexphase/control/model/hand_model.hpp"
#include "dexphase/control/core/plugins.hpp"

namespace dexphase::control {

// What the active phases commanded last tick: the context of context-based features.
struct CommandContext {
  Eigen::Matrix<double, 3, Eigen::Dynamic> tip_velocity_B;      // commanded tip velocities (m/s), 3 x fingers
  Eigen::Matrix<double, 3, Eigen::Dynamic> tip_acceleration_B;  // commanded tip accelerations (m/s^2)
  Eigen::VectorXd desired_force_n;                              // desired normal force per finger (N)
  Eigen::Vector3d object_velocity_B = Eigen::Vector3d::Zero();      // commanded object velocity (m/s)
  Eigen::Vector3d object_acceleration_B = Eigen::Vector3d::Zero();  // commanded object acceleration (m/s^2)

  // Written by the Cartesian and object laws (docs/control-laws.md), each entry stamped
  // with the DataManager::tick_count() of its write; kNever before the first.
  static constexpr std::uint64_t kNever = std::numeric_limits<std::uint64_t>::max();
  Eigen::Matrix<double, 3, Eigen::Dynamic> tip_setpoint_B;  // commanded tip position (m), 3 x fingers
  Eigen::Matrix<double, 3, Eigen::Dynamic> force_normal_B;  // unit direction the tip pushes along (zero: none)
  std::vector<std::uint64_t> tip_tick;                      // per finger: the tick of the last write
  Eigen::Matrix<double, 6, 1> object_setpoint = Eigen::Matrix<double, 6, 1>::Zero();  // position, then orientation
  int object_setpoint_size = 0;                             // 3 (position) or 6
  std::uint64_t object_fingers = 0;                         // bit f set: finger f holds the object
  std::uint64_t object_tick = kNever;
  // True when an entry stamped `tick` was written at `now` or the tick before.
  static bool fresh(std::uint64_t tick, std::uint64_t now) { return tick != kNever && tick + 1 >= now; }

  // Finger f's commanded tip motion, the force it pushes with along unit `normal` (zero:
  // none), stamped `tick` (realtime).
  template <class X, class V, class A, class N>
  void set_tip(int f, const X& x, const V& xd, const A& xdd, double force_n, const N& normal, std::uint64_t tick) {
    tip_setpoint_B.col(f) = x;
    tip_velocity_B.col(f) = xd;
    tip_acceleration_B.col(f) = xdd;
    desired_force_n[f] = force_n;
    force_normal_B.col(f) = normal;
    tip_tick[static_cast<std::size_t>(f)] = tick;
  }

  void resize(int fingers);
};

class Geometry;

class DataManager {
 public:
  // g_B: gravity in the hand's base frame (m/s^2).
  DataManager(const HandModel& hand, const SensorLayout& layout, double control_period_s,
              const Eigen::Vector3d& g_B = Eigen::Vector3d(0, 0, -9.81));
  DataManager(const DataManager&) = delete;
  DataManager& operator=(const DataManager&) = delete;

  // --- set-up (not realtime) ---
  // Returns the feature's index. Names must be unique.
  int add_feature(const std::string& name, FeatureKind kind, std::unique_ptr<Feature> feature);
  int feature_index(const std::string& name) const;  // -1 when absent
  const std::vector<std::string>& feature_names() const { return feature_names_; }
  FeatureKind feature_kind(int i) const { return feature_kinds_[static_cast<std::size_t>(i)]; }
  void reset();  // forget feature history
  // Attach the workspace geometry (not owned; null detaches) with the pose of the hand's
  // base in W. Once attached, update() refreshes it after the kinematics and before the
  // features, so geometry features read this tick's distances.
  void set_geometry(Geometry* geometry, const Eigen::Isometry3d& X_WB);

  // --- realtime ---
  void update(std::chrono::nanoseconds t, const SensorFrame& frame);
  // The task's world marks of the tick at t (HandCommand::marks): the attached geometry
  // starts the motions anchored on new bits (Geometry::note_marks); nothing without one.
  void note_world_marks(std::uint64_t marks, std::chrono::nanoseconds t);

  const HandModel& hand() const { return hand_; }
  const SensorLayout& layout() const { return layout_; }
  const SensorFrame& sensors() const { return frame_; }
  double t_s() const { return t_s_; }
  double dt_s() const { return dt_s_; }
  std::uint64_t tick_count() const { return ticks_; }

  const std::vector<Eigen::Isometry3d>& X_BL() const { return X_BL_; }
  const Eigen::Vector3d& tip_position_B(int finger) const { return p_tip_B_[static_cast<std::size_t>(finger)]; }
  const Eigen::Vector3d& tip_velocity_B(int finger) const { return v_tip_B_[static_cast<std::size_t>(finger)]; }
  // 3 x dof linear Jacobian of the fingertip point, in B.
  const Eigen::Matrix<double, 3, Eigen::Dynamic>& tip_jacobian_B(int finger) const {
    return J_tip_B_[static_cast<std::size_t>(finger)];
  }
  // Tip force in B (the sensor reports it in the tip frame).
  Eigen::Vector3d tip_force_B(int finger) const;
  const Eigen::VectorXd& gravity_torques() const { return tau_g_; }
  const Eigen::Vector3d& gravity_B() const { return g_B_; }
  // The attached geometry (null when none) and the base pose given with it.
  const Geometry* geometry() const { return geometry_; }
  const Eigen::Isometry3d& X_WB() const { return X_WB_; }

  double feature(int i) const { return values_[static_cast<std::size_t>(i)]; }
  const std::vector<double>& feature_values() const { return values_; }

  // Written by action phases after their control laws run; read next tick.
  CommandContext& command_context() { return context_; }
  const CommandContext& command_context() const { return context_; }

 private:
  const HandModel& hand_;
  SensorLayout layout_;
  double dt_s_;
  Eigen::Vector3d g_B_;
  SensorFrame frame_;
  double t_s_ = 0.0;
  std::uint64_t ticks_ = 0;

  std::vector<Eigen::Isometry3d> X_BL_;
  std::vector<Eigen::Vector3d> p_tip_B_;
  std::vector<Eigen::Vector3d> v_tip_B_;
  std::vector<Eigen::Matrix<double, 3, Eigen::Dynamic>> J_tip_B_;
  Eigen::VectorXd tau_g_;

  std::vector<std::string> feature_names_;
  std::vector<FeatureKind> feature_kinds_;
  std::vector<std::unique_ptr<Feature>> features_;
  std::vector<double> values_;
  CommandContext context_;
  Geometry* geometry_ = nullptr;
  Eigen::Isometry3d X_WB_ = Eigen::Isometry3d::Identity();
};

}  // namespace dexphase::control
