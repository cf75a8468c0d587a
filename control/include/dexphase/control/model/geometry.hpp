// Geometry: what the controller knows of the workspace (the scene's obstacles and the
// table, in W) and the hand's link collision shapes, and per tick the signed distance and
// the nearest points between every link and every obstacle (FCL 0.7).
//
// Per `update`: the links' shapes move to X_WB * X_BL * X_LS; kinematic obstacles move
// along their waypoints (obstacle_motion.hpp); a broadphase (FCL's dynamic AABB tree over
// the obstacles' tight bounding boxes) keeps the (link shape, obstacle) pairs whose boxes
// come within `max_range_m` of each other; for those the exact distance is computed.
// Pairs farther apart than `max_range_m` read +infinity. Cost (bench/geometry_bench.cpp,
// three-finger hand, random obstacles): about 21 us per update among 20 obstacles and 78
// us among 100 at the default range of 0.10 m (5 and 14 us at 0.05 m), against 100 and
// 500 us for exact distances of every pair.
//
// Exact distances: apart, FCL's distance query with the libccd solver (GST_LIBCCD; closed
// forms for sphere/box, sphere/sphere, sphere/capsule, sphere/cylinder, capsule/capsule,
// GJK for the other pairs, good to about 1e-9 m). Touching or penetrating, the depth is
// the minimum over directions of the shapes' overlap, from their support functions
// (src/penetration.hpp; exact for box/box, converged to 1e-9 m otherwise), because FCL's
// own signed distance (libccd EPA) aborts the process on some configurations (an
// assertion in ComputeVisiblePatch, seen in tests/sim/geometry_bullet_test.cpp; fcl issues
// 541, 584) and FCL's contact depth (MPR) overshoots deep overlaps many times over.
//
// Shapes: box (full sides), sphere, cylinder and capsule (radius, length along z; a
// capsule's length is that of its cylindrical part, between the centres of its caps);
// a link's collision mesh is its convex hull (HandModel's ConvexMesh, as fcl::Convex).
// The table is an obstacle named "table" (a box whose top face is at the table height).
//
// Allocation (measured in tests/control/model/geometry_test.cpp, FCL 0.7 as packaged by Debian 12):
// after the first `update` the broadphase, the kinematic obstacles, the closed-form pairs
// and the penetration depth allocate nothing. FCL's GJK path allocates: each GJK query
// (e.g. box/box, cylinder/box) news and frees two libccd support objects
// (GJKInitializer::createGJKObject), i.e. 2 allocations per near non-closed-form pair
// per update. Pairs pruned by the broadphase cost nothing.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "dexphase/control/model/hand_model.hpp"
#include "dexphase/control/spec/scene_spec.hpp"
#include "dexphase/control/model/world_triggers.hpp"

namespace dexphase::control {

struct GeometryOptions {
  // pairs whose bounding boxes are farther apart than this get no exact query and read
  // +infinity; so do exact distances above it (m)
  double max_range_m = 0.10;
  // GJK stopping tolerance (m)
  double distance_tolerance_m = 1e-7;
};

// The controller's world model of a scene (the `model` of each obstacle and of the table,
// docs/scene-format.md "World model"): the obstacles it holds, each displaced by its
// offset (pose and waypoints), and the table when it holds it (its top and centre
// displaced). The simulation keeps the scene itself.
struct WorldModel {
  std::vector<ObstacleSpec> obstacles;
  TableSpec table;
};
WorldModel world_model(const SceneSpec& scene);

class Geometry {
 public:
  static constexpr const char* kTableName = "table";

  // The links' collision shapes of `hand`, the `obstacles` and, when `table.present`, the
  // table. Throws std::invalid_argument naming the shape when a size is not > 0, or when
  // an obstacle is called "table" while the table is present.
  Geometry(const HandModel& hand, const std::vector<ObstacleSpec>& obstacles, const TableSpec& table,
           const GeometryOptions& options = {});
  // The scene's obstacles and table as the controller's world model holds them (world_model).
  Geometry(const HandModel& hand, const SceneSpec& scene, const GeometryOptions& options = {});
  ~Geometry();
  Geometry(const Geometry&) = delete;
  Geometry& operator=(const Geometry&) = delete;

  // --- set-up (not realtime) ---
  const HandModel& hand() const { return hand_; }
  const GeometryOptions& options() const { return options_; }
  int link_count() const { return static_cast<int>(hand_.links().size()); }
  // Obstacles in scene order, then the table (when present).
  int obstacle_count() const { return static_cast<int>(obstacle_names_.size()); }
  const std::vector<std::string>& obstacle_names() const { return obstacle_names_; }
  int obstacle_index(const std::string& name) const;  // -1 when absent
  bool obstacle_kinematic(int obstacle) const;
  // whether the link has at least one collision shape (links without read +infinity)
  bool link_has_shapes(int link) const;

  // Phase-relative obstacle motion (world_triggers.hpp): the scene's anchors in bit order
  // (world_anchors). The scene constructor sets them; an obstacle with `at` holds its first
  // waypoint until its anchor's bit was noted.
  void set_anchors(const std::vector<WorldAnchor>& anchors);

  // --- realtime ---
  // The task's world marks (HandCommand::marks) of the tick at t_s: a new bit starts the
  // waypoints of the obstacles anchored on it (from t_s plus their `after_s`).
  void note_marks(std::uint64_t marks, double t_s);
  // Move the hand (X_WB: base in W; X_BL: every link in B, as from HandModel's forward
  // kinematics) and the kinematic obstacles (to time t_s), then measure every near pair.
  // Throws std::invalid_argument when X_BL does not hold link_count() poses.
  void update(const Eigen::Isometry3d& X_WB, const std::vector<Eigen::Isometry3d>& X_BL, double t_s);

  // --- results of the last update (m, in W); before the first update all read +inf ---
  // Signed distance between a link (the nearest of its shapes) and an obstacle: > 0 apart,
  // < 0 penetrating (minus the penetration depth); +inf beyond max_range_m.
  double distance(int link, int obstacle) const { return dist_[pair(link, obstacle)]; }
  // Nearest points on the link and on the obstacle (NaN when the distance is +inf). When
  // penetrating, the deepest points of each shape inside the other.
  const Eigen::Vector3d& nearest_on_link_W(int link, int obstacle) const { return p_link_W_[pair(link, obstacle)]; }
  const Eigen::Vector3d& nearest_on_obstacle_W(int link, int obstacle) const {
    return p_obstacle_W_[pair(link, obstacle)];
  }
  // Smallest signed distance of a link to any obstacle, and which one (-1: none in range).
  double link_clearance(int link) const { return link_min_[static_cast<std::size_t>(link)]; }
  int link_nearest_obstacle(int link) const { return link_argmin_[static_cast<std::size_t>(link)]; }
  // Smallest signed distance over every (link, obstacle) pair, and its pair (-1: none).
  double min_clearance() const { return min_; }
  int min_link() const { return min_link_; }
  int min_obstacle() const { return min_obstacle_; }
  // Obstacle pose in W at the last update.
  const Eigen::Isometry3d& X_WO(int obstacle) const { return X_WO_[static_cast<std::size_t>(obstacle)]; }
  // Exact (narrowphase) queries made by the last update, and pairs the broadphase kept.
  int exact_queries() const { return exact_queries_; }
  double time_s() const { return t_s_; }

 private:
  struct Fcl;  // FCL objects and the broadphase (geometry.cpp)

  std::size_t pair(int link, int obstacle) const {
    return static_cast<std::size_t>(link) * static_cast<std::size_t>(obstacle_count()) +
           static_cast<std::size_t>(obstacle);
  }

  const HandModel& hand_;
  GeometryOptions options_;
  std::vector<std::string> obstacle_names_;
  std::vector<ObstacleSpec> obstacles_;  // scene obstacles (kinematic ones move), then the table's box
  std::vector<Eigen::Isometry3d> X_WO_;
  std::unique_ptr<Fcl> fcl_;

  std::vector<double> dist_;
  std::vector<Eigen::Vector3d> p_link_W_, p_obstacle_W_;
  std::vector<std::size_t> touched_;  // pairs measured by the last update (reserved for all)
  std::vector<double> link_min_;
  std::vector<int> link_argmin_;
  double min_;
  int min_link_ = -1, min_obstacle_ = -1;
  int exact_queries_ = 0;
  double t_s_ = 0.0;
  // per obstacle: the index of its `at` anchor (-1: its waypoints count from t = 0), and
  // per anchor the tick it was first noted on (+inf before)
  std::vector<int> obstacle_anchor_;
  std::vector<double> anchor_t_s_;
  std::uint64_t marks_ = 0;
  double waypoint_time(std::size_t obstacle, double t_s) const;
};

}  // namespace dexphase::control
