// control::Geometry (FCL) held against the Bullet world (sim::World's ground truth):
// over seeded random hand configurations near walls, posts, spheres and the table, when
// FCL says a link penetrates an obstacle by more than 0.5 mm Bullet has a penetrating
// contact between the two, and the other way round. Two- and three-finger hands.
//
// The one known difference of the two models: Bullet rounds the edges and corners of
// boxes and cylinders by their collision margin (10% of the smallest half extent: 0.7-0.8
// mm on the finger cylinders, 2 mm on a 40 mm block), FCL does not; so Bullet's shapes lie
// inside FCL's. Hence: FCL's distance never exceeds Bullet's (0.1 mm of slack); Bullet
// penetrating by 0.5 mm means FCL penetrates; FCL penetrating by 0.5 mm plus what the two
// shapes' rounding can hide means Bullet penetrates.
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <random>
#include <string>

#include "dexphase/control/model/geometry.hpp"
#include "dexphase/sim/world.hpp"
#include "support/sim_scene.hpp"

namespace dexphase::testing {
namespace {

constexpr double kBand_m = 0.0005;

// a task the World only reads the control rate of
const char* kPauseTask = R"(
task:
  root: Top
  control_rate_hz: 1000
  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: Pause, phases: [Pause]}
    - name: Pause
      outcome: success
)";

struct Counts {
  int pairs = 0;
  int fcl_penetrating = 0, bullet_penetrating = 0;
  int both = 0;
  double worst_depth_gap_m = 0.0;  // |d_fcl - d_bullet| where both penetrate
};

// How far Bullet's version of a shape falls short of the exact one at its worst edge or
// corner: Bullet keeps boxes and cylinders inside their sides but rounds their edges by
// the collision margin, min(0.04 m, 10% of the smallest half extent); spheres, capsules
// and mesh hulls (margin 0) are exact.
double bullet_rounding_m(control::Shape::Type type, const Eigen::Vector3d& size) {
  switch (type) {
    case control::Shape::Type::kBox: return (std::sqrt(3.0) - 1.0) * std::min(0.04, 0.05 * size.minCoeff());
    case control::Shape::Type::kCylinder:
      return (std::sqrt(2.0) - 1.0) * std::min(0.04, 0.1 * std::min(size.x(), 0.5 * size.y()));
    case control::Shape::Type::kSphere:
    case control::Shape::Type::kCapsule:
    case control::Shape::Type::kMesh: return 0.0;
  }
  return 0.0;
}

// Random configurations of `hand_file` among `obstacles_yaml`; physics at the control rate,
// so that Bullet's collision pass of the one step sees exactly the teleported hand.
Counts compare(const std::string& hand_file, const std::string& base, const std::string& obstacles_yaml,
               double q_range, int trials, unsigned seed) {
  const control::LoadedScene s = load_test_scene("hand:\n  urdf: hands/" + hand_file + "\n  base: " + base + "\n" +
                                                 obstacles_yaml + "\nphysics: {rate_hz: 1000}\n" + kPauseTask);
  Counts n;
  if (!s.ok()) return n;
  const control::HandModel& hand = *s.hand;
  control::Geometry geometry(hand, s.spec);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-q_range, q_range);
  std::vector<Eigen::Isometry3d> X_BL(hand.links().size());
  control::HandCommand relaxed;
  relaxed.resize(hand.dof());

  // the rounding allowance of each link and obstacle (the table is a box)
  std::vector<double> link_rounding(hand.links().size(), 0.0), obstacle_rounding;
  for (std::size_t l = 0; l < hand.links().size(); ++l)
    for (const control::Shape& sh : hand.links()[l].collisions)
      link_rounding[l] = std::max(link_rounding[l], bullet_rounding_m(sh.type, sh.size));
  for (const control::ObstacleSpec& o : s.spec.obstacles)
    obstacle_rounding.push_back(bullet_rounding_m(o.shape.type, o.shape.size_m));
  if (s.spec.table.present) obstacle_rounding.push_back(bullet_rounding_m(control::Shape::Type::kBox, s.spec.table.size));

  for (int trial = 0; trial < trials; ++trial) {
    Eigen::VectorXd q(hand.dof());
    for (int i = 0; i < hand.dof(); ++i) q[i] = u(rng);
    // a fresh world per configuration: no contact point survives from another one
    sim::World world(s.spec, hand);
    world.set_joint_state(q, Eigen::VectorXd::Zero(hand.dof()));
    world.step(relaxed);
    const sim::GroundTruth& gt = world.ground_truth();

    hand.forward_kinematics(q, X_BL);
    geometry.update(world.X_WB(), X_BL, 0.0);

    // the palm is fixed, as are these obstacles: Bullet never pairs them
    for (int l = 1; l < geometry.link_count(); ++l) {
      if (!geometry.link_has_shapes(l)) continue;
      for (int o = 0; o < geometry.obstacle_count(); ++o) {
        ++n.pairs;
        const double d_fcl = geometry.distance(l, o);
        const double d_bullet = gt.link_obstacle_distance_m(l, o);
        const double allowance = link_rounding[static_cast<std::size_t>(l)] + obstacle_rounding[static_cast<std::size_t>(o)];
        const std::string what = "trial " + std::to_string(trial) + ": link " +
                                 hand.links()[static_cast<std::size_t>(l)].name + " / " +
                                 geometry.obstacle_names()[static_cast<std::size_t>(o)] + ": FCL " +
                                 std::to_string(d_fcl) + " m, Bullet " + std::to_string(d_bullet) + " m";
        // FCL penetrates: Bullet too, once past what its rounded edges can hide
        if (d_fcl < -kBand_m) {
          ++n.fcl_penetrating;
          if (d_fcl < -kBand_m - allowance) {
            EXPECT_LT(d_bullet, 0.0) << what;
          }
        }
        // Bullet penetrates: FCL too
        if (d_bullet < -kBand_m) {
          ++n.bullet_penetrating;
          EXPECT_LT(d_fcl, 0.0) << what;
        }
        // Bullet's shapes lie inside FCL's: FCL never reads farther apart (0.1 mm of solver slack)
        if (std::isfinite(d_bullet)) {
          EXPECT_LE(d_fcl, d_bullet + 1e-4) << what;
        }
        if (d_fcl < 0.0 && d_bullet < 0.0) {
          ++n.both;
          n.worst_depth_gap_m = std::max(n.worst_depth_gap_m, std::abs(d_fcl - d_bullet));
        }
      }
    }
  }
  std::printf("%s: %d pairs, FCL penetrating %d, Bullet penetrating %d, both %d, worst depth gap %.3g mm\n",
              hand_file.c_str(), n.pairs, n.fcl_penetrating, n.bullet_penetrating, n.both,
              1e3 * n.worst_depth_gap_m);
  return n;
}

TEST(GeometryAgainstBullet, TwoFingerHandPenetrationsAgree) {
  // fingers in the x-z plane, tips at z = 0.075 m and x = -+0.04 at q = 0; walls beyond
  // their reach outward, a sphere and a lying post between and under them, and a table
  // the straight fingertips sink into
  const std::string obstacles = R"(
obstacles:
  - {name: wall_r, shape: {type: box, size: [0.01, 0.3, 0.3]}, pose: {position: [0.10, 0, 0.15]}}
  - {name: wall_l, shape: {type: box, size: [0.01, 0.3, 0.3]}, pose: {position: [-0.11, 0, 0.15]}}
  - {name: ball, shape: {type: sphere, radius: 0.015}, pose: {position: [0, 0, 0.09]}}
  - {name: post, shape: {type: cylinder, radius: 0.01, length: 0.3}, pose: {position: [0.05, 0, 0.06], rpy: [1.5707963267948966, 0, 0]}}
table: {height: 0.07, size: [0.6, 0.6, 0.05]}
)";
  const Counts n = compare("two_finger.urdf", "{position: [0, 0, 0.2]}", obstacles, 1.2, 400, 7);
  // the configurations do reach into the obstacles, often
  EXPECT_GE(n.fcl_penetrating, 200);
  EXPECT_GE(n.bullet_penetrating, 200);
}

TEST(GeometryAgainstBullet, ThreeFingerHandPenetrationsAgree) {
  // fingers at 0, 120 and 240 degrees, tips 0.04 m from the palm axis at z = 0.085 m
  const std::string obstacles = R"(
obstacles:
  - {name: wall, shape: {type: box, size: [0.01, 0.3, 0.3]}, pose: {position: [0.10, 0, 0.2]}}
  - {name: block, shape: {type: box, size: [0.04, 0.04, 0.04]}, pose: {position: [0, 0, 0.11], rpy: [0, 0, 0.3]}}
  - {name: ball, shape: {type: sphere, radius: 0.02}, pose: {position: [-0.07, 0.07, 0.12]}}
  - {name: post, shape: {type: cylinder, radius: 0.012, length: 0.3}, pose: {position: [-0.06, -0.06, 0.15]}}
table: {height: 0.08, size: [0.6, 0.6, 0.05]}
)";
  const Counts n = compare("three_finger.urdf", "{position: [0, 0, 0.2], rpy: [0, 0, 0.2]}", obstacles, 1.0, 400, 11);
  EXPECT_GE(n.fcl_penetrating, 200);
  EXPECT_GE(n.bullet_penetrating, 200);
}

}  // namespace
}  // namespace dexphase::testing
