// World: the Bullet simulation of a scene. The hand is one btMultiBody built from the
// same HandModel the controller uses (fixed base at hand.base), objects are rigid
// bodies, the table and static obstacles are fixed boxes and shapes, and kinematic
// obstacles follow their waypoints. Bullet runs in double precision.
//
// Time: a fixed physics rate (physics.rate_hz), a whole multiple N of the control rate
// (task.control_rate_hz). `step()` advances one control period: N substeps, each closing
// the joint impedance law at the physics rate, applying the disturbances, moving the
// kinematic obstacles and feeding the sensor models; then the sensors are sampled.
//
// Deterministic: the same scene and seed give the same run, bit for bit, on one machine.
// Two worlds in one process do not interact (process-global Bullet settings:
// bullet_globals.hpp). docs/simulation.md describes the model in full.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <chrono>
#include <cstdint>
#include <memory>

#include "dexphase/control/core/hand_backend.hpp"
#include "dexphase/control/model/hand_model.hpp"
#include "dexphase/control/model/world_triggers.hpp"
#include "dexphase/control/spec/scene_spec.hpp"
#include "dexphase/sim/ground_truth.hpp"
#include "dexphase/sim/sensors.hpp"

class btMultiBodyDynamicsWorld;
class btMultiBody;

namespace dexphase::sim {

class World {
 public:
  // Build the world of `scene` with `hand` (both copied). Throws std::invalid_argument
  // when the physics rate is not a positive whole multiple of the control rate, the skin
  // accelerometer rate not a positive whole multiple of the control rate, or a shape or
  // a mass is unusable; std::logic_error when a process-global Bullet setting was changed
  // by someone else (bullet_globals.hpp).
  World(const control::SceneSpec& scene, const control::HandModel& hand);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  const control::SceneSpec& scene() const;
  const control::HandModel& hand() const;
  control::SensorLayout layout() const;
  double physics_dt_s() const;
  double control_period_s() const;
  int substeps_per_tick() const;
  Eigen::Isometry3d X_WB() const;  // the hand's base in the world

  // --- realtime: no allocation, no lock, no I/O ---
  // One control period under `cmd` (sized for the hand's dof; throws std::invalid_argument
  // otherwise). Per substep and joint the joint controllers apply
  //   tau = clamp(tau_ff + kp (q_des - q) + kd (qd_des - qd), +-effort_limit)
  // with the true joint state at the end of the substep (backward Euler in the gains, so
  // that stiff gains on light fingers stay stable; docs/simulation.md); the URDF joint
  // damping acts on top as a passive -damping * qd.
  void step(const control::HandCommand& cmd);
  // One bare Bullet substep: stepSimulation only, with the given joint torques and
  // nothing else (no law, sensors, contacts, disturbances or kinematic obstacles). The
  // benchmark's baseline; a world stepped this way is no longer a faithful simulation.
  void bare_substep(const Eigen::VectorXd& tau);
  // The same, holding the total joint torques of the last substep.
  void bare_substep();

  // The task's world marks (control::HandCommand::marks): a bit not seen before starts the
  // disturbances and obstacle motions anchored on it (world_triggers.hpp) from now,
  // time_s(). step() notes its command's marks too; SimHand notes each command's as it is
  // written, ahead of any command delay (realtime).
  void note_marks(std::uint64_t marks);
  const control::WorldTriggers& triggers() const;

  double time_s() const;                // simulated time at the end of the last substep
  std::chrono::nanoseconds stamp() const;  // the same, rounded to ns
  std::uint64_t substeps() const;       // physics substeps taken
  std::uint64_t ticks() const;          // control periods taken
  const control::SensorFrame& frame() const;  // the readings sampled at the end of the last step
  const GroundTruth& ground_truth() const;
  const Sensors& sensors() const;

  // --- tests and tools (not realtime) ---
  // Teleport the hand to (q, qd) and update Bullet's link frames and colliders.
  void set_joint_state(const Eigen::VectorXd& q, const Eigen::VectorXd& qd);
  // Pose of a HandModel link frame L in W from Bullet's own link frames.
  Eigen::Isometry3d link_pose_W(int link) const;
  // Linear velocity (W) of the point p_L fixed in link `link`, from Bullet's link velocities.
  Eigen::Vector3d link_point_velocity_W(int link, const Eigen::Vector3d& p_L) const;
  // Bullet's linear Jacobian (3 x dof, W, HandModel dof order) of the point p_L fixed in
  // `link`, from btMultiBody::fillContactJacobianMultiDof.
  Eigen::Matrix<double, 3, Eigen::Dynamic> link_point_jacobian_W(int link, const Eigen::Vector3d& p_L) const;
  // The hand's joint-space inertia M(q) (dof x dof) that the joint controllers use.
  Eigen::MatrixXd joint_inertia(const Eigen::VectorXd& q) const;
  // The skin accelerometer's sensing axis of a finger, in its tip link frame.
  Eigen::Vector3d skin_axis_L(int finger) const;

  btMultiBodyDynamicsWorld& bullet_world();
  btMultiBody& bullet_hand();
  int bullet_link(int model_link) const;  // -1 for the root (the multibody's base)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dexphase::sim
