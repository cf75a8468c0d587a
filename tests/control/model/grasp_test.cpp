// Grasp matrix identities for two, three and four point contacts with friction, and the
// object frame estimated from the contacts (grasp.hpp).
#include "dexphase/control/model/grasp.hpp"

#include <gtest/gtest.h>

#include <random>

namespace dexphase::control {
namespace {

Points3 points(std::initializer_list<Eigen::Vector3d> ps) {
  Points3 P(3, static_cast<Eigen::Index>(ps.size()));
  Eigen::Index i = 0;
  for (const auto& p : ps) P.col(i++) = p;
  return P;
}

Eigen::Vector3d centroid(const Points3& P) { return P.rowwise().mean(); }

// contacts around a 40 mm cube, as the hands in scenes/hands grasp it
Points3 two_contacts() { return points({{-0.0285, 0.0, -0.124}, {0.0285, 0.0, -0.124}}); }
Points3 three_contacts() {
  return points({{0.028, 0.0, -0.10}, {-0.016, 0.0277, -0.10}, {-0.016, -0.0277, -0.098}});
}
Points3 four_contacts() {
  return points({{0.0276, 0.0, -0.10}, {0.0, 0.0276, -0.101}, {-0.0276, 0.0, -0.10}, {0.0, -0.0276, -0.099}});
}

Wrench random_wrench(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Wrench W;
  for (int i = 0; i < 6; ++i) W[i] = u(rng) * (i < 3 ? 2.0 : 0.05);
  return W;
}

class GraspIdentities : public ::testing::TestWithParam<int> {
 protected:
  Points3 P() const {
    switch (GetParam()) {
      case 2: return two_contacts();
      case 3: return three_contacts();
      default: return four_contacts();
    }
  }
};

TEST_P(GraspIdentities, PseudoInverseReproducesEveryReachableWrench) {
  const Points3 p = P();
  GraspMatrix g(GetParam());
  g.update(p, centroid(p));
  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    Wrench W = random_wrench(rng);
    if (GetParam() == 2) {
      // two contacts cannot twist the object about the line through them
      const Eigen::Vector3d e = (p.col(1) - p.col(0)).normalized();
      W.tail<3>() -= e * e.dot(W.tail<3>());
    }
    Eigen::VectorXd f;
    g.distribute(W, f);
    EXPECT_LT((g.wrench(f) - W).norm(), 1e-12 * (1.0 + W.norm())) << "trial " << trial;
    EXPECT_LT((g.G() * f - W).norm(), 1e-12 * (1.0 + W.norm()));
  }
}

TEST_P(GraspIdentities, InternalForcesProduceNoNetWrench) {
  const Points3 p = P();
  const int n = GetParam();
  GraspMatrix g(n);
  g.update(p, centroid(p));
  // the projector is onto null(G): G P = 0, P^2 = P, P = P^T, dim = 3n - rank
  EXPECT_LT((g.G() * g.internal_projector()).norm(), 1e-12);
  EXPECT_LT((g.internal_projector() * g.internal_projector() - g.internal_projector()).norm(), 1e-12);
  EXPECT_LT((g.internal_projector() - g.internal_projector().transpose()).norm(), 1e-12);
  EXPECT_NEAR(g.internal_projector().trace(), 3 * n - g.rank(), 1e-9);
  // every pairwise squeeze is internal, and the projector keeps it
  ASSERT_EQ(g.pair_basis().cols(), n * (n - 1) / 2);
  EXPECT_LT((g.G() * g.pair_basis()).norm(), 1e-12);
  EXPECT_LT((g.internal_projector() * g.pair_basis() - g.pair_basis()).norm(), 1e-12);
  // any force set, once projected, sums to zero force and zero moment
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  Eigen::VectorXd f(3 * n), f_int;
  for (int i = 0; i < 3 * n; ++i) f[i] = u(rng);
  g.project_internal(f, f_int);
  const Wrench W = g.wrench(f_int);
  EXPECT_LT(W.head<3>().norm(), 1e-12);
  EXPECT_LT(W.tail<3>().norm(), 1e-12);
}

TEST_P(GraspIdentities, PseudoInverseIsMoorePenrose) {
  const Points3 p = P();
  GraspMatrix g(GetParam());
  g.update(p, centroid(p));
  const Eigen::MatrixXd G = g.G(), Gp = g.G_pinv();
  EXPECT_LT((G * Gp * G - G).norm(), 1e-12);
  EXPECT_LT((Gp * G * Gp - Gp).norm(), 1e-9);
  EXPECT_LT(((G * Gp) - (G * Gp).transpose()).norm(), 1e-12);
  EXPECT_LT(((Gp * G) - (Gp * G).transpose()).norm(), 1e-12);
}

TEST_P(GraspIdentities, PureForceAboutTheCentroidIsSharedEqually) {
  const Points3 p = P();
  const int n = GetParam();
  GraspMatrix g(n);
  g.update(p, centroid(p));
  Wrench W = Wrench::Zero();
  W.head<3>() << 0.3, -0.2, 0.75;
  Eigen::VectorXd f;
  g.distribute(W, f);
  for (int i = 0; i < n; ++i) EXPECT_LT((f.segment<3>(3 * i) - W.head<3>() / n).norm(), 1e-12) << "contact " << i;
}

INSTANTIATE_TEST_SUITE_P(Contacts, GraspIdentities, ::testing::Values(2, 3, 4),
                         [](const auto& p) { return std::to_string(p.param) + "_fingers"; });

TEST(GraspMatrix, RankOfTwoThreeAndFourContacts) {
  GraspMatrix g2(2), g3(3), g4(4);
  g2.update(two_contacts(), centroid(two_contacts()));
  g3.update(three_contacts(), centroid(three_contacts()));
  g4.update(four_contacts(), centroid(four_contacts()));
  EXPECT_EQ(g2.rank(), 5);
  EXPECT_EQ(g3.rank(), 6);
  EXPECT_EQ(g4.rank(), 6);
}

TEST(GraspMatrix, TwoContactSqueezeIsAlongTheirLine) {
  GraspMatrix g(2);
  const Points3 p = two_contacts();
  g.update(p, centroid(p));
  // the pair column pushes contact 0 toward contact 1 and back
  Eigen::VectorXd expected(6);
  expected << 1, 0, 0, -1, 0, 0;
  EXPECT_LT((g.pair_basis().col(0) - expected).norm(), 1e-15);
}

TEST(GraspMatrix, RefusesBadSizes) {
  try {
    GraspMatrix g(0);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "GraspMatrix: needs at least one contact, got 0");
  }
  GraspMatrix g(3);
  try {
    g.update(two_contacts(), Eigen::Vector3d::Zero());
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "GraspMatrix::update: expected 3 contact points, got 2");
  }
}

// --- object frame ---

TEST(ObjectFrame, TwoContactsGiveCentroidAndLine) {
  ObjectFrameEstimator est(2);
  const Points3 p = two_contacts();
  est.update(p, Points3::Zero(3, 2));
  EXPECT_LT((est.position_B() - Eigen::Vector3d(0.0, 0.0, -0.124)).norm(), 1e-15);
  EXPECT_LT((est.axis_B() - Eigen::Vector3d::UnitX()).norm(), 1e-15);
  EXPECT_LT((est.orientation_coords() - Eigen::Vector3d::UnitX()).norm(), 1e-15);
  // a target line turned by 0.1 rad about y: the error is sin(0.1) about y
  const Eigen::Vector3d target(std::cos(0.1), 0.0, -std::sin(0.1));
  const Eigen::Vector3d err = est.orientation_error(target);
  EXPECT_NEAR(err.y(), std::sin(0.1), 1e-15);
  EXPECT_NEAR(err.x(), 0.0, 1e-15);
  EXPECT_NEAR(err.z(), 0.0, 1e-15);
}

TEST(ObjectFrame, PlaneFrameTurnsWithTheContacts) {
  const Points3 p = three_contacts();
  ObjectFrameEstimator a(3), b(3);
  a.update(p, Points3::Zero(3, 3));
  // counter-clockwise seen from above: the plane normal points up
  EXPECT_GT(a.axis_B().z(), 0.99);
  const Eigen::Matrix3d R0 = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(0.01, -0.02, 0.03);
  Points3 q(3, 3);
  for (int i = 0; i < 3; ++i) q.col(i) = R0 * p.col(i) + t;
  b.update(q, Points3::Zero(3, 3));
  EXPECT_LT((b.R_B() - R0 * a.R_B()).norm(), 1e-12);
  EXPECT_LT((b.position_B() - (R0 * a.position_B() + t)).norm(), 1e-15);
  // the rotation that takes frame a to frame b is R0
  const Eigen::Vector3d err = a.orientation_error(b.orientation_coords());
  const Eigen::AngleAxisd aa(R0);
  EXPECT_LT((err - aa.angle() * aa.axis()).norm(), 1e-12);
}

TEST(ObjectFrame, AngularVelocityFromTipVelocities) {
  const Eigen::Vector3d w(0.3, -0.5, 1.2), v(0.01, 0.02, -0.03);
  for (int n : {2, 3, 4}) {
    const Points3 p = n == 2 ? two_contacts() : (n == 3 ? three_contacts() : four_contacts());
    const Eigen::Vector3d c = centroid(p);
    Points3 V(3, n);
    for (int i = 0; i < n; ++i) V.col(i) = v + w.cross(p.col(i) - c);
    ObjectFrameEstimator est(n);
    est.update(p, V);
    EXPECT_LT((est.velocity_B() - v).norm(), 1e-15) << n;
    Eigen::Vector3d expected = w;
    if (n == 2) expected -= est.axis_B() * est.axis_B().dot(w);  // the spin about the line is not seen
    EXPECT_LT((est.angular_velocity_B() - expected).norm(), 1e-12) << n;
  }
}

}  // namespace
}  // namespace dexphase::control
