// Primitive stand-ins for a hand's collision meshes, for real_hands_bench: each mesh
// hull becomes the axis-aligned box (in its link's frame) of the hull's vertices, and the
// result is written as a scene's `hand.collision` override (docs/scene-format.md), so
// that the same hand can be stepped with its published hulls and with boxes.
//
// Also the four public hand models beside the project (DEXPHASE_SHARED_DIR/hands) with
// the load options scenes/real_hands uses for them. tests/bench/hull_primitives_test.cpp
// checks the fit.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <iomanip>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "dexphase/control/model/hand_model.hpp"

namespace dexphase::bench {

// the smallest side a fitted box gets (a flat hull would give 0, which a scene refuses)
inline constexpr double kMinBoxSide = 1e-4;  // m

// One public hand: its URDF and what a scene adds to load it.
struct PublicHand {
  std::string name;
  std::string urdf;
  std::vector<std::string> package_path;  // folders package:// names resolve in
  // the collision override every scene of this hand carries (LEAP's palm mesh is missing)
  std::map<std::string, std::vector<control::Shape>> collision;
};

// The four public hands under `hands_dir` (DEXPHASE_SHARED_DIR/hands), as scenes/real_hands
// and tests/sim/sim_kinematics_test.cpp load them.
inline std::vector<PublicHand> public_hands(const std::string& hands_dir) {
  control::Shape palm;  // docs/scene-format.md's box where LEAP's missing palm mesh would be
  palm.type = control::Shape::Type::kBox;
  palm.size = Eigen::Vector3d(0.09, 0.1, 0.04);
  palm.X_LS.translation() = Eigen::Vector3d(0.0, 0.03, -0.015);
  return {
      {"allegro_simlab", hands_dir + "/allegro_simlab/allegro_hand_description_right.urdf", {}, {}},
      {"franka_hand", hands_dir + "/franka_hand/hand.urdf", {hands_dir + "/franka_hand"}, {}},
      {"leap_hand", hands_dir + "/leap_hand/robot.urdf", {}, {{"palm_lower", {palm}}}},
      {"robotiq_2f_85", hands_dir + "/robotiq_2f_85/robotiq_arg85_description.URDF", {hands_dir + "/robotiq_2f_85"}, {}},
  };
}

inline control::HandLoadOptions load_options(const PublicHand& hand) {
  control::HandLoadOptions o;
  o.package_path = hand.package_path;
  o.collision = hand.collision;
  return o;
}

// The axis-aligned box, in the link frame, of a mesh shape's hull vertices (X_LS applied).
inline control::Shape hull_box(const control::Shape& mesh_shape) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  for (const Eigen::Vector3d& v_S : mesh_shape.mesh->vertices) {
    const Eigen::Vector3d v_L = mesh_shape.X_LS * v_S;
    lo = lo.cwiseMin(v_L);
    hi = hi.cwiseMax(v_L);
  }
  control::Shape box;
  box.type = control::Shape::Type::kBox;
  box.size = (hi - lo).cwiseMax(kMinBoxSide);
  box.X_LS.translation() = 0.5 * (lo + hi);
  return box;
}

// For every link with a collision mesh, its collision shapes with each mesh replaced by
// hull_box(); the link's primitives are kept (an override replaces all of a link's
// shapes). Links without a mesh are left out.
inline std::map<std::string, std::vector<control::Shape>> primitive_collision(const control::HandModel& hand) {
  std::map<std::string, std::vector<control::Shape>> out;
  for (const control::Link& link : hand.links()) {
    const bool has_mesh = std::any_of(link.collisions.begin(), link.collisions.end(),
                                      [](const control::Shape& s) { return s.type == control::Shape::Type::kMesh; });
    if (!has_mesh) continue;
    std::vector<control::Shape>& shapes = out[link.name];
    for (const control::Shape& s : link.collisions) shapes.push_back(s.type == control::Shape::Type::kMesh ? hull_box(s) : s);
  }
  return out;
}

// The `hand.collision` override that loads `hand` (loaded as `model`, with its published
// meshes) with primitives only: the hand's own override, and primitive_collision() for
// every link with a mesh.
inline std::map<std::string, std::vector<control::Shape>> primitive_override(const PublicHand& hand,
                                                                            const control::HandModel& model) {
  std::map<std::string, std::vector<control::Shape>> out = hand.collision;
  for (auto& [link, shapes] : primitive_collision(model)) out[link] = std::move(shapes);
  return out;
}

// One shape as a `hand.collision` list item: `{type: box, size: [..], pose: {..}}`.
inline std::string shape_yaml(const control::Shape& s) {
  std::ostringstream y;
  y << std::setprecision(17);
  const auto xyz = [&](const Eigen::Vector3d& v) { y << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]"; };
  switch (s.type) {
    case control::Shape::Type::kBox:
      y << "{type: box, size: ";
      xyz(s.size);
      break;
    case control::Shape::Type::kSphere:
      y << "{type: sphere, radius: " << s.size.x();
      break;
    case control::Shape::Type::kCylinder:
    case control::Shape::Type::kCapsule:
      y << "{type: " << (s.type == control::Shape::Type::kCylinder ? "cylinder" : "capsule") << ", radius: " << s.size.x()
        << ", length: " << s.size.y();
      break;
    case control::Shape::Type::kMesh:
      return "";  // a scene cannot name a mesh; primitive_collision() never returns one
  }
  // URDF rpy (R = Rz(yaw) Ry(pitch) Rx(roll)) of the shape frame
  const Eigen::Matrix3d R = s.X_LS.linear();
  const Eigen::Vector3d rpy(std::atan2(R(2, 1), R(2, 2)), std::asin(std::clamp(-R(2, 0), -1.0, 1.0)),
                            std::atan2(R(1, 0), R(0, 0)));
  y << ", pose: {position: ";
  xyz(s.X_LS.translation());
  y << ", rpy: ";
  xyz(rpy);
  y << "}}";
  return y.str();
}

// The `collision:` entry of a scene's `hand` section, indented for it (`indent` spaces
// before `collision:`); "" when there is nothing to override.
inline std::string collision_yaml(const std::map<std::string, std::vector<control::Shape>>& collision, int indent = 2) {
  if (collision.empty()) return "";
  const std::string pad(static_cast<std::size_t>(indent), ' ');
  std::ostringstream y;
  y << pad << "collision:\n";
  for (const auto& [link, shapes] : collision) {
    y << pad << "  \"" << link << "\":";
    if (shapes.empty()) y << " []";
    y << "\n";
    for (const control::Shape& s : shapes) y << pad << "    - " << shape_yaml(s) << "\n";
  }
  return y.str();
}

// Hull vertices and collision shapes of a loaded hand.
struct CollisionCount {
  std::size_t shapes = 0;         // all collision shapes
  std::size_t mesh_shapes = 0;    // of which convex hulls
  std::size_t hull_vertices = 0;  // vertices of those hulls (as kept: max_hull_vertices)
};

inline CollisionCount count_collision(const control::HandModel& hand) {
  CollisionCount c;
  for (const control::Link& link : hand.links())
    for (const control::Shape& s : link.collisions) {
      ++c.shapes;
      if (s.type != control::Shape::Type::kMesh) continue;
      ++c.mesh_shapes;
      c.hull_vertices += s.mesh->vertices.size();
    }
  return c;
}

}  // namespace dexphase::bench
