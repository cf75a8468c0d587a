#include "joint_servo.hpp"

#include <algorithm>
#include <numeric>

namespace dexphase::sim::detail {

JointServo::JointServo(const control::HandModel& hand, double dt_s) : hand_(hand), dt_(dt_s) {
  const int dof = hand.dof();
  const auto& links = hand.links();
  const auto& joints = hand.joints();
  // the moving joints that move each link (a mimic follower moves with its leader's dof)
  ancestors_.resize(links.size());
  for (std::size_t l = 0; l < links.size(); ++l) {
    for (int k = static_cast<int>(l); k > 0;) {
      const int ji = links[static_cast<std::size_t>(k)].parent_joint;
      const control::Joint& j = joints[static_cast<std::size_t>(ji)];
      if (j.dof >= 0) ancestors_[l].push_back(ji);
      k = j.parent_link;
    }
    std::reverse(ancestors_[l].begin(), ancestors_[l].end());
  }
  // blocks of M: dofs that move a common link belong together
  std::vector<int> parent(static_cast<std::size_t>(dof));
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[static_cast<std::size_t>(x)] != x) x = parent[static_cast<std::size_t>(x)];
    return x;
  };
  const auto dof_of = [&](int joint) { return joints[static_cast<std::size_t>(joint)].dof; };
  for (const auto& a : ancestors_)
    for (std::size_t i = 1; i < a.size(); ++i) parent[static_cast<std::size_t>(find(dof_of(a[i])))] = find(dof_of(a[0]));
  local_.assign(static_cast<std::size_t>(dof), -1);
  std::vector<int> block_of(static_cast<std::size_t>(dof), -1);
  for (int d = 0; d < dof; ++d) {
    const int r = find(d);
    if (block_of[static_cast<std::size_t>(r)] < 0) {
      block_of[static_cast<std::size_t>(r)] = static_cast<int>(blocks_.size());
      blocks_.emplace_back();
    }
    Block& b = blocks_[static_cast<std::size_t>(block_of[static_cast<std::size_t>(r)])];
    local_[static_cast<std::size_t>(d)] = static_cast<int>(b.dofs.size());
    b.dofs.push_back(d);
  }
  for (std::size_t l = 0; l < links.size(); ++l) {
    if (ancestors_[l].empty() || links[l].inertial.mass_kg <= 0.0) continue;
    const int r = find(dof_of(ancestors_[l][0]));
    blocks_[static_cast<std::size_t>(block_of[static_cast<std::size_t>(r)])].links.push_back(static_cast<int>(l));
  }
  for (Block& b : blocks_) {
    const auto n = static_cast<Eigen::Index>(b.dofs.size());
    b.M.setZero(n, n);
    b.A.setZero(n, n);
    b.rhs.setZero(n);
    b.v.setZero(n);
    b.llt = Eigen::LLT<Eigen::MatrixXd>(n);
    b.Jv.setZero(3, n);
    b.Jw.setZero(3, n);
  }
  X_BL_.resize(links.size());
  qd_prev_.setZero(dof);
  tau_prev_.setZero(dof);
  effort_.setZero(dof);
  damping_.setZero(dof);
  for (int d = 0; d < dof; ++d) {
    effort_[d] = hand.dof_joint(d).effort_limit;
    damping_[d] = hand.dof_joint(d).damping;
  }
  // a follower's damping torque -c qd_f reaches its leader as -m^2 c qd_l
  for (const control::Joint& j : joints)
    if (j.is_follower()) damping_[j.dof] += j.mimic_multiplier * j.mimic_multiplier * j.damping;
}

void JointServo::reset() { primed_ = false; }

void JointServo::note_applied(const Eigen::VectorXd& qd, const Eigen::VectorXd& tau_total) {
  qd_prev_ = qd;
  tau_prev_ = tau_total;
  primed_ = true;
}

void JointServo::block_inertia(Block& b) {
  const auto n = static_cast<Eigen::Index>(b.dofs.size());
  b.M.setZero();
  for (int l : b.links) {
    const control::Inertial& in = hand_.links()[static_cast<std::size_t>(l)].inertial;
    const Eigen::Isometry3d& X_BL = X_BL_[static_cast<std::size_t>(l)];
    const Eigen::Vector3d p = X_BL * in.X_LC.translation();
    const Eigen::Matrix3d R = X_BL.linear() * in.X_LC.linear();
    const Eigen::Matrix3d I_B = R * in.inertia_C * R.transpose();
    b.Jv.setZero();
    b.Jw.setZero();
    for (int ji : ancestors_[static_cast<std::size_t>(l)]) {
      const control::Joint& j = hand_.joints()[static_cast<std::size_t>(ji)];
      const Eigen::Isometry3d& X_BJ = X_BL_[static_cast<std::size_t>(j.child_link)];
      const Eigen::Vector3d a = X_BJ.linear() * j.axis_J;
      const auto k = static_cast<Eigen::Index>(local_[static_cast<std::size_t>(j.dof)]);
      // followers add their multiplier times their own column to the leader's
      const double m = j.mimic_multiplier;
      if (j.type == control::JointType::kRevolute) {
        b.Jw.col(k) += m * a;
        b.Jv.col(k) += m * a.cross(p - X_BJ.translation());
      } else {
        b.Jv.col(k) += m * a;
      }
    }
    // M += m Jv^T Jv + Jw^T I Jw (small and fixed-size per column: plain loops)
    for (Eigen::Index r = 0; r < n; ++r) {
      const Eigen::Vector3d Iw = I_B * b.Jw.col(r);
      for (Eigen::Index c = 0; c < n; ++c)
        b.M(r, c) += in.mass_kg * b.Jv.col(r).dot(b.Jv.col(c)) + Iw.dot(b.Jw.col(c));
    }
  }
}

void JointServo::begin_period(const Eigen::VectorXd& q, const control::HandCommand& cmd) {
  hand_.forward_kinematics(q, X_BL_);
  for (Block& b : blocks_) {
    block_inertia(b);
    b.A = b.M;
    for (std::size_t r = 0; r < b.dofs.size(); ++r) {
      const int d = b.dofs[r];
      const auto i = static_cast<Eigen::Index>(r);
      b.A(i, i) += dt_ * (cmd.kd[d] + dt_ * cmd.kp[d] + damping_[d]);
    }
    b.llt.compute(b.A);
  }
}

void JointServo::compute(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const control::HandCommand& cmd,
                         Eigen::VectorXd& tau_act, Eigen::VectorXd& tau_total) {
  if (!primed_) {
    qd_prev_ = qd;
    tau_prev_.setZero();
    primed_ = true;
  }
  for (Block& b : blocks_) {
    const auto n = static_cast<Eigen::Index>(b.dofs.size());
    for (Eigen::Index r = 0; r < n; ++r) {
      const int d = b.dofs[static_cast<std::size_t>(r)];
      const double tau0 = cmd.tau_ff[d] + cmd.kp[d] * (cmd.q_des[d] - q[d]) + cmd.kd[d] * cmd.qd_des[d];
      double m_v = 0.0;
      for (Eigen::Index c = 0; c < n; ++c) {
        const int e = b.dofs[static_cast<std::size_t>(c)];
        // the last substep's acceleration, extrapolated: qd + dt a_prev = 2 qd - qd_prev
        m_v += b.M(r, c) * (2.0 * qd[e] - qd_prev_[e]);
      }
      b.rhs[r] = m_v + dt_ * (tau0 - tau_prev_[d]);
    }
    b.v = b.llt.solve(b.rhs);
    for (Eigen::Index r = 0; r < n; ++r) {
      const int d = b.dofs[static_cast<std::size_t>(r)];
      const double v = b.v[r];
      double tau = cmd.tau_ff[d] + cmd.kp[d] * (cmd.q_des[d] - q[d] - dt_ * v) + cmd.kd[d] * (cmd.qd_des[d] - v);
      if (effort_[d] > 0.0) tau = std::clamp(tau, -effort_[d], effort_[d]);
      tau_act[d] = tau;
      tau_total[d] = tau - damping_[d] * v;
    }
  }
  qd_prev_ = qd;
  tau_prev_ = tau_total;
}

Eigen::MatrixXd JointServo::mass_matrix(const Eigen::VectorXd& q) {
  hand_.forward_kinematics(q, X_BL_);
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(hand_.dof(), hand_.dof());
  for (Block& b : blocks_) {
    block_inertia(b);
    for (std::size_t r = 0; r < b.dofs.size(); ++r)
      for (std::size_t c = 0; c < b.dofs.size(); ++c)
        M(b.dofs[r], b.dofs[c]) = b.M(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c));
  }
  return M;
}

}  // namespace dexphase::sim::detail
