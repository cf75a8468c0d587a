// The world of a loaded dexphase scene as a MuJoCo model (MJCF text), for mujoco_bench:
// the same HandModel (bodies, joints with their axes, limits and damping, masses and
// inertias, collision primitives, mimic couplings), objects, table and static obstacles,
// at the scene's physics rate, with a joint-space PD actuator on every actuated joint.
//
// What carries over exactly and what cannot (docs/simulation.md, "The peer: MuJoCo"):
//   - geometry, poses, masses and inertias: exactly (MJCF body frame = URDF link frame,
//     joint at the body origin, inertia given in the link frame; links joined by fixed
//     joints are jointless child bodies, welded to their parent as Bullet merges them);
//   - which pairs collide: as sim::World's filter (a finger's links never meet each other
//     or the palm; links of different fingers do; links of no finger meet no hand link;
//     static bodies never meet each other), through <exclude> pairs;
//   - friction: Bullet multiplies the two surfaces' coefficients, MuJoCo takes the
//     higher-priority geom's; each geom carries the product for the pair that matters
//     (object: object x fingertip; table: table x object; obstacle: obstacle x fingertip),
//     with priorities table 2 > object, obstacles 1 > hand 0; torsional friction
//     (condim 4) the same way from the spinning frictions;
//   - contact softness: not mapped. MuJoCo's contacts are soft by construction (solref,
//     solimp at MuJoCo's defaults); Bullet's are rigid except the fingertip skin
//     (hand.fingertip.contact), which has no exact MuJoCo counterpart;
//   - joint PD: MuJoCo's `general` actuator with force kp (ctrl - q) - kd qd, clamped at
//     the URDF effort (no clamp when it is 0); ctrl = q_des + (kd / kp) qd_des gives
//     kp (q_des - q) + kd (qd_des - qd). No gravity compensation (the bench's tasks turn
//     it off in Bullet too).
// Meshes (convex hulls) and kinematic obstacles are refused: std::invalid_argument.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstddef>
#include <iomanip>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "dexphase/control/model/hand_model.hpp"
#include "dexphase/control/spec/scene_spec.hpp"

namespace dexphase::bench {

// the MuJoCo solver settings of the peer (docs/simulation.md gives the reasons)
struct MujocoSolver {
  int iterations = 100;     // MuJoCo's default; Newton converges in a few
  double tolerance = 1e-8;  // MuJoCo's default
  int condim = 4;           // normal, two sliding directions, torsion (Bullet's spinning friction)
  // friction-to-normal impedance (elliptic cones): above 1 the friction rows are harder
  // than MuJoCo's soft normal rows; at MuJoCo's 1 a held object creeps through the grasp
  double impratio = 10.0;
};

// MJCF names: the hand's joints keep their URDF names (prefix "j:"), bodies "b:" + link,
// the object bodies "o:" + name, PD actuators "pd:" + joint, obstacles "obstacle:" + name.
inline std::string mj_joint_name(const std::string& urdf_joint) { return "j:" + urdf_joint; }
inline std::string mj_object_name(const std::string& object) { return "o:" + object; }

// MuJoCo's body of a hand link
inline std::string mj_link_body_name(const std::string& link) { return "b:" + link; }

// Each link's finger (index into HandModel::fingers(), -1 for none), as sim::World assigns
// them: a finger's links, and the links welded to them (links joined by fixed joints).
inline std::vector<int> link_fingers(const control::HandModel& hand) {
  const auto& links = hand.links();
  const auto& fingers = hand.fingers();
  std::vector<int> out(links.size(), -1);
  for (std::size_t f = 0; f < fingers.size(); ++f)
    for (int l : fingers[f].links) out[static_cast<std::size_t>(l)] = static_cast<int>(f);
  for (std::size_t i = 0; i < links.size(); ++i)
    for (std::size_t f = 0; f < fingers.size() && out[i] < 0; ++f)
      for (int l : fingers[f].links)
        if (links[static_cast<std::size_t>(l)].body == links[i].body) out[i] = static_cast<int>(f);
  return out;
}

namespace mjcf_detail {

// attribute text of numbers, round-trip exact
struct Num {
  template <class... T>
  std::string operator()(T... v) {
    std::ostringstream s;
    s << std::setprecision(17);
    bool first = true;
    ((s << (first ? "" : " ") << v, first = false), ...);
    return s.str();
  }
  std::string vec(const Eigen::Vector3d& v) { return (*this)(v.x(), v.y(), v.z()); }
  // pos and quat (w x y z) attributes of a pose
  std::string pose(const Eigen::Isometry3d& X) {
    const Eigen::Quaterniond q(X.rotation());
    return "pos=\"" + vec(X.translation()) + "\" quat=\"" + (*this)(q.w(), q.x(), q.y(), q.z()) + "\"";
  }
};

// type and size attributes of a primitive (sizes as control::Shape: full box sides,
// cylinder and capsule (radius, length), sphere (radius))
inline std::string geom_shape(control::Shape::Type type, const Eigen::Vector3d& size, Num& n, const std::string& what) {
  switch (type) {
    case control::Shape::Type::kBox:
      return "type=\"box\" size=\"" + n.vec(0.5 * size) + "\"";
    case control::Shape::Type::kCylinder:
      return "type=\"cylinder\" size=\"" + n(size[0], 0.5 * size[1]) + "\"";
    case control::Shape::Type::kSphere:
      return "type=\"sphere\" size=\"" + n(size[0]) + "\"";
    case control::Shape::Type::kCapsule:
      return "type=\"capsule\" size=\"" + n(size[0], 0.5 * size[1]) + "\"";
    case control::Shape::Type::kMesh:
      break;
  }
  throw std::invalid_argument("mjcf_from_scene: " + what +
                              ": a collision mesh (convex hull) is not carried over to MuJoCo; use a hand with "
                              "primitive collision shapes, or a hand.collision override");
}

}  // namespace mjcf_detail

// The MJCF of `scene` with `hand` (the scene's loaded HandModel). `kp`, `kd` per dof (the
// PD actuators' gains). Throws std::invalid_argument for what MuJoCo is not given here
// (meshes, kinematic obstacles).
inline std::string mjcf_from_scene(const control::SceneSpec& scene, const control::HandModel& hand,
                                   const Eigen::VectorXd& kp, const Eigen::VectorXd& kd,
                                   const MujocoSolver& solver = {}) {
  using control::JointType;
  using mjcf_detail::Num;
  if (kp.size() != hand.dof() || kd.size() != hand.dof())
    throw std::invalid_argument("mjcf_from_scene: kp and kd must have one entry per dof (" +
                                std::to_string(hand.dof()) + ")");
  const control::HandSpec& hs = scene.hand;
  const auto& links = hand.links();
  const auto& joints = hand.joints();
  const std::size_t nl = links.size();
  std::ostringstream x;
  Num n;

  const std::vector<int> link_finger = link_fingers(hand);
  std::vector<int> tip_finger(nl, -1);  // links welded to a fingertip
  for (std::size_t f = 0; f < hand.fingers().size(); ++f)
    for (std::size_t i = 0; i < nl; ++i)
      if (links[static_cast<std::size_t>(hand.fingers()[f].tip_link)].body == links[i].body)
        tip_finger[i] = static_cast<int>(f);

  // surfaces (friction: sliding, torsional, rolling); see the header's comment
  const double hand_mu = hs.fingertip_friction;
  const double tip_spin = hs.fingertip_spinning_friction;
  const auto friction = [&](double slide, double torsion) { return "friction=\"" + n(slide, torsion, 0.0) + "\""; };

  x << "<mujoco model=\"" << scene.name << "\">\n";
  // inertias: the hand's from the model (every link but the static root writes its
  // inertial), the objects' from their geoms (MuJoCo's solid shapes, as Bullet's)
  x << "  <compiler angle=\"radian\" inertiafromgeom=\"auto\"/>\n";
  x << "  <option timestep=\"" << n(1.0 / scene.physics.rate_hz) << "\" gravity=\"" << n.vec(scene.physics.gravity)
    << "\" integrator=\"implicit\" solver=\"Newton\" cone=\"elliptic\" impratio=\"" << n(solver.impratio)
    << "\" iterations=\"" << solver.iterations << "\" tolerance=\"" << n(solver.tolerance) << "\"/>\n";
  x << "  <size njmax=\"1000\" nconmax=\"300\"/>\n";
  x << "  <default><geom condim=\"" << solver.condim << "\"/></default>\n";
  x << "  <worldbody>\n";

  // table and obstacles: static geoms of the world body (100 posts as static bodies of
  // their own cost MuJoCo 2.2 more than twice as much per step)
  if (scene.table.present) {
    const control::TableSpec& t = scene.table;
    const Eigen::Vector3d c(t.center.x(), t.center.y(), t.height - 0.5 * t.size.z());
    const double obj_mu = scene.objects.empty() ? 1.0 : scene.objects.front().friction;
    const double obj_spin = scene.objects.empty() ? 0.0 : scene.objects.front().spinning_friction;
    x << "    <geom name=\"table\" type=\"box\" size=\"" << n.vec(0.5 * t.size) << "\" pos=\"" << n.vec(c)
      << "\" priority=\"2\" " << friction(t.friction * obj_mu, obj_spin * t.friction) << "/>\n";
  }
  for (const control::ObstacleSpec& o : scene.obstacles) {
    if (!o.waypoints.empty())
      throw std::invalid_argument("mjcf_from_scene: obstacle " + o.name + ": kinematic obstacles are not carried over");
    const std::string geom = "geom name=\"obstacle:" + o.name + "\" " +
                             mjcf_detail::geom_shape(o.shape.type, o.shape.size_m, n, "obstacle " + o.name) +
                             " priority=\"1\" " + friction(o.friction * hand_mu, tip_spin * o.friction);
    x << "    <" << geom << " " << n.pose(o.pose.isometry()) << "/>\n";
  }

  // objects: free bodies, inertia of the solid shape (MuJoCo computes it from the geom's mass)
  for (const control::ObjectSpec& o : scene.objects) {
    x << "    <body name=\"" << mj_object_name(o.name) << "\" " << n.pose(o.pose.isometry()) << ">\n";
    x << "      <freejoint/>\n";
    x << "      <geom " << mjcf_detail::geom_shape(o.shape.type, o.shape.size_m, n, "object " + o.name) << " mass=\""
      << n(o.mass) << "\" priority=\"1\" "
      << friction(o.friction * hand_mu, tip_spin * o.friction + o.spinning_friction * hand_mu) << "/>\n";
    x << "    </body>\n";
  }

  // the hand: the root link welded to the world at hand.base, each joint a child body
  std::vector<std::vector<int>> child_joints(nl);
  int root = -1;
  for (std::size_t j = 0; j < joints.size(); ++j)
    child_joints[static_cast<std::size_t>(joints[j].parent_link)].push_back(static_cast<int>(j));
  for (std::size_t i = 0; i < nl; ++i)
    if (links[i].parent_joint < 0) root = static_cast<int>(i);
  const auto body_name = [&](int l) { return mj_link_body_name(links[static_cast<std::size_t>(l)].name); };
  // a link's body: its pose in its parent, its joint, inertial and geoms, then its children
  const auto write_link = [&](auto&& self, int l, const Eigen::Isometry3d& X_PL, int depth) -> void {
    const control::Link& link = links[static_cast<std::size_t>(l)];
    const std::string pad(static_cast<std::size_t>(4 + 2 * depth), ' ');
    x << pad << "<body name=\"" << body_name(l) << "\" " << n.pose(X_PL) << ">\n";
    if (link.parent_joint >= 0) {
      const control::Joint& j = joints[static_cast<std::size_t>(link.parent_joint)];
      if (j.type != JointType::kFixed) {
        x << pad << "  <joint name=\"" << mj_joint_name(j.name) << "\" type=\""
          << (j.type == JointType::kRevolute ? "hinge" : "slide") << "\" axis=\"" << n.vec(j.axis_J) << "\"";
        if (std::isfinite(j.lower) && std::isfinite(j.upper))
          x << " limited=\"true\" range=\"" << n(j.lower, j.upper) << "\"";
        x << " damping=\"" << n(j.damping) << "\"/>\n";
      }
    }
    if (link.parent_joint >= 0 || link.inertial.mass_kg > 0.0) {
      // the inertia about the CoM, in the link frame (MuJoCo diagonalises it)
      const Eigen::Matrix3d R = link.inertial.X_LC.rotation();
      const Eigen::Matrix3d I = R * link.inertial.inertia_C * R.transpose();
      x << pad << "  <inertial pos=\"" << n.vec(link.inertial.X_LC.translation()) << "\" mass=\""
        << n(link.inertial.mass_kg) << "\" fullinertia=\"" << n(I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2))
        << "\"/>\n";
    }
    const bool tip = tip_finger[static_cast<std::size_t>(l)] >= 0;
    for (const control::Shape& s : link.collisions)
      x << pad << "  <geom " << mjcf_detail::geom_shape(s.type, s.size, n, "link " + link.name) << " " << n.pose(s.X_LS)
        << " " << friction(hand_mu, tip ? tip_spin : 0.0) << "/>\n";
    for (int cj : child_joints[static_cast<std::size_t>(l)]) {
      const control::Joint& j = joints[static_cast<std::size_t>(cj)];
      self(self, j.child_link, j.X_PJ, depth + 1);
    }
    x << pad << "</body>\n";
  };
  write_link(write_link, root, hs.base.isometry(), 0);
  x << "  </worldbody>\n";

  // hand pairs sim::World never collides (bodies are the links; welded links never meet anyway)
  std::set<std::pair<int, int>> excluded;
  for (std::size_t a = 0; a < nl; ++a)
    for (std::size_t b = a + 1; b < nl; ++b) {
      if (links[a].collisions.empty() || links[b].collisions.empty() || links[a].body == links[b].body) continue;
      const int fa = link_finger[a], fb = link_finger[b];
      if (fa >= 0 && fb >= 0 && fa != fb) continue;
      excluded.insert({static_cast<int>(a), static_cast<int>(b)});
    }
  if (!excluded.empty()) {
    x << "  <contact>\n";
    for (const auto& [a, b] : excluded)
      x << "    <exclude body1=\"" << body_name(a) << "\" body2=\"" << body_name(b) << "\"/>\n";
    x << "  </contact>\n";
  }

  // mimic followers: q_follower = multiplier q_leader + offset
  bool any_follower = false;
  for (const control::Joint& j : joints) any_follower = any_follower || j.is_follower();
  if (any_follower) {
    x << "  <equality>\n";
    for (const control::Joint& j : joints)
      if (j.is_follower())
        x << "    <joint joint1=\"" << mj_joint_name(j.name) << "\" joint2=\""
          << mj_joint_name(joints[static_cast<std::size_t>(j.mimic_of)].name) << "\" polycoef=\""
          << n(j.mimic_offset, j.mimic_multiplier, 0.0, 0.0, 0.0) << "\"/>\n";
    x << "  </equality>\n";
  }

  // one PD actuator per dof: force = kp ctrl - kp q - kd qd, clamped at the URDF effort
  x << "  <actuator>\n";
  for (int d = 0; d < hand.dof(); ++d) {
    const control::Joint& j = hand.dof_joint(d);
    x << "    <general name=\"pd:" << j.name << "\" joint=\"" << mj_joint_name(j.name) << "\" gainprm=\"" << n(kp[d])
      << "\" biastype=\"affine\" biasprm=\"" << n(0.0, -kp[d], -kd[d]) << "\"";
    if (j.effort_limit > 0.0) x << " forcelimited=\"true\" forcerange=\"" << n(-j.effort_limit, j.effort_limit) << "\"";
    x << "/>\n";
  }
  x << "  </actuator>\n";
  x << "</mujoco>\n";
  return x.str();
}

}  // namespace dexphase::bench
