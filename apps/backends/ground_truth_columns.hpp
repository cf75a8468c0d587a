// The simulated world's ground truth as signals.csv columns prefixed `gt_` (docs/outputs.md),
// for `dexphase run` (the controller's own world) and `dexphase plant --truth` (the plant's).
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "dexphase/record/signal_log.hpp"
#include "dexphase/sim/world.hpp"

namespace dexphase::apps {

// Ground truth of the simulated world, in columns prefixed `gt_` (never seen by the
// controller). Values describe the world at the end of the tick's control period
// (`gt_t`), one period after the sensor readings of the same row (`t`).
class GroundTruthColumns {
 public:
  GroundTruthColumns(const sim::World& world, record::SignalLog& log) : log_(log) {
    const control::HandModel& hand = world.hand();
    const control::SceneSpec& scene = world.scene();
    t_ = log.add_column("gt_t");
    joints0_ = static_cast<int>(log.columns());
    for (const char* k : {"gt_q.", "gt_qd.", "gt_tau."})
      for (const std::string& j : hand.dof_names()) log.add_column(k + j);
    objects0_ = static_cast<int>(log.columns());
    for (const control::ObjectSpec& o : scene.objects)
      for (const char* k : {".x", ".y", ".z", ".qw", ".qx", ".qy", ".qz", ".vx", ".vy", ".vz", ".world_force"})
        log.add_column("gt_object." + o.name + k);
    tips0_ = static_cast<int>(log.columns());
    for (const control::Finger& f : hand.fingers())
      for (const char* k : {".touching", ".normal_force", ".slip_speed"}) log.add_column("gt_tip." + f.name + k);
    obstacles0_ = static_cast<int>(log.columns());
    for (std::size_t i = 0; i < scene.obstacles.size(); ++i) {
      if (scene.obstacles[i].waypoints.empty()) continue;
      kinematic_.push_back(static_cast<int>(i));
      for (const char* k : {".x", ".y", ".z"}) log.add_column("gt_obstacle." + scene.obstacles[i].name + k);
    }
    contacts_ = log.add_column("gt_contacts");
    penetration_ = log.add_column("gt_penetration.max");
  }

  void sample(const sim::GroundTruth& gt) {
    log_.set(t_, gt.t_s);
    const int n = static_cast<int>(gt.q.size());
    for (int j = 0; j < n; ++j) {
      log_.set(joints0_ + j, gt.q[j]);
      log_.set(joints0_ + n + j, gt.qd[j]);
      log_.set(joints0_ + 2 * n + j, gt.tau[j]);
    }
    int c = objects0_;
    for (const sim::ObjectState& o : gt.objects) {
      const Eigen::Quaterniond q(o.X_WO.linear());
      const double v[] = {o.X_WO.translation().x(), o.X_WO.translation().y(), o.X_WO.translation().z(),
                          q.w(), q.x(), q.y(), q.z(), o.v_W.x(), o.v_W.y(), o.v_W.z(),
                          o.world_contact_force_W.norm()};
      for (double x : v) log_.set(c++, x);
    }
    c = tips0_;
    for (const sim::TipContact& t : gt.tips) {
      log_.set(c++, t.touching ? 1.0 : 0.0);
      log_.set(c++, t.normal_force_n);
      log_.set(c++, t.slip_speed_m_per_s);
    }
    c = obstacles0_;
    for (int i : kinematic_)
      for (int a = 0; a < 3; ++a) log_.set(c++, gt.obstacles_X[static_cast<std::size_t>(i)].translation()[a]);
    log_.set(contacts_, static_cast<double>(gt.contacts.size()));
    // deepest penetration of any hand link into any obstacle or the table
    const double min_d = gt.link_obstacle_distance_m.size() > 0 ? gt.link_obstacle_distance_m.minCoeff() : 0.0;
    log_.set(penetration_, min_d < 0.0 ? -min_d : 0.0);
  }

 private:
  record::SignalLog& log_;
  int t_ = -1, joints0_ = -1, objects0_ = -1, tips0_ = -1, obstacles0_ = -1, contacts_ = -1, penetration_ = -1;
  std::vector<int> kinematic_;
};

}  // namespace dexphase::apps
