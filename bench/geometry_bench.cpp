// Cost of one Geometry update (control/geometry.hpp: broadphase + exact distances of the
// near pairs) for the three-finger hand among 0, 20 and 100 obstacles, against a
// brute-force baseline measured in the same iterations: FCL's exact distance for every
// (link shape, obstacle) pair, no broadphase.
//
// Obstacles: seeded random boxes, cylinders and spheres (10-40 mm) in a 0.4 m cube around
// the hand, none overlapping the hand's sweep; the hand's joints move each iteration.
// The benchmark's own time is that of the whole iteration (forward kinematics, the
// geometry and the baseline). Counters: geometry_us and brute_us per update, speedup =
// brute / geometry, near_pairs
// (exact queries the broadphase let through), for the default range (100 mm) and 50 mm.
//
//   build/bin/geometry_bench --benchmark_min_time=0.5
#include <benchmark/benchmark.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/distance.h>

#include <chrono>
#include <cmath>
#include <random>

#include "dexphase/control/model/geometry.hpp"

namespace dexphase::control {
namespace {

const HandModel& three_finger_hand() {
  static const HandModel hand = HandModel::from_urdf_file(DEXPHASE_SCENES_DIR "/hands/three_finger.urdf");
  return hand;
}

// the hand's base sits at the origin of W; fingers reach about 0.12 m below it
std::vector<ObstacleSpec> random_obstacles(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.2, 0.2), size(0.01, 0.04), angle(-M_PI, M_PI);
  std::vector<ObstacleSpec> out;
  while (static_cast<int>(out.size()) < n) {
    ObstacleSpec o;
    o.name = "o" + std::to_string(out.size());
    o.pose.position = Eigen::Vector3d(u(rng), u(rng), u(rng) - 0.1);
    // keep out of the fingers' reach (a ball of 0.13 m around the palm centre)
    if ((o.pose.position - Eigen::Vector3d(0, 0, -0.06)).norm() < 0.13 + 0.03) continue;
    o.pose.rpy = Eigen::Vector3d(angle(rng), angle(rng), angle(rng));
    switch (out.size() % 3) {
      case 0:
        o.shape.type = Shape::Type::kBox;
        o.shape.size_m = Eigen::Vector3d(size(rng), size(rng), size(rng));
        break;
      case 1:
        o.shape.type = Shape::Type::kCylinder;
        o.shape.size_m = Eigen::Vector3d(0.5 * size(rng), 2.0 * size(rng), 0.0);
        break;
      default:
        o.shape.type = Shape::Type::kSphere;
        o.shape.size_m = Eigen::Vector3d(0.5 * size(rng), 0.0, 0.0);
    }
    out.push_back(o);
  }
  return out;
}

std::shared_ptr<fcl::CollisionGeometryd> fcl_shape(Shape::Type t, const Eigen::Vector3d& s) {
  switch (t) {
    case Shape::Type::kBox: return std::make_shared<fcl::Boxd>(s.x(), s.y(), s.z());
    case Shape::Type::kCylinder: return std::make_shared<fcl::Cylinderd>(s.x(), s.y());
    case Shape::Type::kSphere: return std::make_shared<fcl::Sphered>(s.x());
    case Shape::Type::kCapsule:
    case Shape::Type::kMesh: break;
  }
  return std::make_shared<fcl::Sphered>(s.x());
}

// The baseline: every link shape against every obstacle, exact, no broadphase.
class BruteForce {
 public:
  BruteForce(const HandModel& hand, const std::vector<ObstacleSpec>& obstacles) : hand_(hand) {
    for (const ObstacleSpec& o : obstacles) {
      obstacles_.push_back(std::make_unique<fcl::CollisionObjectd>(fcl_shape(o.shape.type, o.shape.size_m)));
      obstacles_.back()->setTransform(o.pose.isometry());
    }
    for (std::size_t l = 0; l < hand.links().size(); ++l)
      for (const Shape& s : hand.links()[l].collisions) {
        links_.push_back({static_cast<int>(l), s.X_LS, std::make_unique<fcl::CollisionObjectd>(fcl_shape(s.type, s.size))});
      }
    request_.enable_nearest_points = true;
    request_.gjk_solver_type = fcl::GST_LIBCCD;
    request_.distance_tolerance = 1e-7;
    link_min_.assign(hand.links().size(), 0.0);
  }
  void update(const Eigen::Isometry3d& X_WB, const std::vector<Eigen::Isometry3d>& X_BL) {
    std::fill(link_min_.begin(), link_min_.end(), std::numeric_limits<double>::infinity());
    for (LinkShape& ls : links_) {
      ls.object->setTransform(X_WB * X_BL[static_cast<std::size_t>(ls.link)] * ls.X_LS);
      for (const auto& o : obstacles_) {
        result_.clear();
        fcl::distance(ls.object.get(), o.get(), request_, result_);
        double& m = link_min_[static_cast<std::size_t>(ls.link)];
        m = std::min(m, result_.min_distance);
      }
    }
  }
  double link_min(int l) const { return link_min_[static_cast<std::size_t>(l)]; }

 private:
  struct LinkShape {
    int link;
    Eigen::Isometry3d X_LS;
    std::unique_ptr<fcl::CollisionObjectd> object;
  };
  const HandModel& hand_;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> obstacles_;
  std::vector<LinkShape> links_;
  fcl::DistanceRequestd request_;
  fcl::DistanceResultd result_;
  std::vector<double> link_min_;
};

void BM_GeometryUpdate(benchmark::State& state) {
  const HandModel& hand = three_finger_hand();
  const int n = static_cast<int>(state.range(0));
  const std::vector<ObstacleSpec> obstacles = random_obstacles(n, 42);
  GeometryOptions options;
  options.max_range_m = 1e-3 * static_cast<double>(state.range(1));
  Geometry geometry(hand, obstacles, TableSpec{}, options);
  BruteForce brute(hand, obstacles);
  const Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Isometry3d> X_BL(hand.links().size());
  Eigen::VectorXd q = Eigen::VectorXd::Zero(hand.dof());

  using clock = std::chrono::steady_clock;
  double geometry_s = 0.0, brute_s = 0.0, near = 0.0, mismatch = 0.0;
  std::int64_t i = 0;
  for (auto _ : state) {
    for (int d = 0; d < hand.dof(); ++d) q[d] = 0.6 * std::sin(0.01 * static_cast<double>(i) + d);
    ++i;
    hand.forward_kinematics(q, X_BL);
    const auto t0 = clock::now();
    geometry.update(X_WB, X_BL, 0.0);
    const auto t1 = clock::now();
    brute.update(X_WB, X_BL);
    const auto t2 = clock::now();
    const double g = std::chrono::duration<double>(t1 - t0).count();
    geometry_s += g;
    brute_s += std::chrono::duration<double>(t2 - t1).count();
    near += geometry.exact_queries();
    // the two agree wherever the geometry measured (within its range)
    for (int l = 0; l < geometry.link_count(); ++l)
      if (std::isfinite(geometry.link_clearance(l)) && std::abs(geometry.link_clearance(l) - brute.link_min(l)) > 1e-6)
        mismatch += 1.0;
  }
  const double iters = static_cast<double>(state.iterations());
  state.counters["geometry_us"] = 1e6 * geometry_s / iters;
  state.counters["brute_us"] = 1e6 * brute_s / iters;
  state.counters["speedup"] = geometry_s > 0.0 ? brute_s / geometry_s : 0.0;
  state.counters["near_pairs"] = near / iters;
  if (mismatch > 0.0) state.SkipWithError("the geometry and the brute force disagree");
}
// args: obstacles, max_range_m in mm (100: the default)
BENCHMARK(BM_GeometryUpdate)
    ->ArgNames({"obstacles", "range_mm"})
    ->ArgsProduct({{0, 20, 100}, {100, 50}})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace dexphase::control

BENCHMARK_MAIN();
