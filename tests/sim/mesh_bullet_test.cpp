// Collision meshes in the simulator: Bullet's btConvexHullShape and FCL's Convex are made
// from the same hull (HandModel's ConvexMesh) and agree on support points and boxes to
// 1e-9; a ball dropped on a mesh-hulled link comes to rest on the hull's surface.
#include <BulletCollision/CollisionShapes/btConvexHullShape.h>
#include <fcl/geometry/shape/convex.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <unistd.h>

#include "bullet_convert.hpp"
#include "dexphase/control/model/hand_model.hpp"
#include "dexphase/sim/world.hpp"
#include "support/shared_hands.hpp"
#include "support/sim_scene.hpp"

namespace dexphase::testing {
namespace {

namespace fs = std::filesystem;
using control::ConvexMesh;
using control::HandModel;
using control::Shape;

const std::string kData = std::string(DEXPHASE_SOURCE_DIR) + "/tests/data/meshes";

// a palm whose collision is `mesh` at height 0.1 m, and one finger beside it
std::string urdf(const std::string& mesh) {
  return R"(<?xml version="1.0"?>
<robot name="mesh_palm">
  <link name="palm">
    <inertial><mass value="0.3"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.1"/><geometry><mesh filename=")" + mesh + R"("/></geometry></collision>
  </link>
  <link name="f_tip">
    <inertial><mass value="0.02"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><sphere radius="0.005"/></geometry></collision>
  </link>
  <joint name="j" type="revolute">
    <parent link="palm"/><child link="f_tip"/><origin xyz="0.2 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
)";
}

// the hand of `urdf(mesh)`, read as if from `urdf_file`
HandModel load_hand(const std::string& mesh, const std::string& urdf_file) {
  return HandModel::from_urdf_string(urdf(mesh), urdf_file);
}

// FCL's Convex as control::Geometry builds it: the hull's vertices and triangles
fcl::Convexd fcl_convex(const ConvexMesh& m) {
  auto vertices = std::make_shared<std::vector<Eigen::Vector3d>>(m.vertices);
  auto faces = std::make_shared<std::vector<int>>();
  for (const auto& t : m.triangles) faces->insert(faces->end(), {3, t[0], t[1], t[2]});
  return fcl::Convexd(vertices, static_cast<int>(m.triangles.size()), faces);
}

void expect_bullet_matches_fcl(const ConvexMesh& m) {
  const auto hull = sim::detail::make_convex_hull(m);
  EXPECT_EQ(hull->getMargin(), 0.0);
  EXPECT_EQ(hull->getNumPoints(), static_cast<int>(m.vertices.size()));
  fcl::Convexd convex = fcl_convex(m);
  convex.computeLocalAABB();
  btVector3 lo, hi;
  hull->getAabb(btTransform::getIdentity(), lo, hi);
  EXPECT_LT((sim::detail::from_bt(lo) - convex.aabb_local.min_).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((sim::detail::from_bt(hi) - convex.aabb_local.max_).cwiseAbs().maxCoeff(), 1e-9);
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  for (int k = 0; k < 500; ++k) {
    const Eigen::Vector3d d(g(rng), g(rng), g(rng));
    const Eigen::Vector3d p_bullet = sim::detail::from_bt(hull->localGetSupportingVertex(sim::detail::to_bt(d)));
    const Eigen::Vector3d& p_fcl = convex.findExtremeVertex(d);
    // the same support value; the same point unless two vertices tie
    EXPECT_NEAR(d.dot(p_bullet), d.dot(p_fcl), 1e-9 * d.norm()) << k;
    EXPECT_LT((p_bullet - p_fcl).norm(), 1e-9) << k;
  }
}

TEST(MeshBullet, HullAgreesWithFclOnTestMeshes) {
  for (const char* name : {"cube.stl", "tetra.dae"}) {
    SCOPED_TRACE(name);
    const HandModel h = load_hand(name, kData + "/hand.urdf");
    const Shape& s = h.links()[0].collisions.at(0);
    ASSERT_EQ(s.type, Shape::Type::kMesh);
    expect_bullet_matches_fcl(*s.mesh);
  }
}

TEST(MeshBullet, HullAgreesWithFclOnTheFrankaHand) {
  DEXPHASE_REQUIRE_SHARED_HANDS();
  const std::string root = dexphase::test::shared_hand("franka_hand");
  control::HandLoadOptions o;
  o.package_path = {root};
  for (const char* name : {"hand.stl", "finger.stl"}) {
    SCOPED_TRACE(name);
    const HandModel h = HandModel::from_urdf_string(
        urdf(std::string("package://franka_description/meshes/collision/") + name), root + "/test.urdf", o);
    const Shape& s = h.links()[0].collisions.at(0);
    ASSERT_TRUE(s.mesh);
    expect_bullet_matches_fcl(*s.mesh);
  }
}

// how far `p` lies outside the hull (negative: inside), from its face planes
double hull_distance(const ConvexMesh& m, const Eigen::Vector3d& p) {
  double d = -1e9;
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d& a = m.vertices[static_cast<std::size_t>(t[0])];
    const Eigen::Vector3d n = (m.vertices[static_cast<std::size_t>(t[1])] - a)
                                  .cross(m.vertices[static_cast<std::size_t>(t[2])] - a)
                                  .normalized();
    d = std::max(d, n.dot(p - a));
  }
  return d;
}

TEST(MeshBullet, BallRestsOnTheHullSurface) {
  const fs::path dir = fs::temp_directory_path() / ("dexphase_mesh_bullet_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "hand.urdf") << urdf("package://meshes/cube.stl");
  const double r = 0.01;
  const std::string scene = R"(
hand:
  urdf: )" + (dir / "hand.urdf").string() + R"(
  package_path: [)" + std::string(DEXPHASE_SOURCE_DIR) + R"(/tests/data]
objects:
  - name: ball
    shape: {type: sphere, radius: 0.01}
    mass: 0.05
    pose: {position: [0.004, -0.006, 0.135]}
physics: {rate_hz: 4000}
)" + testing::idle_task("f");
  const control::LoadedScene s = load_test_scene(scene);
  fs::remove_all(dir);
  ASSERT_TRUE(s.hand);
  const Shape& palm = s.hand->links()[0].collisions.at(0);
  ASSERT_EQ(palm.type, Shape::Type::kMesh);
  sim::World w(s.spec, *s.hand);
  control::HandCommand c;
  c.resize(w.hand().dof());
  while (w.time_s() < 0.5) w.step(c);
  // the cube's top face is at 0.1 + 0.02 m
  const Eigen::Vector3d p = w.ground_truth().objects.at(0).X_WO.translation();
  EXPECT_NEAR(p.z(), 0.12 + r, 1e-3);
  EXPECT_NEAR(p.x(), 0.004, 1e-3);
  EXPECT_NEAR(p.y(), -0.006, 1e-3);
  // Bullet's contact point lies on the hull's surface
  int n = 0;
  for (const sim::ContactPoint& cp : w.ground_truth().contacts) {
    const bool palm_ball = (cp.a.kind == sim::BodyRef::Kind::kHandLink && cp.a.index == 0 &&
                            cp.b.kind == sim::BodyRef::Kind::kObject) ||
                           (cp.b.kind == sim::BodyRef::Kind::kHandLink && cp.b.index == 0 &&
                            cp.a.kind == sim::BodyRef::Kind::kObject);
    if (!palm_ball) continue;
    ++n;
    const Eigen::Vector3d p_S = palm.X_LS.inverse() * cp.position_W;  // the hand's base is at the origin
    EXPECT_LT(std::abs(hull_distance(*palm.mesh, p_S)), 1e-3) << cp.position_W.transpose();
    EXPECT_GT(cp.normal_force_n, 0.0);
  }
  EXPECT_GE(n, 1);
}

}  // namespace
}  // namespace dexphase::testing
