// Collision meshes (control/src/model/mesh.hpp): reading STL, OBJ and COLLADA, finding
// files (package://, file://, absolute, relative; the package path's order), scale, the
// convex hull and its cap, the hull's mass properties against closed forms, the errors,
// HandModel's mesh links and hand.collision overrides, and the public hands' meshes.
#include "model/mesh.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "dexphase/control/model/geometry.hpp"
#include "dexphase/control/model/hand_model.hpp"
#include "dexphase/control/spec/diagnostics.hpp"
#include "dexphase/control/spec/scene_spec.hpp"
#include "support/shared_hands.hpp"

namespace dexphase::control {
namespace {

namespace fs = std::filesystem;
using detail::load_collision_mesh;
using detail::MeshOptions;

const std::string kData = std::string(DEXPHASE_SOURCE_DIR) + "/tests/data/meshes";

// the package path from the environment is part of every lookup: each test sets it
class MeshTest : public ::testing::Test {
 protected:
  void SetUp() override {
    unsetenv("DEXPHASE_PACKAGE_PATH");
    unsetenv("ROS_PACKAGE_PATH");
    dir_ = fs::temp_directory_path() / ("dexphase_mesh_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    unsetenv("DEXPHASE_PACKAGE_PATH");
    unsetenv("ROS_PACKAGE_PATH");
    fs::remove_all(dir_);
  }
  // a copy of tests/data/meshes/`name` at dir_/`rel`
  std::string put(const std::string& name, const std::string& rel) {
    const fs::path to = dir_ / rel;
    fs::create_directories(to.parent_path());
    fs::copy_file(fs::path(kData) / name, to, fs::copy_options::overwrite_existing);
    return to.string();
  }
  fs::path dir_;
};

MeshOptions options(const std::string& urdf_dir = kData, std::vector<std::string> scene_path = {}) {
  MeshOptions o;
  o.urdf_dir = urdf_dir;
  o.package_path = detail::mesh_package_path(scene_path);
  return o;
}

Eigen::Vector3d lo(const ConvexMesh& m) {
  Eigen::Vector3d v = Eigen::Vector3d::Constant(1e9);
  for (const auto& p : m.vertices) v = v.cwiseMin(p);
  return v;
}
Eigen::Vector3d hi(const ConvexMesh& m) {
  Eigen::Vector3d v = Eigen::Vector3d::Constant(-1e9);
  for (const auto& p : m.vertices) v = v.cwiseMax(p);
  return v;
}

// every triangle faces outward: all vertices on or behind its plane
void expect_outward(const ConvexMesh& m) {
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d& a = m.vertices[static_cast<std::size_t>(t[0])];
    const Eigen::Vector3d n = (m.vertices[static_cast<std::size_t>(t[1])] - a)
                                  .cross(m.vertices[static_cast<std::size_t>(t[2])] - a);
    for (const auto& v : m.vertices) EXPECT_LE(n.dot(v - a), 1e-12);
  }
}

// --- mass properties ---

TEST(ConvexMeshMass, BoxHullMatchesTheClosedForm) {
  const double a = 0.04, b = 0.02, c = 0.01;
  const Eigen::Vector3d centre(0.1, -0.2, 0.05);
  std::vector<Eigen::Vector3d> corners;
  for (double x : {-0.5, 0.5})
    for (double y : {-0.5, 0.5})
      for (double z : {-0.5, 0.5}) corners.push_back(centre + Eigen::Vector3d(x * a, y * b, z * c));
  std::string error;
  const ConvexMesh box = detail::convex_hull(corners, 64, error);
  ASSERT_EQ(error, "");
  EXPECT_EQ(box.vertices.size(), 8u);
  EXPECT_EQ(box.triangles.size(), 12u);
  expect_outward(box);
  const ConvexMesh::MassProperties mp = box.mass_properties();
  const double V = a * b * c;
  EXPECT_NEAR(mp.volume_m3, V, 1e-15);
  EXPECT_NEAR((mp.centroid - centre).norm(), 0.0, 1e-15);
  Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
  I.diagonal() << V / 12 * (b * b + c * c), V / 12 * (a * a + c * c), V / 12 * (a * a + b * b);
  EXPECT_LT((mp.inertia - I).norm(), 1e-9 * I.norm()) << mp.inertia;
}

// a sphere of radius r sampled on latitude/longitude rings
std::vector<Eigen::Vector3d> sphere_points(double r, int rings, int sectors) {
  std::vector<Eigen::Vector3d> out{{0, 0, r}, {0, 0, -r}};
  for (int i = 1; i < rings; ++i) {
    const double th = std::numbers::pi * i / rings;
    for (int j = 0; j < sectors; ++j) {
      const double ph = 2 * std::numbers::pi * j / sectors;
      out.emplace_back(r * std::sin(th) * std::cos(ph), r * std::sin(th) * std::sin(ph), r * std::cos(th));
    }
  }
  return out;
}

TEST(ConvexMeshMass, SphereTessellationApproachesTheSphere) {
  const double r = 0.05;
  std::string error;
  const ConvexMesh s = detail::convex_hull(sphere_points(r, 40, 80), 100000, error);
  ASSERT_EQ(error, "");
  EXPECT_EQ(s.vertices.size(), 2u + 39u * 80u);
  expect_outward(s);
  const ConvexMesh::MassProperties mp = s.mass_properties();
  const double V = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  EXPECT_LT(mp.volume_m3, V);  // inscribed
  EXPECT_NEAR(mp.volume_m3 / V, 1.0, 3e-3);
  EXPECT_LT(mp.centroid.norm(), 1e-12);
  const double I = 0.4 * V * r * r;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(mp.inertia(k, k) / I, 1.0, 5e-3) << k;
  EXPECT_LT(std::abs(mp.inertia(0, 1)) + std::abs(mp.inertia(0, 2)) + std::abs(mp.inertia(1, 2)), 1e-9 * I);
}

// --- formats ---

TEST_F(MeshTest, ReadsAsciiStl) {
  const auto m = load_collision_mesh("tetra.stl", options());
  ASSERT_TRUE(m.mesh()) << m.error;
  EXPECT_EQ(m.mesh()->vertices.size(), 4u);
  EXPECT_EQ(m.mesh()->triangles.size(), 4u);
  EXPECT_EQ(m.mesh()->source_vertices, 4u);
  EXPECT_EQ(m.mesh()->file, kData + "/tetra.stl");
  expect_outward(*m.mesh());
  EXPECT_NEAR(m.mesh()->mass_properties().volume_m3, 0.03 * 0.03 * 0.03 / 6.0, 1e-12);
}

TEST_F(MeshTest, ReadsBinaryStlAndObj) {
  for (const char* name : {"cube.stl", "cube.obj"}) {
    const auto m = load_collision_mesh(name, options());
    ASSERT_TRUE(m.mesh()) << name << ": " << m.error;
    EXPECT_EQ(m.mesh()->vertices.size(), 8u) << name;
    EXPECT_EQ(m.mesh()->source_vertices, 8u) << name;
    EXPECT_NEAR(m.mesh()->mass_properties().volume_m3, 0.04 * 0.04 * 0.04, 1e-9) << name;
    EXPECT_LT((lo(*m.mesh()) + Eigen::Vector3d::Constant(0.02)).norm(), 1e-7) << name;
    EXPECT_LT((hi(*m.mesh()) - Eigen::Vector3d::Constant(0.02)).norm(), 1e-7) << name;
  }
}

TEST_F(MeshTest, ReadsColladaWithItsNodeTransform) {
  const auto m = load_collision_mesh("tetra.dae", options());
  ASSERT_TRUE(m.mesh()) << m.error;
  EXPECT_EQ(m.mesh()->vertices.size(), 4u);
  // the node's <translate> 0.01 0 0 is applied; z stays up
  EXPECT_LT((lo(*m.mesh()) - Eigen::Vector3d(0.01, 0, 0)).norm(), 1e-7);
  EXPECT_LT((hi(*m.mesh()) - Eigen::Vector3d(0.04, 0.03, 0.03)).norm(), 1e-7);
}

TEST_F(MeshTest, ScaleApplies) {
  MeshOptions o = options();
  o.scale = Eigen::Vector3d(2.0, 1.0, 0.5);
  const auto m = load_collision_mesh("cube.obj", o);
  ASSERT_TRUE(m.mesh()) << m.error;
  // (assimp reads single precision)
  EXPECT_LT((hi(*m.mesh()) - Eigen::Vector3d(0.04, 0.02, 0.01)).norm(), 1e-8);
  EXPECT_LT((lo(*m.mesh()) + Eigen::Vector3d(0.04, 0.02, 0.01)).norm(), 1e-8);
}

std::string urdf(const std::string& collision);  // a hand of one finger (below)

// two cubes 0.1 m apart in one OBJ, as two objects: one hull for both, or one each
TEST_F(MeshTest, PerPartGivesOneHullPerPart) {
  {
    std::ofstream out(dir_ / "two.obj");
    for (const double x0 : {0.0, 0.1}) {
      out << "o cube" << x0 << "\n";
      for (double x : {0.0, 0.02})
        for (double y : {0.0, 0.02})
          for (double z : {0.0, 0.02}) out << "v " << x0 + x << ' ' << y << ' ' << z << '\n';
      const int b = x0 == 0.0 ? 0 : 8;
      for (const char* f : {"1 2 4 3", "5 7 8 6", "1 5 6 2", "3 4 8 7", "1 3 7 5", "2 6 8 4"}) {
        std::istringstream in(f);
        out << 'f';
        for (int i; in >> i;) out << ' ' << b + i;
        out << '\n';
      }
    }
  }
  MeshOptions o = options(dir_.string());
  const auto whole = load_collision_mesh("two.obj", o);
  ASSERT_EQ(whole.hulls.size(), 1u) << whole.error;
  EXPECT_EQ(whole.hulls[0]->vertices.size(), 8u);  // the far corners of both
  EXPECT_NEAR(whole.hulls[0]->mass_properties().volume_m3, 0.12 * 0.02 * 0.02, 1e-9);
  o.per_part = true;
  const auto parts = load_collision_mesh("two.obj", o);
  ASSERT_EQ(parts.hulls.size(), 2u) << parts.error;
  for (const auto& h : parts.hulls) EXPECT_NEAR(h->mass_properties().volume_m3, 0.02 * 0.02 * 0.02, 1e-9);
  EXPECT_NEAR(parts.hulls[1]->mass_properties().centroid.x() - parts.hulls[0]->mass_properties().centroid.x(), 0.1,
              1e-7);
  // a hand link gets one shape per part
  HandLoadOptions ho;
  ho.mesh_per_part = true;
  const HandModel h = HandModel::from_urdf_string(urdf(R"(<geometry><mesh filename="two.obj"/></geometry>)"),
                                                  (dir_ / "hand.urdf").string(), ho);
  EXPECT_EQ(h.links()[1].collisions.size(), 2u);
}

// --- finding files ---

// three package roots, each with its own size of cube under pkg/meshes/cube.obj
TEST_F(MeshTest, PackagePathOrderIsSceneThenDexphaseThenRos) {
  const std::string scene = (dir_ / "scene").string(), dex = (dir_ / "dex").string(), ros = (dir_ / "ros").string();
  for (const auto& root : {scene, dex, ros}) put("cube.obj", fs::path(root).filename().string() + "/pkg/meshes/cube.obj");
  setenv("DEXPHASE_PACKAGE_PATH", ("/nonexistent:" + dex).c_str(), 1);
  setenv("ROS_PACKAGE_PATH", ros.c_str(), 1);
  const std::string name = "package://pkg/meshes/cube.obj";
  auto found = [&]() {
    const auto m = load_collision_mesh(name, options(kData, {scene}));
    return m.mesh() ? m.mesh()->file : "error: " + m.error;
  };
  EXPECT_EQ(found(), scene + "/pkg/meshes/cube.obj");
  fs::remove(scene + "/pkg/meshes/cube.obj");
  EXPECT_EQ(found(), dex + "/pkg/meshes/cube.obj");
  fs::remove(dex + "/pkg/meshes/cube.obj");
  EXPECT_EQ(found(), ros + "/pkg/meshes/cube.obj");
  fs::remove(ros + "/pkg/meshes/cube.obj");
  EXPECT_EQ(found(), "error: mesh file \"package://pkg/meshes/cube.obj\" not found; tried " + scene +
                         "/pkg/meshes/cube.obj, /nonexistent/pkg/meshes/cube.obj, " + dex + "/pkg/meshes/cube.obj, " +
                         ros + "/pkg/meshes/cube.obj (hand.collision can replace the link's collision geometry)");
}

TEST_F(MeshTest, PackageFolderItselfWhenItsNameIsThePackage) {
  const std::string file = put("cube.obj", "franka_description/meshes/cube.obj");
  const auto m = load_collision_mesh("package://franka_description/meshes/cube.obj",
                                     options(kData, {(dir_ / "franka_description").string()}));
  ASSERT_TRUE(m.mesh()) << m.error;
  EXPECT_EQ(m.mesh()->file, file);
}

TEST_F(MeshTest, FileUrlAbsoluteAndRelativeNames) {
  const std::string file = put("tetra.stl", "abs/tetra.stl");
  for (const std::string& name : {"file://" + file, file}) {
    const auto m = load_collision_mesh(name, options("/nonexistent"));
    ASSERT_TRUE(m.mesh()) << name << ": " << m.error;
    EXPECT_EQ(m.mesh()->file, file);
  }
  // relative: to the URDF's folder, not the working folder
  const auto rel = load_collision_mesh("abs/tetra.stl", options(dir_.string()));
  ASSERT_TRUE(rel.mesh()) << rel.error;
  EXPECT_EQ(rel.mesh()->file, file);
  const auto wrong = load_collision_mesh("abs/tetra.stl", options(kData));
  EXPECT_EQ(wrong.error, "mesh file \"abs/tetra.stl\" not found; tried " + kData +
                             "/abs/tetra.stl (hand.collision can replace the link's collision geometry)");
}

TEST_F(MeshTest, EmptyPackagePathSaysWhereToSetIt) {
  const auto m = load_collision_mesh("package://pkg/x.stl", options());
  EXPECT_EQ(m.error,
            "mesh file \"package://pkg/x.stl\" not found: the package path is empty (set hand.package_path in the "
            "scene, DEXPHASE_PACKAGE_PATH or ROS_PACKAGE_PATH), or replace the link's collision geometry with "
            "hand.collision");
}

// --- bad files ---

TEST_F(MeshTest, UnreadableFileGivesAssimpsReason) {
  const auto m = load_collision_mesh("broken.stl", options());
  EXPECT_FALSE(m.mesh());
  const std::string prefix = "cannot read mesh file \"broken.stl\" (" + kData + "/broken.stl): ";
  ASSERT_EQ(m.error.substr(0, prefix.size()), prefix) << m.error;
  EXPECT_GT(m.error.size(), prefix.size() + 5) << m.error;  // assimp's reason follows
}

TEST_F(MeshTest, FlatMeshHasNoHull) {
  std::ofstream(dir_ / "flat.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 4 3\n";
  const auto m = load_collision_mesh("flat.obj", options(dir_.string()));
  EXPECT_FALSE(m.mesh());
  EXPECT_NE(m.error.find("its points span no volume, so it has no convex hull"), std::string::npos) << m.error;
}

TEST_F(MeshTest, RefusesFilesOver64MiB) {
  const fs::path big = dir_ / "big.stl";
  std::ofstream(big) << "solid big\n";
  fs::resize_file(big, (std::uintmax_t{64} << 20) + 1);  // sparse: nothing is written
  const auto m = load_collision_mesh(big.string(), options());
  EXPECT_EQ(m.error, "mesh file \"" + big.string() + "\" (" + big.string() + ") is 67108865 bytes, more than the "
                     "limit of 64 MiB; use a coarser collision mesh");
}

TEST_F(MeshTest, RefusesMoreThanAMillionVertices) {
  // a binary STL of 333334 triangles: 1000002 vertices as assimp reads them
  const fs::path big = dir_ / "many.stl";
  {
    std::ofstream out(big, std::ios::binary);
    out << std::string(80, ' ');
    const std::uint32_t n = 333334;
    out.write(reinterpret_cast<const char*>(&n), 4);
    std::vector<char> tri(50, 0);
    for (std::uint32_t i = 0; i < n; ++i) {
      float v[12] = {0, 0, 1, 0, 0, static_cast<float>(i), 1, 0, static_cast<float>(i), 0, 1, static_cast<float>(i)};
      std::memcpy(tri.data(), v, sizeof v);
      out.write(tri.data(), 50);
    }
  }
  const auto m = load_collision_mesh(big.string(), options());
  EXPECT_EQ(m.error, "mesh file \"" + big.string() + "\" (" + big.string() +
                         ") has 1000002 vertices, more than the limit of 1000000; use a coarser collision mesh");
}

// --- the cap ---

TEST(ConvexHullCap, KeepsASpreadOutSubset) {
  const double r = 0.05;
  std::string error;
  const ConvexMesh full = detail::convex_hull(sphere_points(r, 10, 20), 1000, error);
  ASSERT_EQ(error, "");
  const ConvexMesh capped = detail::convex_hull(sphere_points(r, 10, 20), 20, error);
  ASSERT_EQ(error, "");
  EXPECT_EQ(full.vertices.size(), 2u + 9u * 20u);
  EXPECT_FALSE(full.capped());
  EXPECT_EQ(capped.vertices.size(), 20u);
  EXPECT_EQ(capped.hull_vertices, full.vertices.size());
  EXPECT_TRUE(capped.capped());
  expect_outward(capped);
  // spread out: the subset still spans most of the sphere
  EXPECT_GT(capped.mass_properties().volume_m3, 0.5 * full.mass_properties().volume_m3);
}

// --- HandModel ---

// a palm and one finger; the finger's collision is `collision` (inside <collision>)
std::string urdf(const std::string& collision) {
  return R"(<?xml version="1.0"?>
<robot name="meshy">
  <link name="palm"/>
  <link name="finger">
    <inertial><mass value="0.05"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision>
      <origin xyz="0 0 0.02"/>
      )" + collision + R"(
    </collision>
  </link>
  <joint name="j" type="revolute">
    <parent link="palm"/><child link="finger"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
)";
}

template <typename F>
std::string load_error(F&& f) {
  try {
    f();
  } catch (const LoadError& e) {
    return e.diagnostics().str();
  }
  return "";
}

TEST_F(MeshTest, HandLinkGetsTheHull) {
  HandLoadOptions o;
  o.package_path = {kData};
  const HandModel h = HandModel::from_urdf_string(
      urdf(R"(<geometry><mesh filename="package://meshes/cube.stl" scale="1 1 2"/></geometry>)"),
      kData + "/../hand.urdf", o);
  const Link& l = h.links()[static_cast<std::size_t>(h.link_index("finger"))];
  ASSERT_EQ(l.collisions.size(), 1u);
  const Shape& s = l.collisions[0];
  EXPECT_EQ(s.type, Shape::Type::kMesh);
  ASSERT_TRUE(s.mesh);
  EXPECT_EQ(s.mesh->vertices.size(), 8u);
  EXPECT_EQ(s.mesh->source_vertices, 8u);
  EXPECT_EQ(s.size, Eigen::Vector3d(1, 1, 2));
  EXPECT_NEAR(hi(*s.mesh).z(), 0.04, 1e-7);
  EXPECT_NEAR(s.X_LS.translation().z(), 0.02, 1e-15);
}

// LEAP's three fingers name the same four files: each file is read and hulled once per
// scale, and the links that name it share the hull (the one each would have read alone)
TEST_F(MeshTest, LinksNamingOneFileShareOneHull) {
  const std::string link = R"(
  <link name="NAME">
    <inertial><mass value="0.05"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><mesh filename="meshes/tetra.stl" SCALE/></geometry></collision>
  </link>
  <joint name="jNAME" type="revolute">
    <parent link="palm"/><child link="NAME"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>)";
  auto with = [&](const std::string& name, const std::string& scale) {
    std::string s = link;
    for (std::size_t at; (at = s.find("NAME")) != std::string::npos;) s.replace(at, 4, name);
    s.replace(s.find("SCALE"), 5, scale);
    return s;
  };
  const std::string text = R"(<?xml version="1.0"?><robot name="shared"><link name="palm"/>)" + with("a", "") +
                           with("b", "") + with("c", R"(scale="2 2 2")") + "</robot>";
  const HandModel h = HandModel::from_urdf_string(text, kData + "/../hand.urdf", HandLoadOptions{});
  const auto hull = [&](const char* name) { return h.links()[static_cast<std::size_t>(h.link_index(name))].collisions.at(0).mesh; };
  ASSERT_TRUE(hull("a") && hull("b") && hull("c"));
  EXPECT_EQ(hull("a").get(), hull("b").get());
  EXPECT_NE(hull("a").get(), hull("c").get());  // another scale is another hull
  const std::shared_ptr<const ConvexMesh> read = load_collision_mesh("meshes/tetra.stl", options(kData + "/..")).mesh();
  ASSERT_TRUE(read);
  const ConvexMesh& alone = *read;
  EXPECT_EQ(hull("a")->vertices, alone.vertices);
  EXPECT_EQ(hull("a")->triangles, alone.triangles);
  EXPECT_NEAR(hi(*hull("c")).maxCoeff(), 2.0 * hi(alone).maxCoeff(), 1e-15);

  // the cache itself: one read per file and options, errors included
  detail::MeshCache cache;
  const MeshOptions o = options(kData + "/..");
  MeshOptions capped = o;
  capped.max_hull_vertices = 4;
  EXPECT_EQ(cache.load("meshes/cube.stl", o).error, "");
  EXPECT_EQ(&cache.load("meshes/cube.stl", o), &cache.load("meshes/cube.stl", o));
  EXPECT_NE(&cache.load("meshes/cube.stl", o), &cache.load("meshes/cube.stl", capped));
  EXPECT_NE(cache.load("meshes/missing.stl", o).error, "");
  EXPECT_EQ(&cache.load("meshes/missing.stl", o), &cache.load("meshes/missing.stl", o));
  EXPECT_EQ(cache.files_read(), 3u);
}

TEST_F(MeshTest, MissingMeshErrorNamesLinkElementNameAndPaths) {
  HandLoadOptions o;
  o.package_path = {kData};
  const std::string text = urdf(R"(<geometry><mesh filename="package://nopkg/meshes/x.stl"/></geometry>)");
  EXPECT_EQ(load_error([&] { HandModel::from_urdf_string(text, "/robots/hand.urdf", o); }),
            "/robots/hand.urdf:8:17: error: hand.link.finger.collision: mesh file \"package://nopkg/meshes/x.stl\" "
            "not found; tried " + kData + "/nopkg/meshes/x.stl (hand.collision can replace the link's collision "
            "geometry)\n");
}

TEST_F(MeshTest, CapWarnsWithTheCounts) {
  // a fine sphere as OBJ
  {
    std::ofstream out(dir_ / "ball.obj");
    const auto points = sphere_points(0.01, 10, 20);
    for (const auto& p : points) out << "v " << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
    for (std::size_t k = 1; k + 2 <= points.size(); ++k) out << "f " << k << ' ' << k + 1 << ' ' << k + 2 << '\n';
  }
  Diagnostics warnings;
  HandLoadOptions o;
  o.warnings = &warnings;
  o.max_hull_vertices = 16;
  const HandModel h = HandModel::from_urdf_string(urdf(R"(<geometry><mesh filename="ball.obj"/></geometry>)"),
                                                  (dir_ / "hand.urdf").string(), o);
  const Shape& s = h.links()[1].collisions.at(0);
  EXPECT_EQ(s.mesh->vertices.size(), 16u);
  EXPECT_EQ(s.mesh->hull_vertices, 182u);
  EXPECT_EQ(s.mesh->source_vertices, 182u);
  EXPECT_EQ(warnings.str(), (dir_ / "hand.urdf").string() +
                                ":8:17: warning: hand.link.finger.collision: the convex hull of mesh \"ball.obj\" has "
                                "182 vertices (of 182 in the file), more than hand.mesh.max_hull_vertices = 16; kept "
                                "16 of them, spread out\n");
  // the default cap, 64, without a sink for warnings
  HandLoadOptions d;
  const HandModel h64 = HandModel::from_urdf_string(urdf(R"(<geometry><mesh filename="ball.obj"/></geometry>)"),
                                                    (dir_ / "hand.urdf").string(), d);
  EXPECT_EQ(h64.links()[1].collisions.at(0).mesh->vertices.size(), 64u);
}

TEST_F(MeshTest, OverrideReplacesTheLinksCollisionsWithoutOpeningThem) {
  HandLoadOptions o;
  Shape box;
  box.type = Shape::Type::kBox;
  box.size = Eigen::Vector3d(0.01, 0.02, 0.03);
  box.X_LS.translation() = Eigen::Vector3d(0, 0, 0.05);
  o.collision["finger"] = {box};
  const HandModel h = HandModel::from_urdf_string(
      urdf(R"(<geometry><mesh filename="package://nopkg/meshes/x.stl"/></geometry>)"), "/robots/hand.urdf", o);
  const auto& c = h.links()[1].collisions;
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].type, Shape::Type::kBox);
  EXPECT_EQ(c[0].size, box.size);
  EXPECT_EQ(c[0].X_LS.translation(), box.X_LS.translation());
}

TEST_F(MeshTest, OverrideOfAnUnknownLinkNamesTheNearest) {
  HandLoadOptions o;
  o.collision["fingr"] = {};
  o.collision_locs["fingr"] = SourceLoc{"scene.yaml", 4, 16};
  o.collision["zzzzzz"] = {};
  const std::string text = urdf(R"(<geometry><box size="0.01 0.01 0.01"/></geometry>)");
  EXPECT_EQ(load_error([&] { HandModel::from_urdf_string(text, "/robots/hand.urdf", o); }),
            "scene.yaml:4:16: error: hand.collision.fingr: hand 'meshy' has no link `fingr`; did you mean `finger`?\n"
            "/robots/hand.urdf: error: hand.collision.zzzzzz: hand 'meshy' has no link `zzzzzz`; its links nearest "
            "that name: palm, finger\n");
}

// control::Geometry (FCL's Convex) measures a mesh link: apart and penetrating
TEST_F(MeshTest, GeometryMeasuresTheHull) {
  const HandModel h = HandModel::from_urdf_string(
      urdf(R"(<geometry><mesh filename="tetra.stl"/></geometry>)"), kData + "/hand.urdf");
  ObstacleSpec wall;
  wall.name = "wall";
  wall.shape.type = Shape::Type::kBox;
  wall.shape.size_m = Eigen::Vector3d(0.01, 0.2, 0.2);
  std::vector<Eigen::Isometry3d> X_BL;
  h.forward_kinematics(Eigen::VectorXd::Zero(h.dof()), X_BL);
  // the tetrahedron's x reaches 0.03 (its vertex (0.03, 0, 0) at z = 0.02 in the link)
  for (const double gap : {0.01, -0.002}) {
    wall.pose.position = Eigen::Vector3d(0.03 + gap + 0.005, 0, 0.02);
    Geometry g(h, {wall}, TableSpec{});
    g.update(Eigen::Isometry3d::Identity(), X_BL, 0.0);
    EXPECT_NEAR(g.distance(1, 0), gap, 1e-6) << gap;
    EXPECT_LT((g.nearest_on_link_W(1, 0) - Eigen::Vector3d(0.03, 0, 0.02)).norm(), 1e-6) << gap;
  }
}

// --- the public hands ---

TEST_F(MeshTest, FrankaHandMeshesLoadAsHulls) {
  DEXPHASE_REQUIRE_SHARED_HANDS();
  const std::string root = dexphase::test::shared_hand("franka_hand");
  for (const char* name : {"hand.stl", "finger.stl"}) {
    const auto m = load_collision_mesh(std::string("package://franka_description/meshes/collision/") + name,
                                       options(root, {root}));
    ASSERT_TRUE(m.mesh()) << m.error;
    std::printf("franka %s: %zu source vertices, hull %zu, kept %zu\n", name, m.mesh()->source_vertices,
                m.mesh()->hull_vertices, m.mesh()->vertices.size());
    EXPECT_EQ(m.mesh()->file, root + "/franka_description/meshes/collision/" + name);
    EXPECT_GE(m.mesh()->source_vertices, m.mesh()->vertices.size());
    EXPECT_EQ(m.mesh()->vertices.size(), std::min<std::size_t>(m.mesh()->hull_vertices, 64));
    EXPECT_GE(m.mesh()->vertices.size(), 8u);
    expect_outward(*m.mesh());
    EXPECT_GT(m.mesh()->mass_properties().volume_m3, 0.0);
  }
  // the hand's hull has more than 64 vertices: the cap cuts it
  const auto hand = load_collision_mesh("package://franka_description/meshes/collision/hand.stl", options(root, {root}));
  ASSERT_TRUE(hand.mesh());
  EXPECT_GT(hand.mesh()->hull_vertices, 64u);
  EXPECT_TRUE(hand.mesh()->capped());
}

TEST_F(MeshTest, RobotiqPackageMeshesResolve) {
  DEXPHASE_REQUIRE_SHARED_HANDS();
  const std::string root = dexphase::test::shared_hand("robotiq_2f_85");
  std::ifstream in(root + "/robotiq_arg85_description.URDF");
  std::ostringstream os;
  os << in.rdbuf();
  const std::string text = os.str();
  int n = 0;
  for (std::size_t at = text.find("package://"); at != std::string::npos; at = text.find("package://", at + 1)) {
    const std::string name = text.substr(at, text.find('"', at) - at);
    const auto m = load_collision_mesh(name, options(root, {root}));
    ASSERT_EQ(m.hulls.size(), 1u) << name << ": " << m.error;
    EXPECT_LE(m.hulls[0]->vertices.size(), 64u);
    ++n;
  }
  EXPECT_GE(n, 10);
}

TEST_F(MeshTest, LeapHandNamesItsMissingPalmMesh) {
  DEXPHASE_REQUIRE_SHARED_HANDS();
  const std::string file = dexphase::test::shared_hand("leap_hand/robot.urdf");
  Diagnostics warnings;
  HandLoadOptions o;
  o.warnings = &warnings;
  std::vector<std::string> mesh_errors;
  try {
    HandModel::from_urdf_file(file, o);
  } catch (const LoadError& e) {
    for (const Diagnostic& d : e.diagnostics().items())
      if (d.message.find("mesh") != std::string::npos) mesh_errors.push_back(d.str());
  }
  ASSERT_EQ(mesh_errors.size(), 1u);
  EXPECT_NE(mesh_errors[0].find("hand.link.palm_lower.collision: mesh file \"palm_lower.stl\" not found; tried " +
                                dexphase::test::shared_hand("leap_hand/palm_lower.stl")),
            std::string::npos)
      << mesh_errors[0];
  EXPECT_EQ(mesh_errors[0].rfind(file + ":", 0), 0u) << mesh_errors[0];

  // with the palm replaced no diagnostic mentions a mesh (the hand may still fail on others)
  Shape palm;
  palm.type = Shape::Type::kBox;
  palm.size = Eigen::Vector3d(0.1, 0.1, 0.03);
  o.collision["palm_lower"] = {palm};
  std::string all;
  try {
    const HandModel h = HandModel::from_urdf_file(file, o);
    std::set<const ConvexMesh*> hulls;
    std::size_t meshes = 0;
    for (const Link& l : h.links())
      for (const Shape& s : l.collisions)
        if (s.type == Shape::Type::kMesh) {
          EXPECT_LE(s.mesh->vertices.size(), 64u) << l.name;
          hulls.insert(s.mesh.get());
          ++meshes;
        }
    // the three fingers share their four files: 16 mesh links, 7 hulls, each read once
    EXPECT_EQ(meshes, 16u);
    EXPECT_EQ(hulls.size(), 7u);
  } catch (const LoadError& e) {
    all = e.diagnostics().str();
  }
  EXPECT_EQ(all.find("mesh"), std::string::npos) << all;
  EXPECT_EQ(warnings.str().find("palm_lower.stl"), std::string::npos);
}

}  // namespace
}  // namespace dexphase::control
