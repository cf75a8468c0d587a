// HandModel: the kinematic and inertial description of a multi-fingered hand, built from
// URDF. One model is shared by the controller's kinematics and the simulator's multibody,
// so the two cannot disagree. Immutable once built.
//
// Frames: B is the hand's base (palm root link), L a link frame, W the world. All
// kinematics here are in B; the scene places B in W (`X_WB`).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dexphase/control/spec/diagnostics.hpp"

namespace dexphase::control {

enum class JointType { kRevolute, kPrismatic, kFixed };

// The convex hull of a collision mesh, in its shape's frame (the URDF <mesh>'s scale
// applied). FCL's Convex and Bullet's btConvexHullShape are both built from these
// vertices, so the controller and the simulator collide the same solid.
struct ConvexMesh {
  std::vector<Eigen::Vector3d> vertices;     // the hull's vertices, m
  std::vector<std::array<int, 3>> triangles;  // indices into vertices, counter-clockwise seen from outside
  std::string file;                          // the mesh file it was made from (resolved path)
  std::size_t source_vertices = 0;           // vertices of the mesh file (all its parts)
  std::size_t hull_vertices = 0;             // vertices of the full hull, before any cap
  bool capped() const { return vertices.size() < hull_vertices; }

  // Volume, centroid and inertia about the centroid of the hull as a solid of unit
  // density (multiply the inertia by the mass / volume), by decomposition into
  // tetrahedra; all in the shape frame.
  struct MassProperties {
    double volume_m3 = 0.0;
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // m^5 (kg m^2 per kg/m^3)
  };
  MassProperties mass_properties() const;
};

// A collision or visual primitive, in its link's frame.
struct Shape {
  enum class Type { kBox, kCylinder, kSphere, kCapsule, kMesh };
  Type type = Type::kBox;
  // box: full side lengths (x, y, z); cylinder and capsule: (radius, length, 0), axis z;
  // sphere: (radius, 0, 0); mesh: the scale applied to the file's coordinates
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  Eigen::Isometry3d X_LS = Eigen::Isometry3d::Identity();  // shape frame in link frame
  std::shared_ptr<const ConvexMesh> mesh;  // kMesh: its convex hull (vertices already scaled)
};

struct Inertial {
  double mass_kg = 0.0;
  Eigen::Isometry3d X_LC = Eigen::Isometry3d::Identity();  // centre-of-mass frame in link frame
  Eigen::Matrix3d inertia_C = Eigen::Matrix3d::Zero();      // about the CoM, in frame C (kg m^2)
};

struct Link {
  std::string name;
  int parent_joint = -1;  // index into joints(); -1 for the root link
  Inertial inertial;
  std::vector<Shape> collisions;
  // the link that heads this link's rigid body: links joined by fixed joints move as one
  // body (physics engines merge them), headed by the one nearest the root
  int body = -1;
};

struct Joint {
  std::string name;
  JointType type = JointType::kFixed;
  int parent_link = -1;
  int child_link = -1;
  Eigen::Isometry3d X_PJ = Eigen::Isometry3d::Identity();  // joint frame in parent link frame (q = 0)
  Eigen::Vector3d axis_J = Eigen::Vector3d::UnitZ();       // unit axis in the joint frame
  double lower = 0.0, upper = 0.0;  // rad or m; lower == upper == 0 for fixed joints
  double effort_limit = 0.0;        // N m or N
  double velocity_limit = 0.0;      // rad/s or m/s
  double damping = 0.0;             // N m s/rad, from <dynamics>
  int dof = -1;                     // index into q; -1 for fixed joints; a follower's is its leader's
  // A URDF <mimic> follower has no entry of its own in q: it moves with its leader,
  //   q_this = mimic_multiplier * q[dof] + mimic_offset
  // (the simulator couples the two; the actuator drives the leader only).
  int mimic_of = -1;              // the leader's index into joints(); -1 unless a follower
  double mimic_multiplier = 1.0;  // 1 and 0 unless a follower
  double mimic_offset = 0.0;

  bool is_follower() const { return mimic_of >= 0; }
  // this joint's position at configuration q (moving joints only)
  double position(const Eigen::VectorXd& q) const {
    return is_follower() ? mimic_multiplier * q[dof] + mimic_offset : q[dof];
  }
};

// A finger: the chain of moving joints from the palm to a fingertip link.
struct Finger {
  std::string name;
  std::vector<int> dofs;          // q indices, palm to tip, each once (followers add their leader's)
  std::vector<int> links;         // link indices along the chain, palm side first, tip last
  int tip_link = -1;
  Eigen::Vector3d p_tip_L = Eigen::Vector3d::Zero();  // fingertip contact point in the tip link frame
  // outward unit normal of the pad in the tip link frame: declared, else the direction the
  // contact point moves when the finger's last joint flexes at q = 0 (-z when it does not move)
  Eigen::Vector3d pad_normal_L = -Eigen::Vector3d::UnitZ();
};

// A finger as a scene declares it (hand.fingers). When any is declared, only the declared
// fingers are fingers.
struct FingerHint {
  std::string name;      // finger name used by task files
  std::string tip_link;  // its tip link
  std::optional<Eigen::Vector3d> tip_point_L{};   // the pad centre in the tip link frame (m)
  std::optional<Eigen::Vector3d> pad_normal_L{};  // outward pad normal in the tip link frame, not zero
  // the links of the finger (contact attribution, self-collision) when the tree does not
  // say, e.g. a four-bar linkage; empty: the chain from the palm to the tip
  std::vector<std::string> links{};
  SourceLoc loc{};  // of the declaration; unknown (line 0): the URDF file
};

// The most hull vertices a collision mesh keeps by default (hand.mesh.max_hull_vertices).
inline constexpr int kDefaultMaxHullVertices = 64;

// What a scene adds to the URDF when it loads a hand. Defaults load the URDF as it is.
struct HandLoadOptions {
  std::vector<FingerHint> fingers;  // finger names (and, declared, their pads)
  // Folders `package://PKG/...` mesh names are looked up in, before the environment's
  // DEXPHASE_PACKAGE_PATH and ROS_PACKAGE_PATH (absolute, or relative to the working folder).
  std::vector<std::string> package_path{};
  // Collision geometry by link name that replaces the URDF's: those links' <collision>
  // elements are not read (their mesh files not opened). Where the scene names each link
  // (for an unknown name's diagnostic; the URDF file when absent).
  std::map<std::string, std::vector<Shape>> collision{};
  std::map<std::string, SourceLoc> collision_locs{};
  // Limits [lower, upper] by joint name that replace the URDF's <limit> range (its effort
  // and velocity stay), e.g. a mimic follower whose URDF range contradicts its multiplier.
  // Where the scene names each joint.
  std::map<std::string, std::pair<double, double>> joint_limits{};
  std::map<std::string, SourceLoc> joint_limit_locs{};
  // A mesh's hull keeps at most this many vertices (a farthest-point subset, with a warning).
  int max_hull_vertices = kDefaultMaxHullVertices;
  // One hull per part of a mesh file (its sub-meshes: e.g. a concave part modelled as
  // convex pieces) instead of one for the whole file.
  bool mesh_per_part = false;
  std::string palm_link{};          // the palm (empty: the root link); links fixed to it are palm
  double default_density_kg_m3 = 1000.0;  // for moving links without an <inertial>
  // Warnings (what was assumed where the URDF is silent) go here when set; errors are
  // thrown as LoadError either way.
  Diagnostics* warnings = nullptr;
};

class HandModel {
 public:
  // Parse a URDF file or string. Fingers are those `options.fingers` declares, else the
  // chains from the palm to every leaf link below it that has at least one moving joint on
  // its path, named by the tip link's name without a trailing "_tip" or "_tip_link".
  // What is assumed where the URDF is silent goes to `options.warnings`. Throws LoadError
  // (diagnostics name the file and the element).
  static HandModel from_urdf_file(const std::string& path, const HandLoadOptions& options = {});
  static HandModel from_urdf_string(const std::string& urdf, const std::string& source_name,
                                    const HandLoadOptions& options = {});

  const std::string& name() const { return name_; }
  const std::string& source() const { return source_; }
  const std::vector<Link>& links() const { return links_; }
  const std::vector<Joint>& joints() const { return joints_; }
  const std::vector<Finger>& fingers() const { return fingers_; }
  // Entries of q: the actuated joints (moving joints that are not mimic followers).
  int dof() const { return dof_; }
  // The joint that drives q[i] (never a follower).
  const Joint& dof_joint(int i) const { return joints_[static_cast<std::size_t>(dof_joints_[static_cast<std::size_t>(i)])]; }
  // Names of q's entries in order.
  std::vector<std::string> dof_names() const;

  // -1 when absent.
  int link_index(const std::string& name) const;
  int joint_index(const std::string& name) const;
  int finger_index(const std::string& name) const;
  // dof index of a joint by name, -1 when absent, fixed or a mimic follower.
  int dof_index(const std::string& joint_name) const;

  // Stable 64-bit FNV-1a hash (hex) of everything that matters to control: joint names,
  // types, axes, origins, limits, mimic couplings, link inertias and the finger layout.
  std::string hash() const;

  // --- kinematics (realtime: no allocation when outputs are presized) ---

  // X_BL for every link at configuration q. `X_BL` must hold links().size() entries.
  void forward_kinematics(const Eigen::VectorXd& q, std::vector<Eigen::Isometry3d>& X_BL) const;
  // Linear Jacobian (3 x dof) of the point p_L fixed in link `link`, in frame B, given
  // the link poses from forward_kinematics at the same q. A follower on the path adds
  // its multiplier times its own column to its leader's.
  void point_jacobian(const std::vector<Eigen::Isometry3d>& X_BL, int link, const Eigen::Vector3d& p_L,
                      Eigen::Matrix<double, 3, Eigen::Dynamic>& J_B) const;
  // Joint torques that hold the hand still against gravity g_B (m/s^2, in B).
  void gravity_torques(const std::vector<Eigen::Isometry3d>& X_BL, const Eigen::Vector3d& g_B,
                       Eigen::VectorXd& tau) const;
  // Joint-space inertia M(q) (dof x dof, symmetric positive definite for a hand whose
  // moving links all have mass), given the link poses from forward_kinematics at q:
  //   M = sum over links of  m J_v^T J_v + J_w^T I_B J_w
  // with J_v, J_w the linear Jacobian of the link's centre of mass and its angular
  // Jacobian in B (a follower adds its multiplier times its own column to its leader's),
  // I_B the link's inertia about its centre of mass in B. The base is fixed. No allocation
  // when M is already dof x dof.
  void mass_matrix(const std::vector<Eigen::Isometry3d>& X_BL, Eigen::MatrixXd& M) const;

 private:
  std::string name_;
  std::string source_;
  std::vector<Link> links_;
  std::vector<Joint> joints_;  // topological order: a joint's parent link precedes its child
  std::vector<Finger> fingers_;
  std::vector<int> dof_joints_;
  int dof_ = 0;
  std::vector<char> pad_declared_;  // per finger: the scene declared its pad normal (then hashed)
};

}  // namespace dexphase::control
