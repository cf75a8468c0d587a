#include "dexphase/control/model/geometry.hpp"

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/convex.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <limits>
#include <stdexcept>

#include "dexphase/control/model/obstacle_motion.hpp"
#include "model/penetration.hpp"

namespace dexphase::control {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// a mesh's hull as FCL's Convex: the same vertices and triangles Bullet's hull is made of
std::shared_ptr<fcl::CollisionGeometryd> make_convex(const ConvexMesh& mesh) {
  auto vertices = std::make_shared<std::vector<Eigen::Vector3d>>(mesh.vertices);
  auto faces = std::make_shared<std::vector<int>>();
  faces->reserve(4 * mesh.triangles.size());
  for (const auto& t : mesh.triangles) faces->insert(faces->end(), {3, t[0], t[1], t[2]});
  return std::make_shared<fcl::Convexd>(vertices, static_cast<int>(mesh.triangles.size()), faces);
}

std::shared_ptr<fcl::CollisionGeometryd> make_shape(Shape::Type type, const Eigen::Vector3d& size,
                                                    const std::string& what, const ConvexMesh* mesh = nullptr) {
  if (type == Shape::Type::kMesh) {
    if (mesh == nullptr || mesh->vertices.size() < 4)
      throw std::invalid_argument("Geometry: " + what + ": a mesh shape needs its convex hull");
    return make_convex(*mesh);
  }
  const int n = type == Shape::Type::kBox ? 3 : (type == Shape::Type::kSphere ? 1 : 2);
  if (!(size.head(n).minCoeff() > 0.0))
    throw std::invalid_argument("Geometry: " + what + ": shape sizes must be > 0 m");
  switch (type) {
    case Shape::Type::kBox: return std::make_shared<fcl::Boxd>(size.x(), size.y(), size.z());
    case Shape::Type::kSphere: return std::make_shared<fcl::Sphered>(size.x());
    case Shape::Type::kCylinder: return std::make_shared<fcl::Cylinderd>(size.x(), size.y());
    case Shape::Type::kCapsule: return std::make_shared<fcl::Capsuled>(size.x(), size.y());
    case Shape::Type::kMesh: break;
  }
  throw std::invalid_argument("Geometry: " + what + ": unknown shape type");
}

}  // namespace

struct Geometry::Fcl {
  // one collision shape of a link, and the box its broadphase query uses (its AABB grown
  // by max_range_m)
  struct LinkShape {
    int link = -1;
    Eigen::Isometry3d X_LS = Eigen::Isometry3d::Identity();
    detail::ConvexShape shape;  // the same shape for the penetration depth
    std::unique_ptr<fcl::CollisionObjectd> object;
    std::shared_ptr<fcl::Sphered> query_geometry;
    std::unique_ptr<fcl::CollisionObjectd> query;
  };
  std::vector<LinkShape> links;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> obstacles;
  std::vector<detail::ConvexShape> obstacle_shapes;
  // the broadphase holds one proxy per obstacle: an identity-placed object whose box is the
  // obstacle's tight AABB (FCL's own AABB of a rotated shape bounds its bounding sphere)
  std::vector<std::shared_ptr<fcl::Sphered>> proxy_geometries;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> proxies;
  std::vector<Eigen::Vector3d> obstacle_lo, obstacle_hi;
  std::vector<int> obstacle_ids;  // user data of proxies[i] points at obstacle_ids[i] == i
  std::vector<fcl::CollisionObjectd*> kinematic;  // their proxies
  fcl::DynamicAABBTreeCollisionManagerd manager;
  fcl::DistanceRequestd request;  // apart: gap and nearest points
  fcl::DistanceResultd result;

  // place obstacle i's proxy box
  void place_proxy(std::size_t i) {
    detail::tight_aabb(obstacle_shapes[i], obstacle_lo[i], obstacle_hi[i]);
    proxy_geometries[i]->aabb_local.min_ = obstacle_lo[i];
    proxy_geometries[i]->aabb_local.max_ = obstacle_hi[i];
    proxies[i]->setIdentityTransform();
    proxies[i]->computeAABB();
  }

  // broadphase output of one query: obstacle indices (reserved: no allocation), kept when
  // the boxes are within the range (Euclidean gap between the two AABBs)
  std::vector<int> candidates;
  Eigen::Vector3d query_lo, query_hi;
  double range = 0.0;
  static bool collect(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data) {
    auto* self = static_cast<Fcl*>(data);
    // the tree's proxy carries the obstacle index; the query carries none
    const void* ud = a->getUserData() ? a->getUserData() : b->getUserData();
    if (!ud || self->candidates.size() >= self->candidates.capacity()) return false;
    const int o = *static_cast<const int*>(ud);
    const auto k = static_cast<std::size_t>(o);
    const Eigen::Vector3d gap = (self->obstacle_lo[k] - self->query_hi)
                                    .cwiseMax(self->query_lo - self->obstacle_hi[k])
                                    .cwiseMax(0.0);
    if (gap.squaredNorm() <= self->range * self->range) self->candidates.push_back(o);
    return false;  // keep going
  }
};

WorldModel world_model(const SceneSpec& scene) {
  WorldModel m;
  for (const ObstacleSpec& o : scene.obstacles) {
    if (!o.model.known) continue;
    ObstacleSpec x = o;
    x.pose.position += o.model.offset;
    for (WaypointSpec& w : x.waypoints) w.position += o.model.offset;
    m.obstacles.push_back(std::move(x));
  }
  m.table = scene.table;
  m.table.present = scene.table.present && scene.table.model.known;
  m.table.height += scene.table.model.offset.z();
  m.table.center += scene.table.model.offset.head<2>();
  return m;
}

Geometry::Geometry(const HandModel& hand, const SceneSpec& scene, const GeometryOptions& options)
    : Geometry(hand, world_model(scene).obstacles, world_model(scene).table, options) {
  set_anchors(world_anchors(scene));
}

void Geometry::set_anchors(const std::vector<WorldAnchor>& anchors) {
  anchor_t_s_.assign(anchors.size(), WorldTriggers::kNever);
  marks_ = 0;
  for (std::size_t i = 0; i < obstacles_.size(); ++i) {
    const TriggerSpec& at = obstacles_[i].at;
    obstacle_anchor_[i] = -1;
    if (!at.present()) continue;
    const auto it = std::find(anchors.begin(), anchors.end(), WorldAnchor{at.anchor, at.name});
    if (it == anchors.end())
      throw std::invalid_argument("Geometry::set_anchors: obstacle `" + obstacles_[i].name + "` is anchored on " +
                                  to_string(WorldAnchor{at.anchor, at.name}) + ", which is not among the anchors");
    obstacle_anchor_[i] = static_cast<int>(it - anchors.begin());
  }
}

void Geometry::note_marks(std::uint64_t marks, double t_s) {
  const std::uint64_t fresh = marks & ~marks_;
  if (fresh == 0) return;
  marks_ |= fresh;
  for (std::size_t i = 0; i < anchor_t_s_.size() && i < 64; ++i)
    if (fresh & (std::uint64_t{1} << i)) anchor_t_s_[i] = t_s;
}

double Geometry::waypoint_time(std::size_t i, double t_s) const {
  const int a = obstacle_anchor_[i];
  if (a < 0) return t_s;
  const double at = anchor_t_s_[static_cast<std::size_t>(a)];
  if (at == WorldTriggers::kNever) return -WorldTriggers::kNever;
  return t_s - (at + obstacles_[i].at.after_s);
}

Geometry::Geometry(const HandModel& hand, const std::vector<ObstacleSpec>& obstacles, const TableSpec& table,
                   const GeometryOptions& options)
    : hand_(hand), options_(options), obstacles_(obstacles), fcl_(std::make_unique<Fcl>()), min_(kInf) {
  if (!(options.max_range_m > 0.0)) throw std::invalid_argument("Geometry: max_range_m must be > 0");
  for (const ObstacleSpec& o : obstacles_) {
    if (table.present && o.name == kTableName)
      throw std::invalid_argument("Geometry: obstacle `table` clashes with the scene's table");
    obstacle_names_.push_back(o.name);
  }
  if (table.present) {
    ObstacleSpec t;
    t.name = kTableName;
    t.shape.type = Shape::Type::kBox;
    t.shape.size_m = table.size;
    const Eigen::Isometry3d X = table_pose_W(table);
    t.pose.position = X.translation();
    obstacles_.push_back(t);
    obstacle_names_.push_back(kTableName);
  }

  // obstacles, at t = 0, and their proxies in the broadphase tree
  Fcl& f = *fcl_;
  const std::size_t no = obstacles_.size();
  f.obstacle_ids.resize(no);
  f.obstacle_lo.resize(no);
  f.obstacle_hi.resize(no);
  for (std::size_t i = 0; i < no; ++i) {
    const ObstacleSpec& o = obstacles_[i];
    f.obstacle_ids[i] = static_cast<int>(i);
    auto obj = std::make_unique<fcl::CollisionObjectd>(
        make_shape(o.shape.type, o.shape.size_m, "obstacle `" + o.name + "`"));
    const Eigen::Isometry3d X = obstacle_pose_W(o, 0.0);
    X_WO_.push_back(X);
    obj->setTransform(X);
    obj->computeAABB();
    f.obstacles.push_back(std::move(obj));
    f.obstacle_shapes.push_back({o.shape.type, o.shape.size_m, X});
    f.proxy_geometries.push_back(std::make_shared<fcl::Sphered>(1.0));
    f.proxies.push_back(std::make_unique<fcl::CollisionObjectd>(f.proxy_geometries.back()));
    f.proxies.back()->setUserData(&f.obstacle_ids[i]);
    f.place_proxy(i);
    if (!o.waypoints.empty()) f.kinematic.push_back(f.proxies.back().get());
  }
  std::vector<fcl::CollisionObjectd*> raw;
  for (auto& p : f.proxies) raw.push_back(p.get());
  f.manager.registerObjects(raw);
  f.manager.setup();
  f.range = options.max_range_m;

  // every collision shape of every link
  for (std::size_t l = 0; l < hand.links().size(); ++l) {
    const Link& link = hand.links()[l];
    for (std::size_t s = 0; s < link.collisions.size(); ++s) {
      const Shape& shape = link.collisions[s];
      Fcl::LinkShape ls;
      ls.link = static_cast<int>(l);
      ls.X_LS = shape.X_LS;
      ls.shape.type = shape.type;
      ls.shape.size = shape.size;
      ls.shape.mesh = shape.mesh.get();
      ls.object = std::make_unique<fcl::CollisionObjectd>(
          make_shape(shape.type, shape.size, "link `" + link.name + "` collision " + std::to_string(s),
                     shape.mesh.get()));
      ls.query_geometry = std::make_shared<fcl::Sphered>(1.0);
      ls.query = std::make_unique<fcl::CollisionObjectd>(ls.query_geometry);
      f.links.push_back(std::move(ls));
    }
  }
  f.candidates.reserve(no);

  // gap and nearest points; unsigned (penetration: penetration.hpp)
  f.request.enable_nearest_points = true;
  f.request.enable_signed_distance = false;
  f.request.gjk_solver_type = fcl::GST_LIBCCD;
  f.request.distance_tolerance = options.distance_tolerance_m;

  const std::size_t np = hand.links().size() * no;
  dist_.assign(np, kInf);
  p_link_W_.assign(np, Eigen::Vector3d::Constant(kNaN));
  p_obstacle_W_.assign(np, Eigen::Vector3d::Constant(kNaN));
  touched_.reserve(np);
  link_min_.assign(hand.links().size(), kInf);
  link_argmin_.assign(hand.links().size(), -1);
  obstacle_anchor_.assign(obstacles_.size(), -1);
}

Geometry::~Geometry() = default;

int Geometry::obstacle_index(const std::string& name) const {
  for (std::size_t i = 0; i < obstacle_names_.size(); ++i)
    if (obstacle_names_[i] == name) return static_cast<int>(i);
  return -1;
}

bool Geometry::obstacle_kinematic(int obstacle) const {
  return !obstacles_[static_cast<std::size_t>(obstacle)].waypoints.empty();
}

bool Geometry::link_has_shapes(int link) const {
  return !hand_.links()[static_cast<std::size_t>(link)].collisions.empty();
}

void Geometry::update(const Eigen::Isometry3d& X_WB, const std::vector<Eigen::Isometry3d>& X_BL, double t_s) {
  if (X_BL.size() != hand_.links().size())
    throw std::invalid_argument("Geometry::update: X_BL holds " + std::to_string(X_BL.size()) +
                                " poses, the hand has " + std::to_string(hand_.links().size()) + " links");
  Fcl& f = *fcl_;
  t_s_ = t_s;

  // kinematic obstacles along their waypoints; the tree refits only the moved leaves
  if (!f.kinematic.empty()) {
    for (std::size_t i = 0; i < f.obstacles.size(); ++i) {
      if (obstacles_[i].waypoints.empty()) continue;
      X_WO_[i] = obstacle_pose_W(obstacles_[i], waypoint_time(i, t_s));
      f.obstacles[i]->setTransform(X_WO_[i]);
      f.obstacle_shapes[i].X_WS = X_WO_[i];
      f.place_proxy(i);
    }
    f.manager.update(f.kinematic);
  }

  // forget the last tick: only the pairs it measured hold values
  const Eigen::Vector3d nan = Eigen::Vector3d::Constant(kNaN);
  for (std::size_t k : touched_) {
    dist_[k] = kInf;
    p_link_W_[k] = nan;
    p_obstacle_W_[k] = nan;
  }
  touched_.clear();
  std::fill(link_min_.begin(), link_min_.end(), kInf);
  std::fill(link_argmin_.begin(), link_argmin_.end(), -1);
  min_ = kInf;
  min_link_ = min_obstacle_ = -1;
  exact_queries_ = 0;

  if (obstacle_count() == 0) return;
  const double range = options_.max_range_m;
  for (Fcl::LinkShape& ls : f.links) {
    // the shape in W, and its query box: the shape's AABB grown by the range
    const Eigen::Isometry3d X_WS = X_WB * X_BL[static_cast<std::size_t>(ls.link)] * ls.X_LS;
    ls.object->setTransform(X_WS);
    ls.shape.X_WS = X_WS;
    detail::tight_aabb(ls.shape, f.query_lo, f.query_hi);
    ls.query_geometry->aabb_local.min_ = f.query_lo - Eigen::Vector3d::Constant(range);
    ls.query_geometry->aabb_local.max_ = f.query_hi + Eigen::Vector3d::Constant(range);
    ls.query->setIdentityTransform();
    ls.query->computeAABB();

    // broadphase: the obstacles whose boxes overlap the query box
    f.candidates.clear();
    f.manager.collide(ls.query.get(), &f, &Fcl::collect);

    // narrowphase: exact signed distance for each candidate
    for (int o : f.candidates) {
      // apart: the unsigned distance (FCL's closed forms where it has them, libccd GJK
      // otherwise). Touching or penetrating: the depth from the support functions
      // (penetration.hpp), never libccd's signed-distance EPA, which aborts the process
      // on some configurations (an assertion in ComputeVisiblePatch; fcl issues 541, 584),
      // nor FCL's MPR contact depth, which overshoots deep overlaps many times over
      const fcl::CollisionObjectd* obstacle = f.obstacles[static_cast<std::size_t>(o)].get();
      f.result.clear();
      fcl::distance(ls.object.get(), obstacle, f.request, f.result);
      ++exact_queries_;
      double d = f.result.min_distance;
      Eigen::Vector3d p_link = f.result.nearest_points[0], p_obstacle = f.result.nearest_points[1];
      if (!(d > 0.0)) {
        const detail::Penetration pen = detail::penetration(ls.shape, f.obstacle_shapes[static_cast<std::size_t>(o)]);
        d = pen.depth_m > 0.0 ? -pen.depth_m : 0.0;  // not overlapping after all: touching
        if (pen.depth_m > 0.0) {
          p_link = pen.p_a_W;
          p_obstacle = pen.p_b_W;
        }
      }
      if (!(d <= range)) continue;
      // the pair's distance is its nearest shape's; the minima follow
      const std::size_t k = pair(ls.link, o);
      if (!(d < dist_[k])) continue;
      if (dist_[k] == kInf) touched_.push_back(k);  // capacity: every pair
      dist_[k] = d;
      p_link_W_[k] = p_link;
      p_obstacle_W_[k] = p_obstacle;
      const auto l = static_cast<std::size_t>(ls.link);
      if (d < link_min_[l]) {
        link_min_[l] = d;
        link_argmin_[l] = o;
      }
      if (d < min_) {
        min_ = d;
        min_link_ = ls.link;
        min_obstacle_ = o;
      }
    }
  }
}

}  // namespace dexphase::control
