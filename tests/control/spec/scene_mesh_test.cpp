// The scene's collision-mesh keys: hand.package_path (relative to the scene file),
// hand.collision (a link's geometry replaced, with poses; unknown links), and
// hand.mesh.max_hull_vertices, read from the file and through --set.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "dexphase/control/spec/scene_loader.hpp"
#include "support/sim_scene.hpp"

namespace dexphase::control {
namespace {

namespace fs = std::filesystem;

const std::string kData = std::string(DEXPHASE_SOURCE_DIR) + "/tests/data/meshes";

const char* kUrdf = R"(<?xml version="1.0"?>
<robot name="meshy">
  <link name="palm">
    <collision><geometry><mesh filename="package://parts/cube.stl"/></geometry></collision>
  </link>
  <link name="finger">
    <inertial><mass value="0.05"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><mesh filename="package://parts/missing.stl"/></geometry></collision>
  </link>
  <joint name="j" type="revolute">
    <parent link="palm"/><child link="finger"/><origin xyz="0.1 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
)";

const std::string kTask = dexphase::testing::idle_task("finger");

// a scene folder: scene.yaml beside hand.urdf, the meshes in pkgs/parts/
class SceneMeshTest : public ::testing::Test {
 protected:
  void SetUp() override {
    unsetenv("DEXPHASE_PACKAGE_PATH");
    unsetenv("ROS_PACKAGE_PATH");
    dir_ = fs::temp_directory_path() / ("dexphase_scene_mesh_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "pkgs/parts");
    fs::copy_file(kData + "/cube.stl", dir_ / "pkgs/parts/cube.stl");
    std::ofstream(dir_ / "hand.urdf") << kUrdf;
  }
  void TearDown() override { fs::remove_all(dir_); }

  LoadedScene load(const std::string& hand_keys, const std::vector<Override>& overrides = {}) {
    std::ofstream(dir_ / "scene.yaml") << "hand:\n  urdf: hand.urdf\n" << hand_keys << kTask;
    LoadOptions o;
    o.overrides = overrides;
    return load_scene_file((dir_ / "scene.yaml").string(), o);
  }
  std::string scene() const { return (dir_ / "scene.yaml").string(); }

  fs::path dir_;
};

TEST_F(SceneMeshTest, PackagePathAndCollisionOverride) {
  const LoadedScene s = load(R"(  package_path: [pkgs]
  collision:
    finger:
      - {type: box, size: [0.01, 0.02, 0.03], pose: {position: [0, 0, 0.04], rpy: [0, 0, 1.5707963267948966]}}
      - {type: sphere, radius: 0.005}
  mesh: {max_hull_vertices: 6, decomposition: per_part}
)");
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  EXPECT_TRUE(s.spec.hand.mesh_per_part);
  EXPECT_EQ(s.spec.hand.package_path, std::vector<std::string>{(dir_ / "pkgs").string()});
  EXPECT_EQ(s.spec.hand.max_hull_vertices, 6);
  // the palm's cube found on the scene's package path, capped at 6 of its 8 vertices
  const Shape& palm = s.hand->links()[0].collisions.at(0);
  ASSERT_EQ(palm.type, Shape::Type::kMesh);
  EXPECT_EQ(palm.mesh->file, (dir_ / "pkgs/parts/cube.stl").string());
  EXPECT_EQ(palm.mesh->vertices.size(), 6u);
  EXPECT_EQ(palm.mesh->hull_vertices, 8u);
  ASSERT_EQ(s.diagnostics.warning_count(), 1u) << s.diagnostics.str();
  EXPECT_NE(s.diagnostics.items()[0].message.find("more than hand.mesh.max_hull_vertices = 6"), std::string::npos);
  // the finger's missing mesh is never opened: its geometry is the scene's
  const auto& finger = s.hand->links()[1].collisions;
  ASSERT_EQ(finger.size(), 2u);
  EXPECT_EQ(finger[0].type, Shape::Type::kBox);
  EXPECT_EQ(finger[0].size, Eigen::Vector3d(0.01, 0.02, 0.03));
  EXPECT_LT((finger[0].X_LS.translation() - Eigen::Vector3d(0, 0, 0.04)).norm(), 1e-15);
  EXPECT_LT((finger[0].X_LS.linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-12);
  EXPECT_EQ(finger[1].type, Shape::Type::kSphere);
  EXPECT_EQ(finger[1].size.x(), 0.005);
}

TEST_F(SceneMeshTest, WithoutTheOverrideTheMissingMeshIsTheError) {
  const LoadedScene s = load("  package_path: [pkgs]\n");
  EXPECT_EQ(s.diagnostics.str(),
            (dir_ / "hand.urdf").string() + ":8:26: error: hand.link.finger.collision: mesh file "
            "\"package://parts/missing.stl\" not found; tried " + (dir_ / "pkgs/parts/missing.stl").string() +
            " (hand.collision can replace the link's collision geometry)\n");
}

TEST_F(SceneMeshTest, SetChangesTheCap) {
  const LoadedScene s = load("  package_path: [pkgs]\n  collision: {finger: []}\n",
                             {{"hand.mesh.max_hull_vertices", "5"}});
  ASSERT_TRUE(s.hand) << s.diagnostics.str();
  EXPECT_EQ(s.spec.hand.max_hull_vertices, 5);
  EXPECT_FALSE(s.spec.hand.mesh_per_part);
  EXPECT_EQ(s.hand->links()[0].collisions.at(0).mesh->vertices.size(), 5u);
  EXPECT_TRUE(s.hand->links()[1].collisions.empty());
}

TEST_F(SceneMeshTest, UnknownLinkIsAnErrorAtTheScene) {
  const LoadedScene s = load("  package_path: [pkgs]\n  collision:\n    fingr: []\n");
  EXPECT_EQ(s.diagnostics.str(),
            scene() + ":5:5: error: hand.collision.fingr: hand 'meshy' has no link `fingr`; did you mean `finger`?\n" +
                (dir_ / "hand.urdf").string() +
                ":8:26: error: hand.link.finger.collision: mesh file \"package://parts/missing.stl\" not found; "
                "tried " + (dir_ / "pkgs/parts/missing.stl").string() +
                " (hand.collision can replace the link's collision geometry)\n");
}

TEST_F(SceneMeshTest, BadValuesAreErrors) {
  const LoadedScene s = load(R"(  package_path: {a: 1}
  collision:
    finger: {type: box}
    palm:
      - {type: box, size: [0.01, 0.01, 0.01], colour: red}
  mesh: {max_hull_vertices: 2, decomposition: convex}
)", {});
  EXPECT_FALSE(s.ok());
  const std::string d = s.diagnostics.str();
  EXPECT_NE(d.find(scene() + ":3:17: error: hand.package_path: expected a list of folders, got a map"), std::string::npos) << d;
  EXPECT_NE(d.find(scene() + ":5:13: error: hand.collision.finger: expected a list of shapes"), std::string::npos) << d;
  EXPECT_NE(d.find("hand.collision.palm.0.colour: unknown key `colour`"), std::string::npos) << d;
  EXPECT_NE(d.find("hand.mesh.max_hull_vertices"), std::string::npos) << d;
  EXPECT_NE(d.find("hand.mesh.decomposition"), std::string::npos) << d;
}

}  // namespace
}  // namespace dexphase::control
