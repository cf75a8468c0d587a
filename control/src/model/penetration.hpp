// Internal to Geometry: penetration depth of two overlapping convex primitives from
// their support functions, without FCL's signed-distance EPA (which aborts the process
// on some configurations) and without allocation.
//
// For convex A and B that overlap, with K = A - B (Minkowski difference) and h the support
// function, the penetration depth is
//     PD = min over unit n of h_K(n) = h_A(n) + h_B(-n)
// (the distance from the origin to the boundary of K). The minimum is searched over a
// fixed set of candidate directions (the shapes' axes and their cross products, the
// centre line, the axes and diagonals of W) and refined on the sphere by a pattern search
// down to `tolerance_rad`. For box/box the minimum lies on a candidate (separating axis
// theorem): exact; for curved shapes the refinement converges to it.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "dexphase/control/model/hand_model.hpp"

namespace dexphase::control::detail {

// A primitive placed in W: type and size as in control::Shape.
struct ConvexShape {
  Shape::Type type = Shape::Type::kBox;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
  const ConvexMesh* mesh = nullptr;  // kMesh: the hull (owned by the hand model)
};

// h(n) = max over x in the shape of n.x, and a point where it is reached.
double support_value(const ConvexShape& s, const Eigen::Vector3d& n_W);
Eigen::Vector3d support_point(const ConvexShape& s, const Eigen::Vector3d& n_W);

// The shape's tight axis-aligned bounding box in W (from the support function along the
// axes of W).
void tight_aabb(const ConvexShape& s, Eigen::Vector3d& lo_W, Eigen::Vector3d& hi_W);

struct Penetration {
  double depth_m = 0.0;           // > 0 when overlapping; <= 0: they do not overlap
  Eigen::Vector3d n_W = Eigen::Vector3d::UnitZ();  // from A into B: A moves by -depth n to separate
  Eigen::Vector3d p_a_W = Eigen::Vector3d::Zero();  // the deepest point of A inside B
  Eigen::Vector3d p_b_W = Eigen::Vector3d::Zero();  // p_a - depth n, on B's surface
};

Penetration penetration(const ConvexShape& a, const ConvexShape& b, double tolerance_rad = 1e-6);

}  // namespace dexphase::control::detail
