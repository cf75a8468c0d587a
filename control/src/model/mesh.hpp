// Internal to HandModel: collision meshes. A URDF <mesh> names a file (STL, OBJ or
// COLLADA, read with assimp); the file is found on the package path, read, scaled, and
// replaced by its convex hull (qhull), capped to a number of vertices.
//
// Names, tried in this order:
//   package://PKG/REST  in every folder F of the package path: F/PKG/REST, and F/REST when
//                       F's own name is PKG. The package path is the scene's
//                       hand.package_path, then DEXPHASE_PACKAGE_PATH, then
//                       ROS_PACKAGE_PATH (both colon-separated);
//   file:///ABS, /ABS   as written;
//   REL                 relative to the URDF file's folder.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "dexphase/control/model/hand_model.hpp"

namespace dexphase::control::detail {

inline constexpr std::size_t kMaxMeshFileBytes = std::size_t{64} << 20;  // 64 MiB
inline constexpr std::size_t kMaxMeshVertices = 1000000;

// The folders a package:// name is looked up in: `scene` (as given), then the
// environment's DEXPHASE_PACKAGE_PATH, then ROS_PACKAGE_PATH (colon-separated, empty
// entries dropped).
std::vector<std::string> mesh_package_path(const std::vector<std::string>& scene);

// The file `filename` (as the URDF writes it) names, or "" when none of the candidates
// exists; `tried` gets every candidate looked at, in order.
std::string resolve_mesh_file(const std::string& filename, const std::string& urdf_dir,
                              const std::vector<std::string>& package_path, std::vector<std::string>& tried);

struct MeshOptions {
  std::string urdf_dir;                   // relative names resolve against it
  std::vector<std::string> package_path;  // the whole search path (mesh_package_path)
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
  int max_hull_vertices = kDefaultMaxHullVertices;
  bool per_part = false;  // one hull per part of the file (assimp's meshes), not one for all
};

struct MeshLoad {
  std::vector<std::shared_ptr<const ConvexMesh>> hulls;  // one (or one per part); empty on error
  std::string error;  // what went wrong (the file as written, the paths tried)
  // the hull when there is exactly one, else null
  std::shared_ptr<const ConvexMesh> mesh() const { return hulls.size() == 1 ? hulls.front() : nullptr; }
};

// Find, read and hull one collision mesh.
MeshLoad load_collision_mesh(const std::string& filename, const MeshOptions& options);

// The meshes one hand model has read: a file that several links name (LEAP's three
// fingers share their four meshes) is read and hulled once for the same scale, cap and
// decomposition, and those links share its hull. A hull depends on nothing else (the URDF's
// folder and the package path are the same for every link of one model), so the shared
// hull is the one each link would have read on its own, to the bit.
class MeshCache {
 public:
  const MeshLoad& load(const std::string& filename, const MeshOptions& options);
  std::size_t files_read() const { return loaded_.size(); }

 private:
  using Key = std::tuple<std::string, std::string, std::vector<std::string>, double, double, double, int, bool>;
  std::map<Key, MeshLoad> loaded_;
};

// The convex hull of `points`, at most `max_vertices` vertices (a farthest-point subset of
// the full hull's vertices, hulled again, when it has more). Empty `error` on success.
ConvexMesh convex_hull(const std::vector<Eigen::Vector3d>& points, int max_vertices, std::string& error);

}  // namespace dexphase::control::detail
