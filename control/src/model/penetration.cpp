#include "model/penetration.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace dexphase::control::detail {
namespace {

double sgn(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }

// the depth along n (unit): how far A reaches past B's far side, measured along n
double overlap(const ConvexShape& a, const ConvexShape& b, const Eigen::Vector3d& n) {
  return support_value(a, n) + support_value(b, -n);
}

// a unit vector orthogonal to n
Eigen::Vector3d orthogonal(const Eigen::Vector3d& n) {
  const Eigen::Vector3d t = std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return n.cross(t).normalized();
}

// the shape's own axes in W: a box has 3, a cylinder or capsule 1 (its z), a sphere none
int axes_of(const ConvexShape& s, Eigen::Vector3d* out) {
  const Eigen::Matrix3d& R = s.X_WS.linear();
  switch (s.type) {
    case Shape::Type::kBox:
      for (int i = 0; i < 3; ++i) out[i] = R.col(i);
      return 3;
    case Shape::Type::kCylinder:
    case Shape::Type::kCapsule:
      out[0] = R.col(2);
      return 1;
    case Shape::Type::kSphere:
    case Shape::Type::kMesh: return 0;
  }
  return 0;
}

// local descent on the sphere: 8 tangent directions; the step grows after a success and
// halves after a failure, down to the tolerance (at most `max_rounds` rounds)
double refine(const ConvexShape& a, const ConvexShape& b, Eigen::Vector3d& n, double g, double tolerance_rad) {
  constexpr int max_rounds = 400;
  double step = 0.1;
  for (int round = 0; round < max_rounds && step > tolerance_rad; ++round) {
    const Eigen::Vector3d u = orthogonal(n), v = n.cross(u);
    Eigen::Vector3d best_n = n;
    double best = g;
    for (int k = 0; k < 8; ++k) {
      const double th = 0.25 * M_PI * k;
      const Eigen::Vector3d m = (n + step * (std::cos(th) * u + std::sin(th) * v)).normalized();
      const double gm = overlap(a, b, m);
      if (gm < best) {
        best = gm;
        best_n = m;
      }
    }
    if (best < g) {
      n = best_n;
      g = best;
      step = std::min(2.0 * step, 0.5);
    } else {
      step *= 0.5;
    }
  }
  return g;
}

}  // namespace

double support_value(const ConvexShape& s, const Eigen::Vector3d& n) {
  const Eigen::Vector3d c = s.X_WS.translation();
  const Eigen::Vector3d nl = s.X_WS.linear().transpose() * n;
  switch (s.type) {
    case Shape::Type::kBox:
      return n.dot(c) + 0.5 * (std::abs(nl.x()) * s.size.x() + std::abs(nl.y()) * s.size.y() +
                               std::abs(nl.z()) * s.size.z());
    case Shape::Type::kSphere: return n.dot(c) + s.size.x() * n.norm();
    case Shape::Type::kCylinder:
      return n.dot(c) + 0.5 * s.size.y() * std::abs(nl.z()) + s.size.x() * std::hypot(nl.x(), nl.y());
    case Shape::Type::kCapsule: return n.dot(c) + 0.5 * s.size.y() * std::abs(nl.z()) + s.size.x() * n.norm();
    case Shape::Type::kMesh: {
      double h = -std::numeric_limits<double>::infinity();
      if (s.mesh != nullptr)
        for (const Eigen::Vector3d& v : s.mesh->vertices) h = std::max(h, nl.dot(v));
      return n.dot(c) + h;
    }
  }
  return 0.0;
}

Eigen::Vector3d support_point(const ConvexShape& s, const Eigen::Vector3d& n) {
  const Eigen::Vector3d c = s.X_WS.translation();
  const Eigen::Matrix3d& R = s.X_WS.linear();
  const Eigen::Vector3d nl = R.transpose() * n;
  switch (s.type) {
    case Shape::Type::kBox:
      return c + R * Eigen::Vector3d(0.5 * s.size.x() * sgn(nl.x()), 0.5 * s.size.y() * sgn(nl.y()),
                                     0.5 * s.size.z() * sgn(nl.z()));
    case Shape::Type::kSphere: return c + s.size.x() * n.normalized();
    case Shape::Type::kCylinder: {
      const double rho = std::hypot(nl.x(), nl.y());
      const Eigen::Vector3d p(rho > 0.0 ? s.size.x() * nl.x() / rho : 0.0, rho > 0.0 ? s.size.x() * nl.y() / rho : 0.0,
                              0.5 * s.size.y() * sgn(nl.z()));
      return c + R * p;
    }
    case Shape::Type::kCapsule:
      return c + R * Eigen::Vector3d(0.0, 0.0, 0.5 * s.size.y() * sgn(nl.z())) + s.size.x() * n.normalized();
    case Shape::Type::kMesh: {
      if (s.mesh == nullptr || s.mesh->vertices.empty()) return c;
      const Eigen::Vector3d* best = &s.mesh->vertices.front();
      for (const Eigen::Vector3d& v : s.mesh->vertices)
        if (nl.dot(v) > nl.dot(*best)) best = &v;
      return c + R * *best;
    }
  }
  return c;
}

void tight_aabb(const ConvexShape& s, Eigen::Vector3d& lo, Eigen::Vector3d& hi) {
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(i);
    hi[i] = support_value(s, e);
    lo[i] = -support_value(s, -e);
  }
}

Penetration penetration(const ConvexShape& a, const ConvexShape& b, double tolerance_rad) {
  // candidate directions, both signs of each (fixed storage: no allocation)
  std::array<Eigen::Vector3d, 3> axes_a, axes_b;
  const int na = axes_of(a, axes_a.data()), nb = axes_of(b, axes_b.data());
  std::array<Eigen::Vector3d, 64> cand;
  int n = 0;
  auto add = [&](const Eigen::Vector3d& d) {
    const double len = d.norm();
    if (!(len > 1e-9) || n + 2 > static_cast<int>(cand.size())) return;
    cand[static_cast<std::size_t>(n++)] = d / len;
    cand[static_cast<std::size_t>(n++)] = -d / len;
  };
  add(b.X_WS.translation() - a.X_WS.translation());
  for (int i = 0; i < na; ++i) add(axes_a[static_cast<std::size_t>(i)]);
  for (int j = 0; j < nb; ++j) add(axes_b[static_cast<std::size_t>(j)]);
  for (int i = 0; i < na; ++i)
    for (int j = 0; j < nb; ++j) add(axes_a[static_cast<std::size_t>(i)].cross(axes_b[static_cast<std::size_t>(j)]));
  for (int i = 0; i < 3; ++i) add(Eigen::Vector3d::Unit(i));
  for (double y : {-1.0, 1.0})
    for (double z : {-1.0, 1.0}) add(Eigen::Vector3d(1.0, y, z));

  // the best two candidates, each refined
  int first = -1, second = -1;
  double g_first = std::numeric_limits<double>::infinity(), g_second = g_first;
  std::array<double, 64> g{};
  for (int i = 0; i < n; ++i) {
    g[static_cast<std::size_t>(i)] = overlap(a, b, cand[static_cast<std::size_t>(i)]);
    const double gi = g[static_cast<std::size_t>(i)];
    if (gi < g_first) {
      second = first;
      g_second = g_first;
      first = i;
      g_first = gi;
    } else if (gi < g_second) {
      second = i;
      g_second = gi;
    }
  }
  Penetration out;
  if (first < 0) return out;
  Eigen::Vector3d best = cand[static_cast<std::size_t>(first)];
  double depth = refine(a, b, best, g_first, tolerance_rad);
  if (second >= 0) {
    Eigen::Vector3d other = cand[static_cast<std::size_t>(second)];
    const double d2 = refine(a, b, other, g_second, tolerance_rad);
    if (d2 < depth) {
      depth = d2;
      best = other;
    }
  }
  out.depth_m = depth;
  out.n_W = best;
  out.p_a_W = support_point(a, best);
  out.p_b_W = out.p_a_W - depth * best;
  return out;
}

}  // namespace dexphase::control::detail
