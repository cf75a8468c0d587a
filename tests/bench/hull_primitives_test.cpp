// bench/hull_primitives.hpp, the primitive stand-ins real_hands_bench gives a hand's
// collision meshes: every mesh hull becomes the box of its vertices in the link frame
// (holding all of them, touching each of its faces), a link's primitives are kept, and the
// `hand.collision` override written from them loads a scene with 0 errors without opening
// a mesh file. On a small hand of tests/data/meshes and on the four public hands.
#include "hull_primitives.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <unistd.h>

#include "dexphase/control/spec/scene_loader.hpp"
#include "support/shared_hands.hpp"
#include "support/temp_root.hpp"

namespace dexphase::bench {
namespace {

namespace fs = std::filesystem;
using control::HandModel;
using control::Shape;

const std::string kData = std::string(DEXPHASE_SOURCE_DIR) + "/tests/data/meshes";

std::string work_dir(const std::string& name) {
  static const testing::TempRoot root("dexphase_hull_primitives");
  return root.fresh(name);
}

// a palm with a box and a finger with a scaled, rotated, offset tetrahedron and a
// rotated box
const char* kUrdf = R"(<?xml version="1.0"?>
<robot name="tetra_hand">
  <link name="palm">
    <collision><geometry><box size="0.04 0.04 0.01"/></geometry></collision>
  </link>
  <link name="finger">
    <inertial><mass value="0.02"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision>
      <origin xyz="0.01 -0.02 0.03" rpy="0.3 -0.2 0.5"/>
      <geometry><mesh filename="tetra.stl" scale="0.02 0.01 0.005"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.05" rpy="0.1 0.7 -1.2"/>
      <geometry><box size="0.01 0.02 0.005"/></geometry>
    </collision>
  </link>
  <joint name="j" type="revolute">
    <parent link="palm"/><child link="finger"/><origin xyz="0 0 0.01"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
)";

std::string idle_task(const std::string& finger) {
  return "task:\n  root: Top\n  control_rate_hz: 1000\n  phases:\n"
         "    - {name: Top, type: manager, chains: [{name: main, entry: Idle, phases: [Idle]}]}\n"
         "    - {name: Idle, fingers: [\"" +
         finger + "\"], law: {type: relax}, trajectory: {type: hold}, outcome: success}\n";
}

// a scene of `urdf` (absolute) with these extra hand keys and an idle task
control::LoadedScene load_scene(const std::string& dir, const std::string& urdf, const std::string& hand_keys,
                                const std::string& finger) {
  const std::string file = dir + "/scene.yaml";
  std::ofstream(file) << "hand:\n  urdf: " << urdf << "\n" << hand_keys << idle_task(finger);
  return control::load_scene_file(file);
}

// How far (m) the box leaves out the farthest vertex of `mesh` (<= 0: it holds them all),
// and how far the nearest vertex stays from the box's farthest face (0: each face is touched).
struct Fit {
  double outside = -1.0;
  double slack = 0.0;
};
Fit fit_of(const Shape& box, const Shape& mesh) {
  const Eigen::Vector3d c = box.X_LS.translation(), h = 0.5 * box.size;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  Fit f;
  for (const Eigen::Vector3d& v_S : mesh.mesh->vertices) {
    const Eigen::Vector3d d = box.X_LS.linear().transpose() * (mesh.X_LS * v_S - c);  // in the box frame
    f.outside = std::max(f.outside, (d.cwiseAbs() - h).maxCoeff());
    lo = lo.cwiseMin(d);
    hi = hi.cwiseMax(d);
  }
  f.slack = std::max((lo + h).cwiseAbs().maxCoeff(), (hi - h).cwiseAbs().maxCoeff());
  return f;
}

void expect_same_shape(const Shape& a, const Shape& b, const std::string& what) {
  EXPECT_EQ(a.type, b.type) << what;
  EXPECT_LT((a.size - b.size).cwiseAbs().maxCoeff(), 1e-15) << what;
  EXPECT_LT((a.X_LS.translation() - b.X_LS.translation()).cwiseAbs().maxCoeff(), 1e-15) << what;
  EXPECT_LT((a.X_LS.linear() - b.X_LS.linear()).cwiseAbs().maxCoeff(), 1e-12) << what;
}

class HullPrimitives : public ::testing::Test {
 protected:
  void SetUp() override {
    unsetenv("DEXPHASE_PACKAGE_PATH");
    unsetenv("ROS_PACKAGE_PATH");
    dir_ = work_dir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::copy_file(kData + "/tetra.stl", dir_ + "/tetra.stl");
    std::ofstream(dir_ + "/hand.urdf") << kUrdf;
  }
  std::string dir_;
};

TEST_F(HullPrimitives, EachHullBecomesTheBoxOfItsVerticesInTheLinkFrame) {
  const HandModel hand = HandModel::from_urdf_file(dir_ + "/hand.urdf");
  const Shape& tetra = hand.links()[1].collisions.at(0);
  ASSERT_EQ(tetra.type, Shape::Type::kMesh);
  ASSERT_EQ(tetra.mesh->vertices.size(), 4u);
  const auto collision = primitive_collision(hand);
  // the palm has no mesh: not overridden
  ASSERT_EQ(collision.size(), 1u);
  ASSERT_EQ(collision.count("finger"), 1u);
  const std::vector<Shape>& shapes = collision.at("finger");
  ASSERT_EQ(shapes.size(), 2u);
  EXPECT_EQ(shapes[0].type, Shape::Type::kBox);
  EXPECT_TRUE(shapes[0].X_LS.linear().isIdentity(0.0));  // axis-aligned in the link frame
  const Fit f = fit_of(shapes[0], tetra);
  EXPECT_LT(f.outside, 1e-15);
  EXPECT_LT(f.slack, 1e-15);
  // the tetrahedron turned by the origin's rpy: its box is not the scaled unit box
  EXPECT_GT((shapes[0].size - Eigen::Vector3d(0.02, 0.01, 0.005)).cwiseAbs().maxCoeff(), 1e-3);
  // the rotated box stays as it is
  expect_same_shape(shapes[1], hand.links()[1].collisions.at(1), "the finger's box");
}

TEST_F(HullPrimitives, AFlatHullGetsTheThinnestBoxASceneAccepts) {
  Shape flat;
  flat.type = Shape::Type::kMesh;
  auto mesh = std::make_shared<control::ConvexMesh>();
  mesh->vertices = {{0, 0, 0.01}, {0.02, 0, 0.01}, {0, 0.03, 0.01}};
  flat.mesh = mesh;
  const Shape box = hull_box(flat);
  EXPECT_EQ(box.size, Eigen::Vector3d(0.02, 0.03, kMinBoxSide));
  EXPECT_LT((box.X_LS.translation() - Eigen::Vector3d(0.01, 0.015, 0.01)).norm(), 1e-15);
}

TEST_F(HullPrimitives, TheOverrideLoadsWithoutOpeningTheMesh) {
  const HandModel hand = HandModel::from_urdf_file(dir_ + "/hand.urdf");
  const auto collision = primitive_collision(hand);
  fs::remove(dir_ + "/tetra.stl");
  // without the override the missing mesh is an error: the scene below cannot have opened it
  const control::LoadedScene without = load_scene(dir_, dir_ + "/hand.urdf", "", "finger");
  ASSERT_FALSE(without.ok());
  EXPECT_NE(without.diagnostics.str().find("tetra.stl\" not found"), std::string::npos) << without.diagnostics.str();

  const control::LoadedScene s = load_scene(dir_, dir_ + "/hand.urdf", collision_yaml(collision), "finger");
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  EXPECT_EQ(s.diagnostics.error_count(), 0u);
  const auto& finger = s.hand->links()[1].collisions;
  ASSERT_EQ(finger.size(), 2u);
  // what the YAML says is what was fitted, to the last bit of the sizes and positions
  expect_same_shape(finger[0], collision.at("finger")[0], "the tetrahedron's box");
  expect_same_shape(finger[1], collision.at("finger")[1], "the finger's own box");
  EXPECT_EQ(count_collision(*s.hand).mesh_shapes, 0u);
}

// --- the public hands ---

class PublicHandPrimitives : public ::testing::TestWithParam<int> {
 protected:
  void SetUp() override {
    DEXPHASE_REQUIRE_SHARED_HANDS();
    unsetenv("DEXPHASE_PACKAGE_PATH");
    unsetenv("ROS_PACKAGE_PATH");
    hand_ = public_hands(test::shared_hands_dir())[static_cast<std::size_t>(GetParam())];
  }
  PublicHand hand_;
};

TEST_P(PublicHandPrimitives, EveryMeshLinkGetsABoxHoldingItsHull) {
  const HandModel model = HandModel::from_urdf_file(hand_.urdf, load_options(hand_));
  const auto collision = primitive_collision(model);
  std::size_t mesh_links = 0;
  for (const control::Link& link : model.links()) {
    const bool has_mesh = std::any_of(link.collisions.begin(), link.collisions.end(),
                                      [](const Shape& s) { return s.type == Shape::Type::kMesh; });
    ASSERT_EQ(collision.count(link.name), has_mesh ? 1u : 0u) << link.name;
    if (!has_mesh) continue;
    ++mesh_links;
    const std::vector<Shape>& shapes = collision.at(link.name);
    ASSERT_EQ(shapes.size(), link.collisions.size()) << link.name;
    for (std::size_t i = 0; i < shapes.size(); ++i) {
      if (link.collisions[i].type != Shape::Type::kMesh) {
        expect_same_shape(shapes[i], link.collisions[i], link.name);
        continue;
      }
      EXPECT_EQ(shapes[i].type, Shape::Type::kBox) << link.name;
      const Fit f = fit_of(shapes[i], link.collisions[i]);
      EXPECT_LT(f.outside, 1e-15) << link.name;
      EXPECT_LT(f.slack, 1e-15) << link.name;
    }
  }
  std::printf("%s: %zu mesh links, %zu collision shapes\n", hand_.name.c_str(), mesh_links, count_collision(model).shapes);
  // Allegro's URDF has primitives only; the other three hands are meshes
  if (hand_.name == "allegro_simlab")
    EXPECT_EQ(mesh_links, 0u);
  else
    EXPECT_GE(mesh_links, 3u);
}

// the URDF alone in a folder, no package path: any mesh the loader opened would be "not found"
TEST_P(PublicHandPrimitives, TheOverriddenSceneLoadsWithoutItsMeshes) {
  const HandModel model = HandModel::from_urdf_file(hand_.urdf, load_options(hand_));
  const std::string dir = work_dir(hand_.name);
  const std::string urdf = dir + "/" + fs::path(hand_.urdf).filename().string();
  fs::copy_file(hand_.urdf, urdf);
  const std::string finger = model.fingers().at(0).name;
  const auto collision = primitive_override(hand_, model);
  const control::LoadedScene s = load_scene(dir, urdf, collision_yaml(collision), finger);
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  EXPECT_EQ(s.diagnostics.error_count(), 0u);
  EXPECT_EQ(count_collision(*s.hand).mesh_shapes, 0u);
  EXPECT_EQ(count_collision(*s.hand).shapes, count_collision(model).shapes);
  for (const auto& [link, shapes] : collision) {
    const control::Link& loaded = s.hand->links()[static_cast<std::size_t>(s.hand->link_index(link))];
    ASSERT_EQ(loaded.collisions.size(), shapes.size()) << link;
    for (std::size_t i = 0; i < shapes.size(); ++i) expect_same_shape(loaded.collisions[i], shapes[i], link);
  }
  if (count_collision(model).mesh_shapes == 0) return;  // Allegro: no mesh to leave out
  // with its published meshes the copy does not load: the scene above opened none of them
  const control::LoadedScene without = load_scene(dir, urdf, collision_yaml(hand_.collision), finger);
  ASSERT_FALSE(without.ok());
  EXPECT_NE(without.diagnostics.str().find("not found"), std::string::npos) << without.diagnostics.str();
}

INSTANTIATE_TEST_SUITE_P(PublicHands, PublicHandPrimitives, ::testing::Range(0, 4), [](const ::testing::TestParamInfo<int>& p) {
  return public_hands(test::shared_hands_dir())[static_cast<std::size_t>(p.param)].name;
});

}  // namespace
}  // namespace dexphase::bench
