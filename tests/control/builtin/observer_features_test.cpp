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
}

TEST(TorqueResidual, TheTickPathAllocatesNothing) {
  if (!testing::AllocCounter::available())
    GTEST_SKIP() << "allocation counting interposes malloc, which AddressSanitizer owns";
  Rig r("{type: torque_residual}");
  r.frame.q = bent();
  r.frame.qd << 0.1, -0.2, 0.3, 0.1;
  r.frame.tau = holding(bent());
  r.tick();
  r.tick();
  testing::CountAllocations count;
  for (int k = 0; k < 100; ++k) r.tick();
  EXPECT_EQ(count.count(), 0u);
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
