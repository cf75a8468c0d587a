// The description of a scene file: the hand, objects, table, obstacles, sensor models,
// scripted disturbances, physics settings, and the task. Plain data; the loader
// (scene_loader.hpp) fills it and checks it. Units are SI and named in the fields.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "dexphase/control/spec/diagnostics.hpp"
#include "dexphase/control/model/hand_model.hpp"
#include "dexphase/control/spec/task_spec.hpp"

namespace dexphase::control {

struct PoseSpec {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d rpy_rad = Eigen::Vector3d::Zero();  // roll, pitch, yaw (URDF convention)
  Eigen::Isometry3d isometry() const;
};

// Contact compliance: absent means rigid contact.
struct ContactSpec {
  double stiffness_n_per_m = 0.0;
  double damping_n_s_per_m = 0.0;
};

// Surface texture that makes sliding contact vibrate (skin accelerometer model).
struct TextureSpec {
  double wavelength_m = 0.5e-3;
  double amplitude_m_per_s2 = 5.0;  // vibration amplitude per (m/s) of slip speed
};

struct ShapeSpec {
  Shape::Type type = Shape::Type::kBox;
  // box: full sides (x, y, z); cylinder/capsule: (radius, length, 0); sphere: (radius, 0, 0)
  Eigen::Vector3d size_m = Eigen::Vector3d::Zero();
};

struct ObjectSpec {
  std::string name;
  ShapeSpec shape;
  double mass_kg = 0.1;
  PoseSpec pose;
  double friction = 0.8;
  double spinning_friction_m = 0.0;
  double rolling_friction_m = 0.0;
  double restitution = 0.0;
  std::optional<ContactSpec> contact;  // soft object when set
  TextureSpec texture;
  SourceLoc loc;
  std::string path;
};

struct WaypointSpec {
  double t_s = 0.0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
};

struct ObstacleSpec {
  std::string name;
  ShapeSpec shape;
  PoseSpec pose;
  double friction = 0.5;
  std::optional<ContactSpec> contact;
  std::vector<WaypointSpec> waypoints;  // kinematic obstacle when non-empty (piecewise linear in time)
  SourceLoc loc;
  std::string path;
};

struct TableSpec {
  bool present = false;
  double height_m = 0.0;  // z of the top surface in W
  Eigen::Vector3d size_m{0.6, 0.6, 0.05};
  Eigen::Vector2d center_xy_m = Eigen::Vector2d::Zero();
  double friction = 0.6;
  std::optional<ContactSpec> contact;
  TextureSpec texture;
};

struct HandSpec {
  std::string urdf;  // absolute after loading (relative paths resolve against the scene file)
  PoseSpec base;     // X_WB
  std::vector<FingerHint> fingers;
  // initial joint positions by joint name (others start at 0)
  std::vector<std::pair<std::string, double>> initial_q;
  double fingertip_friction = 1.0;
  double fingertip_spinning_friction_m = 0.003;
  std::optional<ContactSpec> fingertip_contact;  // soft fingertip skin when set
  SourceLoc loc;
};

struct SensorSpec {
  // joint encoders
  double encoder_resolution_rad = 1e-5;
  double encoder_noise_rad = 0.0;
  double joint_torque_noise_nm = 0.0;
  // fingertip force sensor
  double tip_force_bandwidth_hz = 200.0;
  double tip_force_noise_n = 0.0;
  // skin accelerometer
  double skin_accel_rate_hz = 4000.0;  // a multiple of the control rate
  double skin_accel_noise_m_per_s2 = 0.0;
  double skin_accel_gain = 1.0;  // m/s^2 per m/s^2 of contact-point acceleration
  // stress-rate sensor
  double stress_rate_bandwidth_hz = 200.0;
  double stress_rate_noise_kpa_per_s = 0.0;
  double skin_contact_area_m2 = 5e-5;
};

struct DisturbanceSpec {
  enum class Type { kImpulse, kForceProfile, kPull };
  std::string name;
  Type type = Type::kImpulse;
  std::string object = "object";
  double t_s = 0.0;                                       // start time
  double duration_s = 0.0;                                // force profile / pull
  Eigen::Vector3d impulse_n_s = Eigen::Vector3d::Zero();  // impulse
  Eigen::Vector3d force_n = Eigen::Vector3d::Zero();      // force profile / pull (peak)
  Eigen::Vector3d point_m = Eigen::Vector3d::Zero();      // application point, object frame
  SourceLoc loc;
  std::string path;
};

struct PhysicsSpec {
  double physics_rate_hz = 4000.0;  // a whole multiple of the control rate
  Eigen::Vector3d gravity_m_per_s2{0.0, 0.0, -9.81};
  int solver_iterations = 50;
  std::uint64_t seed = 1;
  // the simulated hand applies each command this many control periods after it was
  // written (0: on the next step), to try a task against a bus's delay before hardware
  int command_delay_periods = 0;
};

// What a run measures beyond its default metrics (docs/scene-format.md, `metrics`).
struct MetricsSpec {
  // The free-motion -> contact transition of the paper's Figure 5: the object/world force
  // after the contact phase `phase` was entered, against `force_n`.
  struct Transition {
    bool present = false;
    std::string phase;           // the contact phase (its entry is the commitment)
    std::string object = "object";
    double force_n = 2.0;        // the object/world force the startup ramps to (N)
    double band = 0.05;          // settled: within band x force_n from then on
    SourceLoc loc;
  } transition;
};

struct SceneSpec {
  std::string file;  // absolute path of the scene file ("" when loaded from a string)
  std::string name;  // scene name (default: the file's stem)
  HandSpec hand;
  std::vector<ObjectSpec> objects;
  TableSpec table;
  std::vector<ObstacleSpec> obstacles;
  SensorSpec sensors;
  std::vector<DisturbanceSpec> disturbances;
  PhysicsSpec physics;
  double duration_s = 10.0;  // longest run before `aborted`
  MetricsSpec metrics;
  TaskSpec task;
};

}  // namespace dexphase::control
