// JointServo: the hand's joint controllers, closed at the physics rate.
//
//   tau = clamp(tau_ff + kp (q_des - q+) + kd (qd_des - qd+), +-effort_limit)
//
// evaluated at the end of the substep (q+, qd+): backward Euler in the stiffness and
// damping terms, so that light fingers with stiff gains stay stable at the physics rate
// (an explicit law with the default kd = 0.05 N m s/rad diverges at 4 kHz on the
// two-finger hand: the fingers' relative mode has an inertia of ~6e-6 kg m^2). The URDF
// joint damping acts the same way, as a passive -damping * qd+ on top of the clamped
// actuator torque.
//
// The end-of-substep velocity is predicted with the joint-space inertia M(q) (from the
// HandModel) and the generalized acceleration of the last substep, which carries the
// contact, limit, gravity and Coriolis forces:
//   (M + dt D) qd+ = M (qd + dt a_prev) + dt (tau0 - tau_prev),  D = kd + dt kp + damping
//   tau0 = tau_ff + kp (q_des - q) + kd qd_des,  q+ = q + dt qd+ (Bullet's semi-implicit Euler)
// At rest the prediction is exact, so a static squeeze applies exactly tau_ff + kp (q_des - q).
// Dofs are grouped into blocks of M (one per finger when the fingers branch at the palm).
// M and the factorisation of M + dt D are computed once per control period (the gains are
// constant over it and M(q) hardly changes in a millisecond); each substep solves with them.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <vector>

#include "dexphase/control/core/hand_backend.hpp"
#include "dexphase/control/model/hand_model.hpp"

namespace dexphase::sim::detail {

class JointServo {
 public:
  JointServo(const control::HandModel& hand, double dt_s);

  // --- realtime ---
  // At the start of a control period under `cmd`: the inertia at q and its factorisation.
  void begin_period(const Eigen::VectorXd& q, const control::HandCommand& cmd);
  // The torques for the coming substep from the true joint state (q, qd): `tau_act` the
  // actuators' (clamped), `tau_total` what to apply (actuators + passive damping).
  // begin_period() must have run for this command.
  void compute(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const control::HandCommand& cmd,
               Eigen::VectorXd& tau_act, Eigen::VectorXd& tau_total);
  // Forget the history (after a teleport).
  void reset();
  // Torques applied from (qd) by someone else for one substep: keep the history right.
  void note_applied(const Eigen::VectorXd& qd, const Eigen::VectorXd& tau_total);

  // Joint-space inertia at q (for tests; not realtime).
  Eigen::MatrixXd mass_matrix(const Eigen::VectorXd& q);

 private:
  struct Block {
    std::vector<int> dofs;   // global dof indices, in order
    std::vector<int> links;  // links whose motion depends on these dofs only
    Eigen::MatrixXd M, A;    // inertia, M + dt D
    Eigen::VectorXd rhs, v;
    Eigen::LLT<Eigen::MatrixXd> llt;
    Eigen::Matrix<double, 3, Eigen::Dynamic> Jv, Jw;
  };
  void block_inertia(Block& b);

  const control::HandModel& hand_;
  double dt_;
  std::vector<Block> blocks_;
  std::vector<std::vector<int>> ancestors_;  // per link: the moving joints moving it, root side first
  std::vector<int> local_;                    // dof -> index within its block
  std::vector<Eigen::Isometry3d> X_BL_;
  Eigen::VectorXd qd_prev_, tau_prev_, effort_, damping_;
  bool primed_ = false;
};

}  // namespace dexphase::sim::detail
