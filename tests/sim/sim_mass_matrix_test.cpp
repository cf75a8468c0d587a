// HandModel::mass_matrix against Bullet's Featherstone dynamics of the same hand: at rest
// and without gravity, a unit torque on joint i gives the joint accelerations M^-1 e_i
// (btMultiBody's articulated-body algorithm), so M times Bullet's accelerations is the
// identity. Over random configurations of every hand in scenes/hands that has no mimic
// follower (a follower's coupling is a constraint in Bullet, outside the ABA).
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "dexphase/control/model/hand_model.hpp"
#include "dexphase/control/spec/scene_spec.hpp"
#include "dexphase/sim/world.hpp"

namespace dexphase::sim {
namespace {

constexpr double kTorque = 1e-4;  // N m

TEST(SimMassMatrix, MassMatrixTimesBulletsAccelerationsIsTheIdentity) {
  int hands = 0;
  for (const auto& e : std::filesystem::directory_iterator(std::string(DEXPHASE_SCENES_DIR) + "/hands")) {
    if (e.path().extension() != ".urdf") continue;
    const control::HandModel hand = control::HandModel::from_urdf_file(e.path().string());
    bool mimic = false;
    for (const control::Joint& j : hand.joints()) mimic = mimic || j.is_follower();
    if (mimic || hand.dof() == 0) continue;
    ++hands;
    control::SceneSpec s;
    s.hand.urdf = e.path().string();
    s.hand.base.position = Eigen::Vector3d(0.1, -0.2, 0.3);
    s.hand.base.rpy = Eigen::Vector3d(0.3, -0.2, 0.7);
    s.task.control_rate_hz = 1000;
    World world(s, hand);
    btMultiBody& mb = world.bullet_hand();
    std::mt19937_64 rng(3);
    std::vector<Eigen::Isometry3d> X(hand.links().size());
    double worst = 0.0;
    for (int trial = 0; trial < 10; ++trial) {
      Eigen::VectorXd q(hand.dof());
      for (int d = 0; d < hand.dof(); ++d) {
        const control::Joint& j = hand.dof_joint(d);
        std::uniform_real_distribution<double> u(std::max(j.lower, -2.0), std::min(j.upper, 2.0));
        q[d] = u(rng);
      }
      Eigen::MatrixXd Minv(hand.dof(), hand.dof());
      const double dt = 1e-3;
      for (int i = 0; i < hand.dof(); ++i) {
        world.set_joint_state(q, Eigen::VectorXd::Zero(hand.dof()));
        mb.clearForcesAndTorques();
        // a small torque: Bullet clamps joint speeds at 100 rad/s (btMultiBody's maxCoordinateVelocity)
        mb.addJointTorque(world.bullet_link(hand.dof_joint(i).child_link), kTorque);
        btAlignedObjectArray<btScalar> r;
        btAlignedObjectArray<btVector3> v;
        btAlignedObjectArray<btMatrix3x3> m;
        mb.computeAccelerationsArticulatedBodyAlgorithmMultiDof(dt, r, v, m, false, false, false);
        for (int d = 0; d < hand.dof(); ++d)
          Minv(d, i) = mb.getJointVel(world.bullet_link(hand.dof_joint(d).child_link)) / (dt * kTorque);
      }
      mb.clearForcesAndTorques();
      hand.forward_kinematics(q, X);
      Eigen::MatrixXd M;
      hand.mass_matrix(X, M);
      const Eigen::MatrixXd I = M * Minv;
      worst = std::max(worst, (I - Eigen::MatrixXd::Identity(hand.dof(), hand.dof())).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst, 1e-6) << e.path();
  }
  EXPECT_GE(hands, 2);
}

}  // namespace
}  // namespace dexphase::sim
