// The momentum observer's torque_residual and stress_rate_energy on synthetic frames: a
// hand held still whose motors push an extra torque the model cannot explain (an external
// torque on the links) makes the residual converge to that torque, at the rate K_O dt per
// tick, on the finger that takes it only; a hand whose motors hold exactly gravity reads 0;
// bad params; no allocation on the tick path. HandModel::mass_matrix is symmetric and
// agrees with the kinetic energy of its links (and with Bullet in tests/sim).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "dexphase/control/core/data_manager.hpp"
#include "dexphase/control/core/registry.hpp"
#include "support/alloc_counter.hpp"
#include "support/task_builder.hpp"

namespace dexphase::control {
namespace {

using testing::two_finger_hand;

struct Rig {
  explicit Rig(const std::string& yaml) : dm(two_finger_hand(), layout(), 1e-3) {
    frame.resize(layout());
    BuildContext ctx(two_finger_hand());
    ctx.control_period_s = 1e-3;
    Diagnostics d;
    auto f = Registry::builtin().make_feature(testing::plugin(yaml, "task.features.r"), ctx, d);
    EXPECT_TRUE(f) << d.str();
    index = dm.add_feature("r", FeatureKind::kSensor, std::move(f));
  }
  static SensorLayout layout() {
    SensorLayout l;
    l.dof = two_finger_hand().dof();
    l.fingers = 2;
    l.skin_samples_per_tick = 1;
    return l;
  }
  double tick() {
    dm.update(std::chrono::milliseconds(k++), frame);
    return dm.feature(index);
  }
  DataManager dm;
  SensorFrame frame;
  int index = -1;
  int k = 0;
};

// the joint torques that hold the two-finger hand still against gravity at q
Eigen::VectorXd holding(const Eigen::VectorXd& q) {
  const HandModel& hand = two_finger_hand();
  std::vector<Eigen::Isometry3d> X(hand.links().size());
  hand.forward_kinematics(q, X);
  Eigen::VectorXd g;
  hand.gravity_torques(X, Eigen::Vector3d(0, 0, -9.81), g);
  return g;
}

Eigen::VectorXd bent() {
  Eigen::VectorXd q(4);
  q << -0.35, 1.0, -0.3, 0.9;  // left_j1, left_j2, right_j1, right_j2
  return q;
}

TEST(TorqueResidual, ConvergesToAnUnexplainedTorqueOnItsFingerOnly) {
  Rig right("{type: torque_residual, finger: right, gain_per_s: 200}");
  Rig left("{type: torque_residual, finger: left, gain_per_s: 200}");
  const Eigen::VectorXd g = holding(bent());
  for (Rig* r : {&right, &left}) {
    r->frame.q = bent();
    r->frame.qd.setZero();
    r->frame.tau = g;
    r->frame.tau[3] += 0.01;  // right_j2: the motor pushes 10 mN m more, the finger does not move
  }
  // the first tick primes the observer; then r_k = r_{k-1} - K dt (e + r_{k-1})
  EXPECT_EQ(right.tick(), 0.0);
  left.tick();
  double expect = 0.0;
  for (int k = 1; k <= 40; ++k) {
    expect = expect + 0.2 * (0.01 - expect);
    EXPECT_NEAR(right.tick(), expect, 1e-9) << "tick " << k;
    EXPECT_NEAR(left.tick(), 0.0, 1e-12) << "tick " << k;
  }
  EXPECT_NEAR(expect, 0.01, 1e-5);
}

TEST(TorqueResidual, ReadsZeroWhenTheMotorsHoldExactlyGravity) {
  Rig r("{type: torque_residual}");
  r.frame.q = bent();
  r.frame.qd.setZero();
  r.frame.tau = holding(bent());
  for (int k = 0; k < 100; ++k) EXPECT_NEAR(r.tick(), 0.0, 1e-12);
}

TEST(TorqueResidual, FreeMotionAtConstantVelocityNeedsTheVelocityTerm) {
  // a finger turning at constant qd with no torque beyond gravity and C qd: the momentum
  // observer is driven by dp/dt = C^T qd + tau - g. Feed it the torques a consistent
  // motion needs (from the model's own M and its derivative) and it reads ~0.
  const HandModel& hand = two_finger_hand();
  Rig r("{type: torque_residual, finger: right, gain_per_s: 100}");
  Eigen::VectorXd q = bent();
  Eigen::VectorXd qd(4);
  qd << 0, 0, 0.5, -0.8;
  std::vector<Eigen::Isometry3d> X(hand.links().size());
  Eigen::MatrixXd M0, M1;
  double worst = 0.0;
  for (int k = 0; k < 200; ++k) {
    // tau = g + dp/dt - C^T qd, dp/dt = dM/dt qd, C^T qd = 1/2 [qd^T dM/dq_i qd]
    const double h = 1e-6;
    hand.forward_kinematics(q, X);
    hand.mass_matrix(X, M0);
    hand.forward_kinematics(q + h * qd, X);
    hand.mass_matrix(X, M1);
    const Eigen::VectorXd pdot = (M1 - M0) / h * qd;
    Eigen::VectorXd ctq(4);
    for (int i = 0; i < 4; ++i) {
      Eigen::VectorXd qi = q;
      qi[i] += h;
      hand.forward_kinematics(qi, X);
      hand.mass_matrix(X, M1);
      ctq[i] = 0.5 * qd.dot((M1 - M0) / h * qd);
    }
    r.frame.q = q;
    r.frame.qd = qd;
    // the motors also overcome the joints' URDF damping
    Eigen::VectorXd damping(4);
    for (int d = 0; d < 4; ++d) damping[d] = hand.dof_joint(d).damping * qd[d];
    r.frame.tau = holding(q) + pdot - ctq + damping;
    const double v = r.tick();
    if (k > 5) worst = std::max(worst, v);
    q += 1e-3 * qd;
  }
  // the forward-Euler discretisation leaves a small lag error; a 1 mN m contact is 50x more
  EXPECT_LT(worst, 2e-5);
}

// The pose, tip Jacobian (at p_L in the tip link) and tip rotation of `finger` at q.
struct TipKinematics {
  Eigen::Matrix<double, 3, Eigen::Dynamic> J;
  Eigen::Matrix3d R_BL;
  Eigen::Vector3d p_tip_L;
};
TipKinematics tip_kinematics(const Eigen::VectorXd& q, int finger, double pad_offset, const Eigen::Vector3d& n_B) {
  const HandModel& hand = two_finger_hand();
  std::vector<Eigen::Isometry3d> X(hand.links().size());
  hand.forward_kinematics(q, X);
  const Finger& fg = hand.fingers()[static_cast<std::size_t>(finger)];
  TipKinematics k;
  k.R_BL = X[static_cast<std::size_t>(fg.tip_link)].linear();
  k.p_tip_L = fg.p_tip_L + pad_offset * (k.R_BL.transpose() * n_B);
  k.J.resize(3, hand.dof());
  hand.point_jacobian(X, fg.tip_link, k.p_tip_L, k.J);
  return k;
}

TEST(TorqueResidual, TipForceBandwidthLagsTheResidualAsTheForceSensorLags) {
  // a grip force step on the right tip that the fingertip sensor reports through its
  // first-order 200 Hz lag: the motors hold the finger still against it (tau = g - J^T f).
  // Lagged the same, the residual and the tips' share cancel; unlagged, the lag's
  // difference is left for a few ticks.
  const int right = two_finger_hand().finger_index("right");
  const TipKinematics k = tip_kinematics(bent(), right, 0.0, Eigen::Vector3d::Zero());
  Rig matched("{type: torque_residual, finger: right, tip_force_bandwidth_hz: 200}");
  Rig plain("{type: torque_residual, finger: right}");
  const double alpha = 1.0 - std::exp(-2.0 * 3.14159265358979323846 * 200.0 * 1e-3);
  const Eigen::Vector3d F(-0.6, 0.0, 0.3);  // N, on the tip, in B
  Eigen::Vector3d measured = Eigen::Vector3d::Zero();
  double worst_matched = 0.0, worst_plain = 0.0;
  for (int tick = 0; tick < 60; ++tick) {
    const Eigen::Vector3d f = tick >= 5 ? F : Eigen::Vector3d::Zero();
    measured += alpha * (f - measured);
    for (Rig* r : {&matched, &plain}) {
      r->frame.q = bent();
      r->frame.qd.setZero();
      r->frame.tau = holding(bent()) - k.J.transpose() * f;
      r->frame.tip_force.setZero();
      r->frame.tip_force.col(right) = k.R_BL.transpose() * measured;
    }
    worst_matched = std::max(worst_matched, matched.tick());
    worst_plain = std::max(worst_plain, plain.tick());
  }
  EXPECT_LT(worst_matched, 1e-9);
  // the unlagged share runs ahead of the residual by the sensor's 0.8 ms
  EXPECT_GT(worst_plain, 1e-3);
}

TEST(TorqueResidual, TipContactPadTakesTheTipsShareWhereTheForceActs) {
  // the right tip pushes along -x (its law's direction) on a face and carries a load: the
  // force acts on the tip sphere's surface, the radius out along the push. At the pad the
  // tips' share explains it; at the sphere's centre the load's moment about the centre
  // (radius x tangential force, 8 mm x 0.4 N) is left.
  const HandModel& hand = two_finger_hand();
  const int right = hand.finger_index("right");
  const Eigen::Vector3d n_B(-1.0, 0.0, 0.0);
  double radius = 0.0;
  const Finger& fg = hand.fingers()[static_cast<std::size_t>(right)];
  for (const Shape& sh : hand.links()[static_cast<std::size_t>(fg.tip_link)].collisions)
    if (sh.type == Shape::Type::kSphere) radius = sh.size.x();
  ASSERT_GT(radius, 0.0);
  const TipKinematics pad = tip_kinematics(bent(), right, radius, n_B);
  Rig at_pad("{type: torque_residual, finger: right, tip_contact: pad}");
  Rig at_centre("{type: torque_residual, finger: right}");
  const Eigen::Vector3d F(-1.0, 0.0, 0.4);
  double v_pad = 0.0, v_centre = 0.0;
  for (int tick = 0; tick < 80; ++tick) {
    for (Rig* r : {&at_pad, &at_centre}) {
      r->frame.q = bent();
      r->frame.qd.setZero();
      r->frame.tau = holding(bent()) - pad.J.transpose() * F;
      r->frame.tip_force.setZero();
      r->frame.tip_force.col(right) = pad.R_BL.transpose() * F;
      // the law's push direction, written each tick
      r->dm.command_context().force_normal_B.col(right) = n_B;
      r->dm.command_context().tip_tick[static_cast<std::size_t>(right)] = r->dm.tick_count() + 1;
    }
    v_pad = std::max(v_pad, at_pad.tick());
    v_centre = at_centre.tick();
  }
  EXPECT_LT(v_pad, 1e-9);
  // converged: the moment of the 0.4 N load about the centre, on each joint of the finger
  EXPECT_NEAR(v_centre, radius * 0.4, 2e-4);
}

TEST(TorqueResidual, ProximalJointsShowALinkContactButNotATorqueOnTheLastJoint) {
  Rig proximal("{type: torque_residual, finger: right, joints: proximal}");
  Rig all("{type: torque_residual, finger: right}");
  const Eigen::VectorXd g = holding(bent());
  // a torque on right_j2 (the last joint) only: what the tips would put there
  for (Rig* r : {&proximal, &all}) {
    r->frame.q = bent();
    r->frame.qd.setZero();
    r->frame.tau = g;
    r->frame.tau[3] += 0.01;
  }
  double p = 0.0, a = 0.0;
  for (int k = 0; k < 60; ++k) {
    p = proximal.tick();
    a = all.tick();
  }
  EXPECT_LT(p, 1e-12);
  EXPECT_NEAR(a, 0.01, 1e-5);
  // a torque on right_j1 only (a contact at the knuckle): shown
  Rig knuckle("{type: torque_residual, finger: right, joints: proximal}");
  knuckle.frame.q = bent();
  knuckle.frame.qd.setZero();
  knuckle.frame.tau = g;
  knuckle.frame.tau[2] += 0.01;
  for (int k = 0; k < 60; ++k) p = knuckle.tick();
  EXPECT_NEAR(p, 0.01, 1e-5);
}

TEST(TorqueResidual, BadParamsAreRefused) {
  BuildContext ctx(two_finger_hand());
  ctx.control_period_s = 1e-3;
  auto diag = [&](const std::string& yaml) {
    Diagnostics d;
    EXPECT_EQ(Registry::builtin().make_feature(testing::plugin(yaml, "task.features.r"), ctx, d), nullptr);
    return d.items().empty() ? std::string() : d.items()[0].path + ": " + d.items()[0].message;
  };
  EXPECT_EQ(diag("{type: torque_residual, gain_per_s: 1000}"),
            "task.features.r.gain_per_s: the observer gain times the control period must stay below 1 (forward "
            "Euler), got 1.000000");
  EXPECT_EQ(diag("{type: torque_residual, finger: thumb}").substr(0, 26), "task.features.r.finger: un");
  EXPECT_EQ(diag("{type: torque_residual, finger: left, fingers: [left]}").substr(0, 24), "task.features.r.fingers:");
  EXPECT_EQ(diag("{type: torque_residual, joints: distal}").substr(0, 23), "task.features.r.joints:");
  EXPECT_EQ(diag("{type: torque_residual, tip_contact: rim}").substr(0, 28), "task.features.r.tip_contact:");
  EXPECT_EQ(diag("{type: torque_residual, tip_force_bandwidth_hz: 0.5}"),
            "task.features.r.tip_force_bandwidth_hz: a force sensor's bandwidth of at least 1 Hz, or 0 (none), got "
            "0.500000");
}

TEST(TorqueResidual, TheTickPathAllocatesNothing) {
  if (!testing::AllocCounter::available())
    GTEST_SKIP() << "allocation counting interposes malloc, which AddressSanitizer owns";
  for (const char* yaml : {"{type: torque_residual}",
                           "{type: torque_residual, tip_force_bandwidth_hz: 200, tip_contact: pad, joints: proximal}"}) {
    Rig r(yaml);
    r.frame.q = bent();
    r.frame.qd << 0.1, -0.2, 0.3, 0.1;
    r.frame.tau = holding(bent());
    r.frame.tip_force.setConstant(0.5);
    r.dm.command_context().force_normal_B.setConstant(0.7);
    r.dm.command_context().tip_tick.assign(2, 1000000);
    r.tick();
    r.tick();
    testing::CountAllocations count;
    for (int k = 0; k < 100; ++k) r.tick();
    EXPECT_EQ(count.count(), 0u) << yaml;
  }
}

TEST(StressRateEnergy, AStepInTheRateShowsAndFadesAConstantReadsZero) {
  Rig r("{type: stress_rate_energy, window_s: 0.005, cutoff_hz: 5}");
  r.frame.stress_rate.setConstant(3.0);
  for (int k = 0; k < 20; ++k) EXPECT_EQ(r.tick(), 0.0);  // primed on a constant
  r.frame.stress_rate[1] = 103.0;  // a 100 kPa/s step on the right finger
  const double first = r.tick();
  EXPECT_NEAR(first, 100.0 * 100.0 * std::pow(1.0 / (1.0 + M_SQRT2 * std::tan(M_PI * 5e-3) +
                                                     std::pow(std::tan(M_PI * 5e-3), 2)), 2) / 5.0,
              1.0);
  for (int k = 0; k < 2000; ++k) r.tick();
  EXPECT_LT(r.tick(), 1e-3);
}

TEST(MassMatrix, SymmetricPositiveAndTheKineticEnergyOfTheLinks) {
  const HandModel& hand = two_finger_hand();
  std::vector<Eigen::Isometry3d> X(hand.links().size()), Xh(hand.links().size());
  Eigen::VectorXd q = bent(), qd(4);
  qd << 0.3, -0.7, 0.5, 0.2;
  hand.forward_kinematics(q, X);
  Eigen::MatrixXd M;
  hand.mass_matrix(X, M);
  ASSERT_EQ(M.rows(), 4);
  EXPECT_LT((M - M.transpose()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(M).eigenvalues().minCoeff(), 0.0);
  // the fingers branch at the palm: no coupling between them
  EXPECT_EQ(M.block(0, 2, 2, 2).cwiseAbs().maxCoeff(), 0.0);
  // 1/2 qd^T M qd = sum of the links' 1/2 m v_c^2 + 1/2 w^T I w, by differences of poses
  const double h = 1e-7;
  hand.forward_kinematics(q + h * qd, Xh);
  double T = 0.0;
  for (std::size_t l = 0; l < hand.links().size(); ++l) {
    const Inertial& in = hand.links()[l].inertial;
    const Eigen::Vector3d c = X[l] * in.X_LC.translation(), ch = Xh[l] * in.X_LC.translation();
    const Eigen::Vector3d v = (ch - c) / h;
    const Eigen::AngleAxisd dR(Xh[l].linear() * X[l].linear().transpose());
    const Eigen::Vector3d w = dR.angle() / h * dR.axis();
    const Eigen::Matrix3d R = X[l].linear() * in.X_LC.linear();
    T += 0.5 * in.mass_kg * v.squaredNorm() + 0.5 * w.dot(R * in.inertia_C * R.transpose() * w);
  }
  EXPECT_NEAR(0.5 * qd.dot(M * qd), T, 1e-6 * T);
}

}  // namespace
}  // namespace dexphase::control
