// The description of a scene file: the hand, objects, table, obstacles, sensor models,
// scripted disturbances, physics settings, and the task. Plain data; the loader
// (scene_loader.hpp) fills it and checks it. Units are SI and named in the fields.
//
// The structs a scene file spells as maps declare their keys once, in `visit`
// (spec/fields.hpp): the loader reads them through it, `--set` paths are checked against
// it, and the member initialisers are the defaults of the file format.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "dexphase/control/spec/diagnostics.hpp"
#include "dexphase/control/model/hand_model.hpp"
#include "dexphase/control/spec/fields.hpp"
#include "dexphase/control/spec/task_spec.hpp"

namespace dexphase::control {

// the farthest a position may lie from the origin along each axis (m), and the largest
// gravity component (m/s^2): beyond them the collision trees and the solver break down
inline constexpr double kMaxPositionM = 1000.0;
inline constexpr double kMaxGravityM_per_s2 = 1000.0;
// the most vertices hand.mesh.max_hull_vertices may keep per collision mesh
inline constexpr double kMaxHullVertices = 10000.0;

struct PoseSpec {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // m
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero();  // roll, pitch, yaw (rad, URDF convention)
  Eigen::Isometry3d isometry() const;

  template <class A>
  void visit(A& a) {
    a("position", position, "m", Range::between(-kMaxPositionM, kMaxPositionM));
    a("rpy", rpy, "rad");
  }
};

// Contact compliance: absent means rigid contact.
struct ContactSpec {
  double stiffness = 0.0;  // N/m
  double damping = 0.0;    // N s/m

  template <class A>
  void visit(A& a) {
    a.required("stiffness", stiffness, "N/m", Range::positive_only());
    a("damping", damping, "N s/m", Range::at_least(0.0));
  }
};

// Surface texture that makes sliding contact vibrate (skin accelerometer model).
struct TextureSpec {
  double wavelength = 0.5e-3;  // m
  double amplitude = 5.0;  // vibration amplitude (m/s^2) per (m/s) of slip speed

  template <class A>
  void visit(A& a) {
    a("wavelength", wavelength, "m", Range::positive_only());
    a("amplitude", amplitude, "m/s^2 per m/s of slip", Range::at_least(0.0));
  }
};

struct ShapeSpec {
  Shape::Type type = Shape::Type::kBox;
  // box: full sides (x, y, z); cylinder/capsule: (radius, length, 0); sphere: (radius, 0, 0)
  Eigen::Vector3d size_m = Eigen::Vector3d::Zero();
};

struct ObjectSpec {
  std::string name;
  ShapeSpec shape;
  double mass = 0.1;  // kg
  PoseSpec pose;
  double friction = 0.8;
  double spinning_friction = 0.0;  // m
  double rolling_friction = 0.0;   // m
  double restitution = 0.0;
  std::optional<ContactSpec> contact;  // soft object when set
  TextureSpec texture;
  SourceLoc loc;
  std::string path;

  template <class A>
  void visit(A& a) {
    a.section("name");   // required; unique among the objects
    a.section("shape");  // required; its keys depend on its type
    a("mass", mass, "kg", Range::positive_only());
    a.nested("pose", pose);
    a("friction", friction, "", Range::at_least(0.0));
    a("spinning_friction", spinning_friction, "m", Range::at_least(0.0));
    a("rolling_friction", rolling_friction, "m", Range::at_least(0.0));
    a("restitution", restitution, "", Range::between(0.0, 1.0));
    a.optional("contact", contact);
    a.nested("texture", texture);
  }
};

// When a disturbance starts or an obstacle's waypoints begin, relative to the task instead
// of the run's clock (`at:`, docs/scene-format.md "Phase-relative timing"): `after_s` after
// the tick on which phase `phase` first became active, or on which event `event` first
// committed. Absent (`anchor` kNone): the element keeps its absolute time.
struct TriggerSpec {
  enum class Anchor { kNone, kPhase, kEvent };
  Anchor anchor = Anchor::kNone;
  std::string name;    // the phase or the event
  double after_s = 0.0;  // s, in [0, 86400]
  SourceLoc loc;       // of the `at` value
  bool present() const { return anchor != Anchor::kNone; }
};

struct WaypointSpec {
  double t = 0.0;                                      // s
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // m, in W

  template <class A>
  void visit(A& a) {
    a.required("t", t, "s", time_range());  // strictly after the waypoint before
    a.required("position", position, "m", Range::between(-kMaxPositionM, kMaxPositionM));
  }
};

// What the controller's world model holds of an obstacle or of the table (`model:`,
// docs/scene-format.md "World model"). The simulation always has the true one; only the
// parts that read the geometry (link_clearance) see the model: an unknown obstacle is
// absent from it, a displaced one sits `offset` away from the truth.
struct WorldModelSpec {
  bool known = true;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // m, in W: model pose = true pose + offset
  SourceLoc loc;                                      // of the `model` value; unknown when absent
};

struct ObstacleSpec {
  std::string name;
  ShapeSpec shape;
  PoseSpec pose;
  double friction = 0.5;
  std::optional<ContactSpec> contact;
  std::vector<WaypointSpec> waypoints;  // kinematic obstacle when non-empty (piecewise linear in time)
  TriggerSpec at;  // with waypoints: their times count from this instant (absent: from t = 0)
  WorldModelSpec model;                 // known (where it is), unknown, or {offset: [dx, dy, dz]}
  SourceLoc loc;
  std::string path;

  template <class A>
  void visit(A& a) {
    a.section("name");   // required; unique among the obstacles
    a.section("shape");  // required; its keys depend on its type
    a.nested("pose", pose);
    a("friction", friction, "", Range::at_least(0.0));
    a.optional("contact", contact);
    a.list("waypoints", waypoints);
    a.section("at");     // {phase: P | event: E, after_s: S}: the waypoints' time origin
    a.section("model");  // known | unknown | {offset: [dx, dy, dz]}
  }
};

struct TableSpec {
  bool present = false;
  double height = 0.0;                               // z of the top surface in W (m)
  Eigen::Vector3d size{0.6, 0.6, 0.05};              // m
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  // x, y in W (m)
  double friction = 0.6;
  std::optional<ContactSpec> contact;
  TextureSpec texture;
  WorldModelSpec model;  // what the controller's world model holds of the table

  template <class A>
  void visit(A& a) {
    a("height", height, "m", Range::between(-kMaxPositionM, kMaxPositionM));
    a.section("size");    // 3 side lengths
    a.section("center");  // [x, y]
    a("friction", friction, "", Range::at_least(0.0));
    a.optional("contact", contact);
    a.nested("texture", texture);
    a.section("model");  // known | unknown | {offset: [dx, dy, dz]}
  }
};

struct HandSpec {
  std::string urdf;  // absolute after loading (relative paths resolve against the scene file)
  PoseSpec base;     // X_WB
  // declared fingers (only these are fingers when any is declared): name, tip_link and
  // optionally tip_point, pad_normal and links
  std::vector<FingerHint> fingers;
  // initial joint positions by joint name; others start at 0, or at the nearest limit
  // when 0 is outside the joint's range (the loader appends those, with a warning)
  std::vector<std::pair<std::string, double>> initial_q;
  double fingertip_friction = 1.0;
  double fingertip_spinning_friction = 0.003;  // m
  std::optional<ContactSpec> fingertip_contact;  // soft fingertip skin when set
  // folders package:// mesh names are found in, before DEXPHASE_PACKAGE_PATH and
  // ROS_PACKAGE_PATH (absolute after loading: relative ones resolve against the scene file)
  std::vector<std::string> package_path;
  // collision geometry that replaces a link's URDF collisions, by link name (shapes in the
  // link frame), and where the scene gives each link
  std::map<std::string, std::vector<Shape>> collision;
  std::map<std::string, SourceLoc> collision_locs;
  int max_hull_vertices = kDefaultMaxHullVertices;  // of each collision mesh's convex hull
  bool mesh_per_part = false;  // hand.mesh.decomposition: per_part (else hull: one per file)
  std::string palm_link;          // the palm link (empty: the URDF's root); links fixed to it are palm
  // joint limits that replace the URDF's, by joint name: [lower, upper] (rad or m), and
  // where the scene gives each joint
  std::map<std::string, std::pair<double, double>> joint_limits;
  std::map<std::string, SourceLoc> joint_limit_locs;
  double default_density = 1000.0;  // kg/m^3, for the mass of moving links without an <inertial>
  SourceLoc loc;

  template <class A>
  void visit(A& a) {
    a.section("urdf");  // required, and resolved against the scene file
    a.nested("base", base);
    a.section("fingers");
    a.section("initial_q");
    a.section("package_path");  // a list of folders
    a.section("collision");     // a map of link names to lists of shapes
    a.section("joint_limits");  // a map of joint names to [lower, upper]
    a.group("mesh", [&](auto& g) {
      g("max_hull_vertices", max_hull_vertices, "vertices", Range::between(4.0, kMaxHullVertices));
      g.section("decomposition");  // hull or per_part
    });
    a.group("fingertip", [&](auto& g) {
      g("friction", fingertip_friction, "", Range::at_least(0.0));
      g("spinning_friction", fingertip_spinning_friction, "m", Range::at_least(0.0));
      g.optional("contact", fingertip_contact);
    });
    a("palm_link", palm_link, "link name");
    a("default_density", default_density, "kg/m^3", Range::positive_at_most(1e5));
  }
};

struct SensorSpec {
  // joint encoders
  double encoder_resolution = 1e-5;  // rad
  double encoder_noise = 0.0;        // rad
  double joint_torque_noise = 0.0;   // N m
  // fingertip force sensor
  double tip_force_bandwidth_hz = 200.0;
  double tip_force_noise = 0.0;  // N
  // skin accelerometer
  double skin_accel_rate_hz = 4000.0;  // a multiple of the control rate
  double skin_accel_noise = 0.0;  // m/s^2
  double skin_accel_gain = 1.0;  // m/s^2 per m/s^2 of contact-point acceleration
  // stress-rate sensor
  double stress_rate_bandwidth_hz = 200.0;
  double stress_rate_noise = 0.0;         // kPa/s
  double stress_rate_contact_area = 5e-5;  // m^2

  template <class A>
  void visit(A& a) {
    a.group("encoder", [&](auto& g) {
      g("resolution", encoder_resolution, "rad", Range::at_least(0.0));
      g("noise", encoder_noise, "rad", Range::at_least(0.0));
    });
    a.group("joint_torque", [&](auto& g) { g("noise", joint_torque_noise, "N m", Range::at_least(0.0)); });
    a.group("tip_force", [&](auto& g) {
      g("bandwidth_hz", tip_force_bandwidth_hz, "Hz", rate_range());
      g("noise", tip_force_noise, "N", Range::at_least(0.0));
    });
    a.group("skin_accel", [&](auto& g) {
      g("rate_hz", skin_accel_rate_hz, "Hz, a whole multiple of task.control_rate_hz", rate_range());
      g("noise", skin_accel_noise, "m/s^2", Range::at_least(0.0));
      g("gain", skin_accel_gain, "m/s^2 per m/s^2", Range::at_least(0.0));
    });
    a.group("stress_rate", [&](auto& g) {
      g("bandwidth_hz", stress_rate_bandwidth_hz, "Hz", rate_range());
      g("noise", stress_rate_noise, "kPa/s", Range::at_least(0.0));
      g("contact_area", stress_rate_contact_area, "m^2", Range::positive_only());
    });
  }
};

struct DisturbanceSpec {
  enum class Type { kImpulse, kForceProfile, kPull };
  std::string name;
  Type type = Type::kImpulse;
  std::string object = "object";
  double t = 0.0;                                     // start time (s), unless `at` is given
  TriggerSpec at;                                     // phase-relative start instead of `t`
  double duration = 0.0;                              // force profile / pull (s)
  Eigen::Vector3d impulse = Eigen::Vector3d::Zero();  // impulse (N s)
  Eigen::Vector3d force = Eigen::Vector3d::Zero();    // force profile / pull, the peak (N)
  Eigen::Vector3d point = Eigen::Vector3d::Zero();    // application point, object frame (m)
  SourceLoc loc;
  std::string path;

  // the keys a type does not use are left unread (FieldReader::leave) by the reader
  template <class A>
  void visit(A& a) {
    a.section("name");  // required; unique among the disturbances
    a.section("type");  // required: impulse, pull or force_profile
    a("object", object, "object name");
    a("t", t, "s", time_range());  // this or `at` (the loader requires exactly one)
    a.section("at");                // {phase: P | event: E, after_s: S}
    a("point", point, "m", Range::between(-kMaxPositionM, kMaxPositionM));
    a.required("impulse", impulse, "N s");                    // impulse
    a.required("duration", duration, "s", duration_range());  // pull and force profile
    a.required("force", force, "N");                          // pull and force profile
  }
};

struct PhysicsSpec {
  double rate_hz = 4000.0;  // a whole multiple of the control rate
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};  // m/s^2, in W
  int solver_iterations = 50;
  // the solver stops iterating once its least-squares residual is below this (Bullet's
  // m_leastSquaresResidualThreshold); 0: always solver_iterations iterations
  double solver_residual = 1e-10;
  std::uint64_t seed = 1;
  // the simulated hand applies each command this many control periods after it was
  // written (0: on the next step), to try a task against a bus's delay before hardware
  int command_delay_periods = 0;

  template <class A>
  void visit(A& a) {
    a("rate_hz", rate_hz, "Hz, a whole multiple of task.control_rate_hz", rate_range());
    a("gravity", gravity, "m/s^2", Range::between(-kMaxGravityM_per_s2, kMaxGravityM_per_s2));
    a("solver_iterations", solver_iterations, "", Range::at_least(1.0));
    a("solver_residual", solver_residual, "", Range::between(0.0, 1.0));
    a("command_delay_periods", command_delay_periods, "control periods", Range::between(0.0, 16.0));
    a("seed", seed, "");
  }
};

// How the scene's HIL sessions name their DDS topics and types (docs/scene-format.md, `dds`;
// docs/hil.md, "ROS 2"): read by `dexphase run --backend dds` and `dexphase plant
// --transport dds`, whose --naming and --namespace take precedence. Plain names: control/
// knows nothing of DDS.
struct DdsSpec {
  std::string naming = "dexphase";        // dexphase or ros2
  std::string ros_namespace = "dexphase"; // the ROS 2 namespace (ros2 naming)
  SourceLoc naming_loc, namespace_loc;    // where the keys were given (empty: not given)

  template <class A>
  void visit(A& a) {
    a("naming", naming, "dexphase or ros2");
    a("namespace", ros_namespace, "a ROS 2 namespace");
  }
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

    template <class A>
    void visit(A& a) {
      a.required("phase", phase, "phase name");
      a("object", object, "object name");
      a("force_n", force_n, "N", Range::positive_only());
      a("band", band, "a fraction of force_n", Range::between(0.0, 1.0));
    }
  } transition;

  template <class A>
  void visit(A& a) {
    a.nested("transition", transition);  // read when given
  }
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
  DdsSpec dds;
  TaskSpec task;

  // the keys of a scene file, in the order the loader reads them
  template <class A>
  void visit(A& a) {
    a.section("name");  // a declared name, checked against kNameRule
    a("duration_s", duration_s, "s", duration_range());
    a.nested("hand", hand);
    a.list("objects", objects);
    a.nested("table", table);  // read when given
    a.list("obstacles", obstacles);
    a.nested("sensors", sensors);
    a.list("disturbances", disturbances);
    a.nested("physics", physics);
    a.nested("metrics", metrics);
    a.nested("dds", dds);
    a.nested("task", task);
  }
};

}  // namespace dexphase::control
