// Collision meshes: finding the file, reading it (assimp), its convex hull (qhull) and
// the hull's mass properties.
#include "model/mesh.hpp"

#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <sstream>

namespace dexphase::control {

ConvexMesh::MassProperties ConvexMesh::mass_properties() const {
  // tetrahedra from a point inside (the mean vertex, for precision) to every outward
  // triangle; each contributes its signed volume and second moment
  //   int x x^T dV = det/120 (a a^T + b b^T + c c^T + (a+b+c)(a+b+c)^T)
  MassProperties out;
  if (vertices.empty() || triangles.empty()) return out;
  Eigen::Vector3d ref = Eigen::Vector3d::Zero();
  for (const auto& v : vertices) ref += v;
  ref /= static_cast<double>(vertices.size());
  double volume = 0.0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();  // int x dV about ref
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();  // int x x^T dV about ref
  for (const auto& t : triangles) {
    const Eigen::Vector3d a = vertices[static_cast<std::size_t>(t[0])] - ref;
    const Eigen::Vector3d b = vertices[static_cast<std::size_t>(t[1])] - ref;
    const Eigen::Vector3d c = vertices[static_cast<std::size_t>(t[2])] - ref;
    const double det = a.dot(b.cross(c));
    const Eigen::Vector3d s = a + b + c;
    volume += det / 6.0;
    first += det / 24.0 * s;
    second += det / 120.0 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
  }
  if (!(volume > 0.0)) return out;
  const Eigen::Vector3d com = first / volume;  // about ref
  const Eigen::Matrix3d central = second - volume * com * com.transpose();
  out.volume_m3 = volume;
  out.centroid = ref + com;
  out.inertia = central.trace() * Eigen::Matrix3d::Identity() - central;
  return out;
}

namespace detail {
namespace fs = std::filesystem;

namespace {

std::vector<std::string> split_path(const char* value) {
  std::vector<std::string> out;
  if (value == nullptr) return out;
  std::string s(value);
  std::size_t start = 0;
  while (start <= s.size()) {
    const std::size_t end = std::min(s.find(':', start), s.size());
    if (end > start) out.push_back(s.substr(start, end - start));
    start = end + 1;
  }
  return out;
}

bool is_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

std::string starts_after(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0 ? s.substr(prefix.size()) : std::string();
}

// qhull on `points`: the hull's vertices (indices into points) and outward triangles over
// those indices
bool qhull(const std::vector<Eigen::Vector3d>& points, std::vector<int>& hull_points,
           std::vector<std::array<int, 3>>& triangles, std::string& error) {
  hull_points.clear();
  triangles.clear();
  std::vector<coordT> coords;
  coords.reserve(3 * points.size());
  for (const auto& p : points) coords.insert(coords.end(), {p.x(), p.y(), p.z()});
  char* err_text = nullptr;
  std::size_t err_size = 0;
  FILE* err = open_memstream(&err_text, &err_size);
  qhT qh_qh;
  qhT* qh = &qh_qh;
  qh_zero(qh, err);
  char command[] = "qhull Qt";
  const int exitcode = qh_new_qhull(qh, 3, static_cast<int>(points.size()), coords.data(), False, command,
                                    nullptr, err);
  if (exitcode == 0) {
    std::map<int, int> index;  // point id -> place in hull_points
    facetT* facet = nullptr;
    vertexT* vertex = nullptr;
    vertexT** vertexp = nullptr;
    FORALLfacets {
      if (qh_setsize(qh, facet->vertices) != 3) continue;
      std::array<int, 3> t{};
      int k = 0;
      FOREACHvertex_(facet->vertices) t[static_cast<std::size_t>(k++)] = qh_pointid(qh, vertex->point);
      const Eigen::Vector3d& a = points[static_cast<std::size_t>(t[0])];
      const Eigen::Vector3d n = (points[static_cast<std::size_t>(t[1])] - a).cross(points[static_cast<std::size_t>(t[2])] - a);
      if (n.dot(Eigen::Vector3d(facet->normal[0], facet->normal[1], facet->normal[2])) < 0.0) std::swap(t[1], t[2]);
      for (int& i : t) {
        const auto [it, added] = index.emplace(i, static_cast<int>(hull_points.size()));
        if (added) hull_points.push_back(i);
        i = it->second;
      }
      triangles.push_back(t);
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0, totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
  std::fclose(err);
  std::string said = err_text ? std::string(err_text, err_size) : std::string();
  std::free(err_text);
  if (exitcode == 0 && triangles.size() >= 4) return true;
  // qhull's first line says why (e.g. "QH6154 Qhull precision error: initial simplex is flat")
  std::string first = said.substr(0, said.find('\n'));
  while (!first.empty() && (first.back() == ' ' || first.back() == '\r')) first.pop_back();
  error = "its points span no volume, so it has no convex hull" +
          (first.empty() ? std::string() : " (qhull: " + first + ")");
  return false;
}

// `n` of `points` spread out: the farthest from their centroid first, then each time the
// one farthest from those already kept
std::vector<Eigen::Vector3d> farthest_subset(const std::vector<Eigen::Vector3d>& points, std::size_t n) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : points) c += p;
  c /= static_cast<double>(points.size());
  std::vector<double> d(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) d[i] = (points[i] - c).squaredNorm();
  std::vector<Eigen::Vector3d> out;
  while (out.size() < n) {
    const auto k = static_cast<std::size_t>(std::max_element(d.begin(), d.end()) - d.begin());
    out.push_back(points[k]);
    for (std::size_t i = 0; i < points.size(); ++i) d[i] = std::min(d[i], (points[i] - points[k]).squaredNorm());
    d[k] = -1.0;
  }
  return out;
}

// the points of every mesh of the scene, in the scene's root frame: one list per placed
// mesh (a part), or all in one
void collect(const aiScene& scene, const aiNode& node, const aiMatrix4x4& parent, bool per_part,
             std::vector<std::vector<Eigen::Vector3d>>& out) {
  const aiMatrix4x4 X = parent * node.mTransformation;
  for (unsigned m = 0; m < node.mNumMeshes; ++m) {
    const aiMesh& mesh = *scene.mMeshes[node.mMeshes[m]];
    if (per_part || out.empty()) out.emplace_back();
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D p = X * mesh.mVertices[v];
      out.back().emplace_back(p.x, p.y, p.z);
    }
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) collect(scene, *node.mChildren[c], X, per_part, out);
}

std::size_t count_points(const aiScene& scene, const aiNode& node) {
  std::size_t n = 0;
  for (unsigned m = 0; m < node.mNumMeshes; ++m) n += scene.mMeshes[node.mMeshes[m]]->mNumVertices;
  for (unsigned c = 0; c < node.mNumChildren; ++c) n += count_points(scene, *node.mChildren[c]);
  return n;
}

}  // namespace

std::vector<std::string> mesh_package_path(const std::vector<std::string>& scene) {
  std::vector<std::string> out = scene;
  for (const char* var : {"DEXPHASE_PACKAGE_PATH", "ROS_PACKAGE_PATH"}) {
    const std::vector<std::string> more = split_path(std::getenv(var));
    out.insert(out.end(), more.begin(), more.end());
  }
  return out;
}

std::string resolve_mesh_file(const std::string& filename, const std::string& urdf_dir,
                              const std::vector<std::string>& package_path, std::vector<std::string>& tried) {
  tried.clear();
  auto attempt = [&](const fs::path& p) {
    tried.push_back(p.lexically_normal().string());
    return is_file(p);
  };
  const std::string package = starts_after(filename, "package://");
  if (!package.empty()) {
    const std::size_t slash = package.find('/');
    const std::string pkg = package.substr(0, slash);
    const std::string rest = slash == std::string::npos ? std::string() : package.substr(slash + 1);
    for (const std::string& folder : package_path) {
      const fs::path f(folder);
      if (attempt(f / pkg / rest)) return tried.back();
      const fs::path name = f.filename().empty() ? f.parent_path().filename() : f.filename();
      if (name == pkg && attempt(f / rest)) return tried.back();
    }
    return "";
  }
  const std::string file_url = starts_after(filename, "file://");
  const fs::path p(file_url.empty() ? filename : file_url);
  if (attempt(p.is_absolute() ? p : fs::path(urdf_dir.empty() ? "." : urdf_dir) / p)) return tried.back();
  return "";
}

ConvexMesh convex_hull(const std::vector<Eigen::Vector3d>& points, int max_vertices, std::string& error) {
  ConvexMesh out;
  error.clear();
  if (points.size() < 4) {
    error = "it has " + std::to_string(points.size()) + " vertices, so it has no convex hull (at least 4 are needed)";
    return out;
  }
  std::vector<int> hull_points;
  if (!qhull(points, hull_points, out.triangles, error)) return out;
  out.source_vertices = points.size();
  out.hull_vertices = hull_points.size();
  for (const int i : hull_points) out.vertices.push_back(points[static_cast<std::size_t>(i)]);
  const auto cap = static_cast<std::size_t>(std::max(max_vertices, 4));
  if (out.vertices.size() > cap) {
    const std::vector<Eigen::Vector3d> subset = farthest_subset(out.vertices, cap);
    if (!qhull(subset, hull_points, out.triangles, error)) return out;
    out.vertices.clear();
    for (const int i : hull_points) out.vertices.push_back(subset[static_cast<std::size_t>(i)]);
  }
  return out;
}

MeshLoad load_collision_mesh(const std::string& filename, const MeshOptions& options) {
  MeshLoad out;
  std::vector<std::string> tried;
  const std::string path = resolve_mesh_file(filename, options.urdf_dir, options.package_path, tried);
  if (path.empty()) {
    std::string where;
    for (const std::string& t : tried) where += (where.empty() ? "" : ", ") + t;
    if (tried.empty())
      out.error = "mesh file \"" + filename +
                  "\" not found: the package path is empty (set hand.package_path in the scene, "
                  "DEXPHASE_PACKAGE_PATH or ROS_PACKAGE_PATH), or replace the link's collision geometry with "
                  "hand.collision";
    else
      out.error = "mesh file \"" + filename + "\" not found; tried " + where +
                  " (hand.collision can replace the link's collision geometry)";
    return out;
  }
  std::error_code ec;
  const std::uintmax_t bytes = fs::file_size(path, ec);
  if (!ec && bytes > kMaxMeshFileBytes) {
    out.error = "mesh file \"" + filename + "\" (" + path + ") is " + std::to_string(bytes) +
                " bytes, more than the limit of " + std::to_string(kMaxMeshFileBytes >> 20) +
                " MiB; use a coarser collision mesh";
    return out;
  }
  Assimp::Importer importer;
  // coordinates as the file writes them: a URDF's frames are z up already
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  const aiScene* scene = importer.ReadFile(path, 0);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    const std::string why = importer.GetErrorString();
    out.error = "cannot read mesh file \"" + filename + "\" (" + path + "): " +
                (why.empty() ? std::string("assimp gave no reason") : why);
    return out;
  }
  const std::size_t n = count_points(*scene, *scene->mRootNode);
  if (n > kMaxMeshVertices) {
    out.error = "mesh file \"" + filename + "\" (" + path + ") has " + std::to_string(n) +
                " vertices, more than the limit of " + std::to_string(kMaxMeshVertices) +
                "; use a coarser collision mesh";
    return out;
  }
  std::vector<std::vector<Eigen::Vector3d>> parts;
  collect(*scene, *scene->mRootNode, aiMatrix4x4(), options.per_part, parts);
  if (parts.empty()) parts.emplace_back();
  for (std::size_t k = 0; k < parts.size(); ++k) {
    // the part's distinct vertices (STL repeats a vertex in every triangle that has it)
    std::vector<Eigen::Vector3d>& distinct = parts[k];
    for (auto& p : distinct) p = p.cwiseProduct(options.scale);
    std::sort(distinct.begin(), distinct.end(), [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
      return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
    });
    distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
    std::string why;
    ConvexMesh hull = convex_hull(distinct, options.max_hull_vertices, why);
    if (!why.empty()) {
      out.hulls.clear();
      out.error = "mesh file \"" + filename + "\" (" + path + ")" +
                  (options.per_part ? ", part " + std::to_string(k + 1) + " of " + std::to_string(parts.size()) : "") +
                  ": " + why;
      return out;
    }
    hull.file = path;
    out.hulls.push_back(std::make_shared<const ConvexMesh>(std::move(hull)));
  }
  return out;
}

const MeshLoad& MeshCache::load(const std::string& filename, const MeshOptions& options) {
  Key key{filename,          options.urdf_dir,          options.package_path,      options.scale.x(),
          options.scale.y(), options.scale.z(),         options.max_hull_vertices, options.per_part};
  const auto found = loaded_.find(key);
  if (found != loaded_.end()) return found->second;
  return loaded_.emplace(std::move(key), load_collision_mesh(filename, options)).first->second;
}

}  // namespace detail
}  // namespace dexphase::control
