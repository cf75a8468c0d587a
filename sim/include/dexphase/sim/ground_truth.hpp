// Ground truth of a simulated world: what really happened, for test oracles and logs.
//
// Never handed to the controller: a real hand has no such sensor. `World` refreshes the
// joint state, contacts, fingertip contacts and distances after every physics substep,
// and the object and obstacle states at the end of every control period; after a step
// everything describes its last substep. Frames: W is the world. Forces in N, lengths in m.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>
#include <string>
#include <vector>

namespace dexphase::sim {

// One body of the world, as a contact names it.
struct BodyRef {
  enum class Kind { kNone, kHandLink, kObject, kObstacle, kTable };
  Kind kind = Kind::kNone;
  int index = -1;  // HandModel link, object or obstacle index; 0 for the table
  bool operator==(const BodyRef& o) const { return kind == o.kind && index == o.index; }
};
const char* to_string(BodyRef::Kind k);

// One contact point between two bodies (a Bullet manifold point that touches or
// carries a force). `normal_W` points from b into a; `force_on_a_W` is the contact force
// (normal and friction) that b exerts on a; b feels the opposite force.
struct ContactPoint {
  BodyRef a, b;
  Eigen::Vector3d position_W = Eigen::Vector3d::Zero();  // midpoint of the two surface points
  Eigen::Vector3d normal_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d force_on_a_W = Eigen::Vector3d::Zero();
  double normal_force_n = 0.0;  // >= 0
  double distance_m = 0.0;      // Bullet's signed contact distance; < 0 is penetration
};

// The strongest contact on one fingertip link, if any.
struct TipContact {
  bool touching = false;
  BodyRef other;
  Eigen::Vector3d position_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_W = Eigen::Vector3d::Zero();  // into the fingertip
  double normal_force_n = 0.0;  // sum over all of the tip link's contact points
  double slip_speed_m_per_s = 0.0;  // tangential speed of the tip surface relative to `other` at the point
};

struct ObjectState {
  std::string name;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();      // linear velocity of the object's origin (m/s)
  Eigen::Vector3d omega_W = Eigen::Vector3d::Zero();  // angular velocity (rad/s)
  // sum of the contact forces the table and the obstacles exert on the object
  Eigen::Vector3d world_contact_force_W = Eigen::Vector3d::Zero();
};

// What one physics substep of the last control period saw: the onsets of events inside a
// period at the physics rate (the experiment's true event times, docs/event-detection.md).
struct SubstepTruth {
  double t_s = 0.0;                   // the substep's end time
  bool object_world_contact = false;  // any object touches (or is loaded by) the table or an obstacle
  bool link_world_contact = false;    // any hand link touches (or is loaded by) the table or an obstacle
  double link_world_distance_m = std::numeric_limits<double>::infinity();  // smallest link-obstacle/table contact distance
  double max_slip_m_per_s = 0.0;      // largest fingertip slip speed
};

struct GroundTruth {
  double t_s = 0.0;
  std::vector<SubstepTruth> substeps;  // the substeps of the last control period, in order
  Eigen::VectorXd q, qd;     // true joint positions and velocities (HandModel order)
  Eigen::VectorXd tau;       // joint torque applied by the joint controllers (after the effort clamp)
  std::vector<ObjectState> objects;            // scene order
  std::vector<Eigen::Isometry3d> obstacles_X;  // scene order (kinematic ones move)
  std::vector<ContactPoint> contacts;          // every touching or loaded contact point
  std::vector<TipContact> tips;                // per finger (HandModel order)
  // per (HandModel link, obstacle column): the smallest Bullet contact distance between
  // them, +inf when Bullet has no contact point for the pair (they are farther apart than
  // the contact breaking threshold). Columns: the scene's obstacles, then the table.
  // The palm (fixed base) and static obstacles are never paired: both are fixed.
  Eigen::MatrixXd link_obstacle_distance_m;

  // penetration depth (m, >= 0) of a link into an obstacle column
  double penetration_m(int link, int column) const {
    const double d = link_obstacle_distance_m(link, column);
    return d < 0.0 ? -d : 0.0;
  }
  int table_column() const { return static_cast<int>(obstacles_X.size()); }
  static constexpr double kNoContact = std::numeric_limits<double>::infinity();
};

}  // namespace dexphase::sim
