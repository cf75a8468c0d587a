// Test support: plain evaluations of a HandModel for checks against finite differences.
#pragma once

#include <vector>

#include "dexphase/control/model/hand_model.hpp"

namespace dexphase::testing {

// X_BL of every link at q
inline std::vector<Eigen::Isometry3d> fk(const control::HandModel& h, const Eigen::VectorXd& q) {
  std::vector<Eigen::Isometry3d> X(h.links().size());
  h.forward_kinematics(q, X);
  return X;
}

// potential energy V(q) = -sum m g . p_com, whose gradient is minus the gravity torques
inline double potential(const control::HandModel& h, const Eigen::VectorXd& q, const Eigen::Vector3d& g_B) {
  const auto X = fk(h, q);
  double v = 0.0;
  for (std::size_t i = 0; i < h.links().size(); ++i) {
    const control::Inertial& in = h.links()[i].inertial;
    v -= in.mass_kg * g_B.dot(X[i] * in.X_LC.translation());
  }
  return v;
}

}  // namespace dexphase::testing
