// control::Geometry (FCL): signed distances and nearest points against closed-form
// cases, kinematic obstacles, the broadphase's range, allocation after warm-up, and the
// link_clearance feature and constraint through the data manager and the executive.
#include "dexphase/control/model/geometry.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "dexphase/control/core/data_manager.hpp"
#include "dexphase/control/core/executive.hpp"
#include "dexphase/control/model/obstacle_motion.hpp"
#include "support/alloc_counter.hpp"
#include "support/task_builder.hpp"

namespace dexphase::testing {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A one-link "hand": a base without shapes and, on a prismatic joint along x, a probe link
// that carries `collision` (URDF <geometry> content) at `origin` (URDF xyz rpy).
HandModel probe_hand(const std::string& collision, const std::string& origin = "0 0 0",
                     const std::string& rpy = "0 0 0") {
  const std::string urdf = R"(<?xml version="1.0"?>
<robot name="probe">
  <link name="base"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="probe">
    <inertial><mass value="0.01"/><inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial>
    <collision><origin xyz=")" + origin + R"(" rpy=")" + rpy + R"("/><geometry>)" + collision +
                           R"(</geometry></collision>
  </link>
  <joint name="slide" type="prismatic">
    <parent link="base"/><child link="probe"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
</robot>)";
  return HandModel::from_urdf_string(urdf, "probe.urdf");
}

ObstacleSpec box_obstacle(const std::string& name, const Eigen::Vector3d& size, const Eigen::Vector3d& at,
                          const Eigen::Vector3d& rpy = Eigen::Vector3d::Zero()) {
  ObstacleSpec o;
  o.name = name;
  o.shape.type = Shape::Type::kBox;
  o.shape.size_m = size;
  o.pose.position = at;
  o.pose.rpy = rpy;
  return o;
}

TableSpec no_table() { return TableSpec{}; }

// The probe link (index 1) at X_WL; the base (index 0) at the origin.
std::vector<Eigen::Isometry3d> probe_at(const Eigen::Vector3d& p, const Eigen::Matrix3d& R = Eigen::Matrix3d::Identity()) {
  std::vector<Eigen::Isometry3d> X(2, Eigen::Isometry3d::Identity());
  X[1].linear() = R;
  X[1].translation() = p;
  return X;
}

const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
constexpr int kProbe = 1;

// --- closed-form distances -------------------------------------------------------------

// a 0.1 m cube centred at the origin (faces at +-0.05) and a probe above or beside it
struct CubeCase : ::testing::Test {
  std::vector<ObstacleSpec> cube{box_obstacle("cube", {0.1, 0.1, 0.1}, Eigen::Vector3d::Zero())};
};

TEST_F(CubeCase, SphereAboveBoxIsTheGapWithTheNearestPointsOnBothSurfaces) {
  const HandModel hand = probe_hand(R"(<sphere radius="0.01"/>)");
  Geometry g(hand, cube, no_table());
  g.update(I, probe_at({0.01, -0.02, 0.08}), 0.0);
  EXPECT_NEAR(g.distance(kProbe, 0), 0.02, 1e-9);
  EXPECT_NEAR((g.nearest_on_link_W(kProbe, 0) - Eigen::Vector3d(0.01, -0.02, 0.07)).norm(), 0.0, 1e-9);
  EXPECT_NEAR((g.nearest_on_obstacle_W(kProbe, 0) - Eigen::Vector3d(0.01, -0.02, 0.05)).norm(), 0.0, 1e-9);
  EXPECT_EQ(g.link_clearance(kProbe), g.distance(kProbe, 0));
  EXPECT_EQ(g.link_nearest_obstacle(kProbe), 0);
  EXPECT_EQ(g.min_link(), kProbe);
  EXPECT_EQ(g.min_obstacle(), 0);
}

TEST_F(CubeCase, SpherePenetratingBoxIsMinusTheDepth) {
  const HandModel hand = probe_hand(R"(<sphere radius="0.01"/>)");
  Geometry g(hand, cube, no_table());
  g.update(I, probe_at({0.0, 0.0, 0.055}), 0.0);
  EXPECT_NEAR(g.distance(kProbe, 0), -0.005, 1e-9);
  // the deepest points of each shape inside the other
  EXPECT_NEAR((g.nearest_on_link_W(kProbe, 0) - Eigen::Vector3d(0, 0, 0.045)).norm(), 0.0, 1e-9);
  EXPECT_NEAR((g.nearest_on_obstacle_W(kProbe, 0) - Eigen::Vector3d(0, 0, 0.05)).norm(), 0.0, 1e-9);
}

TEST_F(CubeCase, BoxBesideBoxAndRotatedByFortyFiveDegrees) {
  const HandModel hand = probe_hand(R"(<box size="0.02 0.02 0.02"/>)");
  Geometry g(hand, cube, no_table());
  g.update(I, probe_at({0.1, 0.0, 0.0}), 0.0);
  EXPECT_NEAR(g.distance(kProbe, 0), 0.04, 1e-9);
  // a corner now points at the cube: half the diagonal, 0.01 sqrt(2)
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  g.update(I, probe_at({0.1, 0.0, 0.0}, Rz), 0.0);
  EXPECT_NEAR(g.distance(kProbe, 0), 0.05 - 0.01 * std::sqrt(2.0), 1e-7);
  EXPECT_NEAR(g.nearest_on_link_W(kProbe, 0).x(), 0.1 - 0.01 * std::sqrt(2.0), 1e-7);
  EXPECT_NEAR(g.nearest_on_obstacle_W(kProbe, 0).x(), 0.05, 1e-7);
}

TEST_F(CubeCase, BoxPenetratingBoxIsMinusTheOverlap) {
  const HandModel hand = probe_hand(R"(<box size="0.02 0.02 0.02"/>)");
  Geometry g(hand, cube, no_table());
  g.update(I, probe_at({0.055, 0.0, 0.0}), 0.0);
  EXPECT_NEAR(g.distance(kProbe, 0), -0.005, 1e-7);
}

TEST_F(CubeCase, CylinderUprightAndLyingBesideBox) {
  // radius 10 mm, length 40 mm along the shape's z
  const HandModel hand = probe_hand(R"(<cylinder radius="0.01" length="0.04"/>)");
  Geometry g(hand, cube, no_table());
  g.update(I, probe_at({0.08, 0.0, 0.0}), 0.0);
  EXPECT_NEAR(g.distance(kProbe, 0), 0.02, 1e-6);
  // lying along x: its flat end faces the cube
  const Eigen::Matrix3d Ry = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  g.update(I, probe_at({0.1, 0.0, 0.0}, Ry), 0.0);
  EXPECT_NEAR(g.distance(kProbe, 0), 0.03, 1e-6);
  // above the cube, lying: its side is 10 mm above its axis
  g.update(I, probe_at({0.0, 0.0, 0.07}, Ry), 0.0);
  EXPECT_NEAR(g.distance(kProbe, 0), 0.01, 1e-6);
  // sunk 4 mm into the top face
  g.update(I, probe_at({0.0, 0.0, 0.056}, Ry), 0.0);
  EXPECT_NEAR(g.distance(kProbe, 0), -0.004, 1e-6);
}

TEST_F(CubeCase, RotatedBoxCornerInBoxIsTheCornersDepth) {
  const HandModel hand = probe_hand(R"(<box size="0.02 0.02 0.02"/>)");
  Geometry g(hand, cube, no_table());
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  g.update(I, probe_at({0.06, 0.0, 0.0}, Rz), 0.0);
  const double depth = 0.05 - (0.06 - 0.01 * std::sqrt(2.0));
  EXPECT_NEAR(g.distance(kProbe, 0), -depth, 1e-9);
  // the corner's edge (on the x axis, at every z of the probe) and the face under it
  EXPECT_NEAR(g.nearest_on_link_W(kProbe, 0).x(), 0.05 - depth, 1e-9);
  EXPECT_NEAR(g.nearest_on_link_W(kProbe, 0).y(), 0.0, 1e-9);
  EXPECT_NEAR(g.nearest_on_obstacle_W(kProbe, 0).x(), 0.05, 1e-9);
}

TEST(Geometry, BoxSunkOntoACapsulesCap) {
  // an upright capsule obstacle: radius 10 mm, 40 mm between its cap centres (top at z = 0.03)
  ObstacleSpec pill;
  pill.name = "pill";
  pill.shape.type = Shape::Type::kCapsule;
  pill.shape.size_m = {0.01, 0.04, 0};
  const HandModel hand = probe_hand(R"(<box size="0.02 0.02 0.02"/>)");
  Geometry g(hand, {pill}, no_table());
  g.update(I, probe_at({0.0, 0.0, 0.037}), 0.0);  // the box's bottom at z = 0.027
  EXPECT_NEAR(g.distance(kProbe, 0), -0.003, 1e-9);
  EXPECT_NEAR((g.nearest_on_link_W(kProbe, 0) - Eigen::Vector3d(0, 0, 0.027)).norm(), 0.0, 1e-6);
  EXPECT_NEAR((g.nearest_on_obstacle_W(kProbe, 0) - Eigen::Vector3d(0, 0, 0.03)).norm(), 0.0, 1e-6);
  g.update(I, probe_at({0.0, 0.0, 0.05}), 0.0);
  EXPECT_NEAR(g.distance(kProbe, 0), 0.01, 1e-6);
}

// a finger-like cylinder through a wall, the deep overlap FCL's contact depth (MPR) gets
// wrong many times over: the way out is along the cylinder's axis
TEST(Geometry, CylinderThroughAWallIsPushedOutAlongItsAxis) {
  const HandModel hand = probe_hand(R"(<cylinder radius="0.007" length="0.05"/>)");
  Geometry g(hand, {box_obstacle("wall", {0.01, 0.3, 0.3}, {0.1, 0, 0.15})}, no_table());
  const Eigen::Matrix3d Ry = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  // centred in the wall, axis along its normal: 5 mm of wall + 25 mm of cylinder
  g.update(I, probe_at({0.1, 0.0, 0.1}, Ry), 0.0);
  EXPECT_NEAR(g.distance(kProbe, 0), -0.030, 1e-9);
  // 8 mm of it inside, from the near side
  g.update(I, probe_at({0.095 - 0.025 + 0.008, 0.0, 0.1}, Ry), 0.0);
  EXPECT_NEAR(g.distance(kProbe, 0), -0.008, 1e-9);
  EXPECT_NEAR(g.nearest_on_obstacle_W(kProbe, 0).x(), 0.095, 1e-9);
}

TEST(Geometry, SpherePenetratingSphereIsTheOverlapOfTheRadii) {
  const HandModel hand = probe_hand(R"(<sphere radius="0.01"/>)");
  ObstacleSpec ball;
  ball.name = "ball";
  ball.shape.type = Shape::Type::kSphere;
  ball.shape.size_m = {0.02, 0, 0};
  Geometry g(hand, {ball}, no_table());
  g.update(I, probe_at({0.0, 0.025, 0.0}), 0.0);
  EXPECT_NEAR(g.distance(kProbe, 0), -0.005, 1e-9);
  EXPECT_NEAR((g.nearest_on_link_W(kProbe, 0) - Eigen::Vector3d(0, 0.015, 0)).norm(), 0.0, 1e-6);
  EXPECT_NEAR((g.nearest_on_obstacle_W(kProbe, 0) - Eigen::Vector3d(0, 0.02, 0)).norm(), 0.0, 1e-6);
  g.update(I, probe_at({0.0, 0.04, 0.0}), 0.0);
  EXPECT_NEAR(g.distance(kProbe, 0), 0.01, 1e-12);
}

TEST_F(CubeCase, ShapeOffsetInItsLinkAndTheBasePoseAreApplied) {
  // the sphere sits 0.03 m along the link's x; the link is rotated +90 deg about z, so the
  // sphere lands at y = 0.03 from the link origin; the base is lifted by 0.1 m
  const HandModel hand = probe_hand(R"(<sphere radius="0.01"/>)", "0.03 0 0");
  Geometry g(hand, cube, no_table());
  Eigen::Isometry3d X_WB = I;
  X_WB.translation() = Eigen::Vector3d(0, 0, 0.1);
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  g.update(X_WB, probe_at({0.0, 0.0, -0.03}, Rz), 0.0);
  // sphere centre (0, 0.03, 0.07): 0.02 above the top face minus the radius
  EXPECT_NEAR(g.distance(kProbe, 0), 0.01, 1e-9);
  EXPECT_NEAR((g.nearest_on_link_W(kProbe, 0) - Eigen::Vector3d(0, 0.03, 0.06)).norm(), 0.0, 1e-9);
}

// --- range, aggregates, the table ----------------------------------------------------

TEST(Geometry, PairsBeyondTheRangeReadInfinityWithNoExactQuery) {
  const HandModel hand = probe_hand(R"(<sphere radius="0.01"/>)");
  GeometryOptions options;
  options.max_range_m = 0.09;
  Geometry g(hand, {box_obstacle("near", {0.02, 0.02, 0.02}, {0.1, 0, 0}),
                    box_obstacle("far", {0.02, 0.02, 0.02}, {1.0, 0, 0})},
             no_table(), options);
  g.update(I, probe_at({0.0, 0.0, 0.0}), 0.0);
  EXPECT_NEAR(g.distance(kProbe, 0), 0.08, 1e-9);
  EXPECT_EQ(g.distance(kProbe, 1), kInf);
  EXPECT_TRUE(std::isnan(g.nearest_on_link_W(kProbe, 1).x()));
  EXPECT_EQ(g.exact_queries(), 1);
  // the base has no shapes: it reads +inf against everything
  EXPECT_FALSE(g.link_has_shapes(0));
  EXPECT_EQ(g.link_clearance(0), kInf);
  EXPECT_EQ(g.link_nearest_obstacle(0), -1);
  // both out of range: nothing measured at all
  g.update(I, probe_at({0.5, 0.5, 0.5}), 0.0);
  EXPECT_EQ(g.min_clearance(), kInf);
  EXPECT_EQ(g.min_link(), -1);
  EXPECT_EQ(g.exact_queries(), 0);
}

TEST(Geometry, TheTableIsAnObstacleNamedTableUnderItsTopFace) {
  const HandModel hand = probe_hand(R"(<sphere radius="0.01"/>)");
  TableSpec table;
  table.present = true;
  table.height = 0.02;
  table.size = {0.6, 0.6, 0.05};
  table.center = {0.1, -0.1};
  Geometry g(hand, {box_obstacle("post", {0.02, 0.02, 0.2}, {0.05, 0, 0.1})}, table);
  ASSERT_EQ(g.obstacle_count(), 2);
  EXPECT_EQ(g.obstacle_names()[1], "table");
  EXPECT_EQ(g.obstacle_index("table"), 1);
  EXPECT_EQ(g.obstacle_index("post"), 0);
  EXPECT_EQ(g.obstacle_index("nope"), -1);
  EXPECT_NEAR((g.X_WO(1).translation() - Eigen::Vector3d(0.1, -0.1, -0.005)).norm(), 0.0, 1e-12);
  g.update(I, probe_at({-0.05, 0.0, 0.05}), 0.0);
  EXPECT_NEAR(g.distance(kProbe, 1), 0.02, 1e-9);  // 0.05 - 0.02 - radius
  EXPECT_NEAR(g.distance(kProbe, 0), 0.08, 1e-9);  // post face at x = 0.04
  EXPECT_NEAR(g.link_clearance(kProbe), 0.02, 1e-9);
  EXPECT_EQ(g.link_nearest_obstacle(kProbe), 1);
  EXPECT_NEAR(g.min_clearance(), 0.02, 1e-9);
}

TEST(Geometry, BadShapesAndATableClashAreRefused) {
  const HandModel hand = probe_hand(R"(<sphere radius="0.01"/>)");
  try {
    Geometry g(hand, {box_obstacle("flat", {0.1, 0.0, 0.1}, {0, 0, 0})}, no_table());
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "Geometry: obstacle `flat`: shape sizes must be > 0 m");
  }
  TableSpec table;
  table.present = true;
  try {
    Geometry g(hand, {box_obstacle("table", {0.1, 0.1, 0.1}, {0, 0, 0})}, table);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "Geometry: obstacle `table` clashes with the scene's table");
  }
  Geometry g(hand, {}, no_table());
  try {
    g.update(I, std::vector<Eigen::Isometry3d>(3, I), 0.0);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "Geometry::update: X_BL holds 3 poses, the hand has 2 links");
  }
}

// --- kinematic obstacles -------------------------------------------------------------

ObstacleSpec moving_block() {
  // a 20 mm cube from x = 0.10 at t = 0.5 s to x = 0.04 at t = 1.5 s, then held
  ObstacleSpec o = box_obstacle("block", {0.02, 0.02, 0.02}, {0.3, 0.0, 0.0}, {0, 0, 0});
  WaypointSpec a, b;
  a.t = 0.5;
  a.position = {0.10, 0.0, 0.0};
  b.t = 1.5;
  b.position = {0.04, 0.0, 0.0};
  o.waypoints = {a, b};
  return o;
}

TEST(ObstacleMotion, PiecewiseLinearBetweenWaypointsAndHeldOutside) {
  const ObstacleSpec o = moving_block();
  EXPECT_NEAR(obstacle_pose_W(o, 0.0).translation().x(), 0.10, 1e-15);  // before the first: held there
  EXPECT_NEAR(obstacle_pose_W(o, 1.0).translation().x(), 0.07, 1e-15);
  EXPECT_NEAR(obstacle_pose_W(o, 1.5).translation().x(), 0.04, 1e-15);
  EXPECT_NEAR(obstacle_pose_W(o, 9.0).translation().x(), 0.04, 1e-15);
  EXPECT_NEAR(obstacle_velocity_W(o, 1.0).x(), -0.06, 1e-15);
  EXPECT_EQ(obstacle_velocity_W(o, 0.2), Eigen::Vector3d::Zero());
  EXPECT_EQ(obstacle_velocity_W(o, 2.0), Eigen::Vector3d::Zero());
  ObstacleSpec still = box_obstacle("still", {0.1, 0.1, 0.1}, {1, 2, 3}, {0, 0, M_PI / 2});
  EXPECT_EQ(obstacle_pose_W(still, 5.0).translation(), Eigen::Vector3d(1, 2, 3));
  EXPECT_NEAR((obstacle_pose_W(still, 5.0).linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(),
              0.0, 1e-15);
}

TEST(Geometry, KinematicObstacleFollowsItsWaypoints) {
  const HandModel hand = probe_hand(R"(<sphere radius="0.01"/>)");
  Geometry g(hand, {moving_block()}, no_table());
  EXPECT_TRUE(g.obstacle_kinematic(0));
  const auto X = probe_at({0.0, 0.0, 0.0});
  // distance = x(t) - half side - radius
  for (double t : {0.0, 0.5, 0.75, 1.0, 1.25, 1.5, 3.0}) {
    const double x = t <= 0.5 ? 0.10 : (t >= 1.5 ? 0.04 : 0.10 - 0.06 * (t - 0.5));
    g.update(I, X, t);
    EXPECT_NEAR(g.distance(kProbe, 0), x - 0.02, 1e-9) << "t = " << t;
    EXPECT_NEAR(g.X_WO(0).translation().x(), x, 1e-12) << "t = " << t;
  }
  // and back in time (a replay or a second run): the broadphase follows
  g.update(I, X, 0.0);
  EXPECT_NEAR(g.distance(kProbe, 0), 0.08, 1e-9);
}

// --- allocation ----------------------------------------------------------------------

TEST(Geometry, NoAllocationAfterWarmUpOutsideFclsNarrowphase) {
  if (!AllocCounter::available()) GTEST_SKIP() << "allocation counter unavailable (sanitizer build)";
  const HandModel hand = probe_hand(R"(<sphere radius="0.01"/>)");
  std::vector<ObstacleSpec> obstacles;
  for (int i = 0; i < 20; ++i) obstacles.push_back(box_obstacle("o" + std::to_string(i), {0.02, 0.02, 0.02}, {1.0 + i, 0, 0}));
  obstacles.push_back(moving_block());
  Geometry g(hand, obstacles, no_table());
  const auto far = probe_at({0.0, 5.0, 0.0});
  g.update(I, far, 0.0);
  // every pair out of range, a kinematic obstacle moving: the broadphase alone
  {
    CountAllocations count;
    for (int i = 0; i < 100; ++i) g.update(I, far, 0.01 * i);
    EXPECT_EQ(count.count(), 0u);
  }
  EXPECT_EQ(g.exact_queries(), 0);
}

// allocations of one update with one near pair, after a warm-up at the same place
std::uint64_t allocations_of_update(Geometry& g, const std::vector<Eigen::Isometry3d>& X) {
  g.update(I, X, 0.0);
  CountAllocations count;
  g.update(I, X, 0.0);
  return count.count();
}

TEST(Geometry, FclNarrowphaseAllocationsPerExactQueryAreWhatTheHeaderSays) {
  if (!AllocCounter::available()) GTEST_SKIP() << "allocation counter unavailable (sanitizer build)";
  const std::vector<ObstacleSpec> cube{box_obstacle("cube", {0.1, 0.1, 0.1}, Eigen::Vector3d::Zero())};
  // sphere/box apart: FCL's closed form, nothing allocated
  const HandModel sphere = probe_hand(R"(<sphere radius="0.01"/>)");
  Geometry gs(sphere, cube, no_table());
  EXPECT_EQ(allocations_of_update(gs, probe_at({0.08, 0.0, 0.0})), 0u);
  EXPECT_EQ(gs.exact_queries(), 1);
  // box/box apart: libccd GJK, two support objects newed per query
  const HandModel box = probe_hand(R"(<box size="0.02 0.02 0.02"/>)");
  Geometry gb(box, cube, no_table());
  EXPECT_EQ(allocations_of_update(gb, probe_at({0.08, 0.0, 0.0})), 2u);
  // penetrating: the same GJK query; the depth search allocates nothing
  EXPECT_EQ(allocations_of_update(gb, probe_at({0.055, 0.0, 0.0})), 2u);
  EXPECT_NEAR(gb.distance(kProbe, 0), -0.005, 1e-9);
  EXPECT_EQ(allocations_of_update(gs, probe_at({0.055, 0.0, 0.0})), 0u);
  EXPECT_EQ(gb.exact_queries(), 1);
}

// --- the link_clearance feature and constraint -------------------------------------

using std::chrono::nanoseconds;
nanoseconds at_tick(int tick) { return nanoseconds(static_cast<std::int64_t>(tick) * 1'000'000); }

// The left fingertip sphere's centre in B at q = 0.
Eigen::Vector3d left_tip_centre_B(const HandModel& hand) {
  std::vector<Eigen::Isometry3d> X(hand.links().size());
  hand.forward_kinematics(Eigen::VectorXd::Zero(hand.dof()), X);
  const Finger& f = hand.fingers()[static_cast<std::size_t>(hand.finger_index("left"))];
  return X[static_cast<std::size_t>(f.tip_link)] * f.p_tip_L;
}

// A 20 mm cube rising under the left fingertip (radius 8 mm): the gap closes from 30 mm
// at t = 0 to 0 at t = 1 s, linearly.
ObstacleSpec rising_block(const HandModel& hand, const Eigen::Isometry3d& X_WB) {
  const Eigen::Vector3d tip_W = X_WB * left_tip_centre_B(hand);
  const double r = 0.008, half = 0.01;
  ObstacleSpec o = box_obstacle("block", {0.02, 0.02, 0.02}, Eigen::Vector3d::Zero());
  WaypointSpec a, b;
  a.t = 0.0;
  a.position = tip_W - Eigen::Vector3d(0, 0, r + half + 0.03);
  b.t = 1.0;
  b.position = tip_W - Eigen::Vector3d(0, 0, r + half);
  o.waypoints = {a, b};
  return o;
}

// Hold (left finger) until the left finger comes within 2 mm of an obstacle (soft 10 mm).
TaskSpec clearance_task(const std::string& feature_params, const std::string& constraint_params) {
  TaskBuilder b;
  b.feature("clear_l", "{type: link_clearance, " + feature_params + "}");
  b.manager("Top", {chain("main", "Hold", {"Hold", "Retreat"})});
  auto& hold = b.action("Hold", {"left"});
  ConstraintSpec c;
  c.name = "too_close";
  c.impl = plugin("{type: link_clearance, " + constraint_params + "}");
  c.soft = 0.010;
  c.hard = 0.002;
  c.upper = false;
  c.event = "too_close";
  c.path = "task.phases.Hold.constraints.too_close";
  hold.constraints = {c};
  hold.exits = {exit_to("too_close", to_phase("Retreat"))};
  b.action("Retreat", {"left"}).outcome = "failure";
  return b.spec();
}

struct ClearanceRig {
  explicit ClearanceRig(TaskSpec s, bool attach = true)
      : spec(std::move(s)),
        hand(two_finger_hand()),
        X_WB(Eigen::Translation3d(0.1, -0.2, 0.3) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ())),
        geometry(hand, {rising_block(hand, X_WB)}, no_table()),
        backend(hand),
        exec(spec, hand, backend.layout()) {
    backend.activate(nullptr);
    frame.resize(backend.layout());
    if (attach) exec.data().set_geometry(&geometry, X_WB);
  }
  void run_to(int ticks) {
    while (tick < ticks && !exec.finished()) {
      backend.advance(tick * 1e-3);
      backend.read(frame);
      backend.write(exec.tick(at_tick(tick), frame));
      ++tick;
    }
  }
  std::vector<Record> of_kind(RecordKind k) const {
    std::vector<Record> out;
    for (const Record& r : exec.recorder().records())
      if (r.kind == k) out.push_back(r);
    return out;
  }
  TaskSpec spec;
  const HandModel& hand;
  Eigen::Isometry3d X_WB;
  Geometry geometry;
  ScriptedHand backend;
  Executive exec;
  SensorFrame frame;
  int tick = 0;
};

TEST(LinkClearance, FeatureReadsTheFingersDistanceEachTick) {
  ClearanceRig rig(clearance_task("finger: left", "finger: left"));
  const int f = rig.exec.data().feature_index("clear_l");
  rig.run_to(501);  // last tick at t = 0.5 s: the gap is 15 mm
  EXPECT_NEAR(rig.exec.data().feature(f), 0.015, 1e-9);
  EXPECT_EQ(rig.exec.data().geometry(), &rig.geometry);
  EXPECT_NEAR(rig.geometry.time_s(), 0.5, 1e-12);
}

TEST(LinkClearance, ConstraintIsSoftBelowTenMillimetresAndHardBelowTwo) {
  ClearanceRig rig(clearance_task("finger: left", "link: left_tip, obstacle: block"));
  rig.run_to(1200);
  const auto v = rig.of_kind(RecordKind::kViolation);
  ASSERT_EQ(v.size(), 2u);
  // gap = 0.03 (1 - t): below 0.010 from t = 0.667 s, below 0.002 from t = 0.934 s
  EXPECT_FALSE(v[0].hard);
  EXPECT_EQ(v[0].t, at_tick(667));
  EXPECT_NEAR(v[0].value, 0.03 * (1 - 0.667), 1e-9);
  EXPECT_DOUBLE_EQ(v[0].limit, 0.010);
  EXPECT_TRUE(v[1].hard);
  EXPECT_EQ(v[1].t, at_tick(934));
  EXPECT_NEAR(v[1].value, 0.03 * (1 - 0.934), 1e-9);
  EXPECT_DOUBLE_EQ(v[1].limit, 0.002);
  const auto commits = rig.of_kind(RecordKind::kCommit);
  ASSERT_EQ(commits.size(), 1u);
  EXPECT_EQ(rig.exec.task().event_name(commits[0].event), "too_close");
  EXPECT_EQ(commits[0].t, at_tick(934));
  EXPECT_EQ(rig.exec.outcome_name(), "failure");
}

TEST(LinkClearance, TheRightFingerIsFarFromTheBlock) {
  // the right finger's clearance to the block never drops below the soft limit
  ClearanceRig rig(clearance_task("finger: right", "finger: right, obstacle: block"));
  rig.run_to(1200);
  EXPECT_TRUE(rig.of_kind(RecordKind::kViolation).empty());
  EXPECT_GT(rig.exec.data().feature(0), 0.010);
}

TEST(LinkClearance, WithoutGeometryOrWithAnUnknownObstacleTheTaskGoesSafeWithTheReason) {
  {
    ClearanceRig rig(clearance_task("finger: left", "finger: left"), /*attach=*/false);
    rig.run_to(10);
    EXPECT_EQ(rig.exec.status(), Executive::Status::kSafe);
    EXPECT_EQ(rig.exec.fault(),
              "link_clearance: no geometry attached to the data manager (DataManager::set_geometry)");
  }
  {
    ClearanceRig rig(clearance_task("finger: left, obstacle: nope", "finger: left"));
    rig.run_to(10);
    EXPECT_EQ(rig.exec.status(), Executive::Status::kSafe);
    EXPECT_EQ(rig.exec.fault(), "link_clearance: the scene has no obstacle `nope`");
  }
}

TEST(LinkClearance, BadParamsAreDiagnosedWithThePath) {
  const Registry& reg = Registry::builtin();
  ASSERT_NE(reg.feature("link_clearance"), nullptr);
  const Registry::ConstraintType* constraint = reg.constraint("link_clearance");
  ASSERT_NE(constraint, nullptr);
  if (constraint) {
    EXPECT_FALSE(constraint->natural);
  }
  BuildContext ctx(two_finger_hand());
  auto diag_of = [&](const std::string& yaml) {
    Diagnostics d;
    auto f = reg.make_feature(plugin(yaml, "task.features.c"), ctx, d);
    EXPECT_EQ(f, nullptr);
    return d.items().empty() ? std::string() : d.items()[0].path + ": " + d.items()[0].message;
  };
  EXPECT_EQ(diag_of("{type: link_clearance, link: left_tip, finger: left}"),
            "task.features.c: give exactly one of `link` (a link name), `finger` (a finger name) or `fingers` (a list of "
            "finger names)");
  EXPECT_EQ(diag_of("{type: link_clearance}"),
            "task.features.c: give exactly one of `link` (a link name), `finger` (a finger name) or `fingers` (a list of "
            "finger names)");
  EXPECT_EQ(diag_of("{type: link_clearance, link: nail}"),
            "task.features.c.link: unknown link `nail`; the hand's links are palm, left_proximal, left_tip, "
            "right_proximal, right_tip");
  EXPECT_EQ(diag_of("{type: link_clearance, fingers: [left, thumb]}"),
            "task.features.c.fingers: unknown finger `thumb`; the hand's fingers are left, right");
  EXPECT_EQ(diag_of("{type: link_clearance, fingers: [left], finger: left}").substr(0, 38),
            "task.features.c: give exactly one of `");
  EXPECT_EQ(diag_of("{type: link_clearance, finger: thumb}"),
            "task.features.c.finger: unknown finger `thumb`; the hand's fingers are left, right");
  EXPECT_EQ(diag_of("{type: link_clearance, finger: left, obstacel: x}").substr(0, 24), "task.features.c.obstacel");
}

}  // namespace
}  // namespace dexphase::testing
