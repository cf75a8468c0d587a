// Conversions between Eigen and Bullet (double precision: btScalar is double).
#pragma once

#include <BulletCollision/CollisionShapes/btConvexHullShape.h>
#include <LinearMath/btQuaternion.h>
#include <LinearMath/btTransform.h>
#include <LinearMath/btVector3.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>

#include "dexphase/control/model/hand_model.hpp"

namespace dexphase::sim::detail {

static_assert(sizeof(btScalar) == sizeof(double), "dexphase::sim needs Bullet in double precision (bullet-float64)");

inline btVector3 to_bt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }
inline Eigen::Vector3d from_bt(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }

inline btQuaternion to_bt(const Eigen::Quaterniond& q) { return btQuaternion(q.x(), q.y(), q.z(), q.w()); }
inline Eigen::Quaterniond from_bt(const btQuaternion& q) { return Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()); }

inline btTransform to_bt(const Eigen::Isometry3d& X) {
  const Eigen::Matrix3d R = X.linear();
  btMatrix3x3 basis(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2));
  return btTransform(basis, to_bt(Eigen::Vector3d(X.translation())));
}

inline Eigen::Isometry3d from_bt(const btTransform& T) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const btMatrix3x3& B = T.getBasis();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) X.linear()(r, c) = B[r][c];
  X.translation() = from_bt(T.getOrigin());
  return X;
}

// A collision mesh's hull from the same vertices FCL's Convex has (control::Geometry).
// Margin 0: a box's margin lies inside its sides, but a hull's would lie outside its
// points, growing it by 4 cm by default; without one Bullet's hull is FCL's to the last
// bit (tests/sim/mesh_bullet_test.cpp).
inline std::unique_ptr<btConvexHullShape> make_convex_hull(const control::ConvexMesh& mesh) {
  auto hull = std::make_unique<btConvexHullShape>();
  hull->setMargin(0.0);  // first: the cached box below includes the margin
  for (const Eigen::Vector3d& v : mesh.vertices) hull->addPoint(to_bt(v), false);
  hull->recalcLocalAabb();
  return hull;
}

}  // namespace dexphase::sim::detail
