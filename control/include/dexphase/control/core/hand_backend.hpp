// HandBackend: the one seam between the controller and a hand (the paper's "low level
// data manager"). Implementations: sim::SimHand (Bullet), bridge::DdsHand,
// bridge::CanHand. Plain structs and std::chrono only: no simulator or middleware types.
//
// The controller sees only what sensors on a real hand report. Simulation ground truth
// never crosses this interface.
#pragma once

#include <Eigen/Core>
#include <chrono>
#include <cstdint>
#include <string>

namespace dexphase::control {

// Sizes of the sensor and command vectors, fixed for a session.
struct SensorLayout {
  int dof = 0;                    // joints
  int fingers = 0;                // fingertips (each with force, skin and stress sensors)
  int skin_samples_per_tick = 1;  // skin-accelerometer samples delivered per control tick
};

// One control period's sensor readings.
struct SensorFrame {
  std::chrono::nanoseconds stamp{0};  // hand clock at sampling
  std::uint64_t sequence = 0;
  Eigen::VectorXd q;    // joint positions (rad or m), dof
  Eigen::VectorXd qd;   // joint velocities (rad/s or m/s), dof
  Eigen::VectorXd tau;  // measured joint torques (N m or N), dof
  Eigen::Matrix<double, 3, Eigen::Dynamic> tip_force;  // N, force the object exerts on each tip, in the tip link frame (3 x fingers)
  Eigen::MatrixXd skin_accel;  // m/s^2, skin normal acceleration, fingers x samples_per_tick, oldest first
  Eigen::VectorXd stress_rate; // kPa/s, rate of change of normal stress at each fingertip skin

  // Size every vector for `layout` and zero it (not realtime: may allocate).
  void resize(const SensorLayout& layout);
  // Copying a frame into one sized for the same layout (`a = b`) is realtime: Eigen keeps
  // the storage and copies the values, no allocation (tests/control/core/tick_alloc_test.cpp).
};

// One control period's actuator command, per joint:
//   tau = tau_ff + kp (q_des - q) + kd (qd_des - qd)
// closed by the hand's joint controllers at their own rate. Torque control is kp = kd = 0.
struct HandCommand {
  std::chrono::nanoseconds stamp{0};
  std::uint64_t sequence = 0;
  // The task's world marks: bit i set from the tick on which the scene's i-th world
  // anchor (world_triggers.hpp: a phase first active, an event first committed) happened.
  // A hand ignores them; a simulated world (sim::World, `dexphase plant`) starts its
  // phase-relative disturbances and obstacle motions from them. Bits are only ever set.
  std::uint64_t marks = 0;
  Eigen::VectorXd tau_ff;  // N m or N
  Eigen::VectorXd q_des;   // rad or m
  Eigen::VectorXd qd_des;  // rad/s or m/s
  Eigen::VectorXd kp;      // N m/rad or N/m
  Eigen::VectorXd kd;      // N m s/rad or N s/m

  // Size for `dof` joints and zero (not realtime).
  void resize(int dof);
  // Zero torque, zero gains (realtime).
  void relax();
};

// A hand's lifecycle in physical terms.
enum class HandState {
  kInactive,  // sensors flow, commands refused
  kActive,    // commands flow
  kStopping,  // going to a safe state; commands refused
  kFault,     // unusable until reset; the reason is in fault_reason()
};
const char* to_string(HandState s);

class HandBackend {
 public:
  virtual ~HandBackend() = default;

  // --- non-realtime ---
  virtual SensorLayout layout() const = 0;
  // Inactive -> active. Returns false and sets `why` when refused.
  virtual bool activate(std::string* why) = 0;
  // Any state -> inactive (commands stop; the hand's own safety behaviour applies).
  virtual void deactivate() = 0;
  virtual std::string fault_reason() const { return {}; }

  // --- realtime: part of the control tick; must not allocate, block or do I/O ---
  virtual HandState state() const = 0;
  // Latest sensor frame into `out` (presized with layout()). Returns false when no frame
  // newer than the last one read has arrived; `out` then keeps the previous values.
  virtual bool read(SensorFrame& out) = 0;
  // Returns false when the command is refused (not active).
  virtual bool write(const HandCommand& cmd) = 0;
};

}  // namespace dexphase::control
