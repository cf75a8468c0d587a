// grasp_load's direction: given, or by default gravity's direction in B (the weight of a
// held object, whatever way the hand is mounted), or -z without gravity.
#include <gtest/gtest.h>

#include "dexphase/control/core/data_manager.hpp"
#include "dexphase/control/core/registry.hpp"
#include "support/task_builder.hpp"

namespace dexphase::control {
namespace {

using testing::two_finger_hand;

// grasp_load on a data manager whose tip forces (tip frames = B at q = 0) are given
double grasp_load(const std::string& yaml, const Eigen::Vector3d& g_B, const Eigen::Vector3d& f0, const Eigen::Vector3d& f1) {
  SensorLayout layout;
  layout.dof = two_finger_hand().dof();
  layout.fingers = 2;
  layout.skin_samples_per_tick = 1;
  DataManager dm(two_finger_hand(), layout, 1e-3, g_B);
  BuildContext ctx(two_finger_hand());
  Diagnostics d;
  auto f = Registry::builtin().make_feature(testing::plugin(yaml, "task.features.load"), ctx, d);
  EXPECT_TRUE(f) << d.str();
  const int index = dm.add_feature("load", FeatureKind::kSensor, std::move(f));
  SensorFrame frame;
  frame.resize(layout);
  frame.tip_force.col(0) = f0;
  frame.tip_force.col(1) = f1;
  dm.update(std::chrono::milliseconds(1), frame);
  return dm.feature(index);
}

TEST(GraspLoad, DefaultDirectionIsGravityInB) {
  const Eigen::Vector3d f0(1.0, 0.5, -2.0), f1(3.0, -0.5, -1.0);
  // the shipped scenes: gravity -z in B, the load is the tips' -z force
  EXPECT_EQ(grasp_load("{type: grasp_load}", Eigen::Vector3d(0, 0, -9.81), f0, f1), 3.0);
  // a hand mounted on its side: gravity along +x of B
  EXPECT_DOUBLE_EQ(grasp_load("{type: grasp_load}", Eigen::Vector3d(9.81, 0, 0), f0, f1), 4.0);
  // no gravity: -z
  EXPECT_EQ(grasp_load("{type: grasp_load}", Eigen::Vector3d::Zero(), f0, f1), 3.0);
  // a given direction wins
  EXPECT_DOUBLE_EQ(grasp_load("{type: grasp_load, direction: [0, 2, 0]}", Eigen::Vector3d(9.81, 0, 0), f0, f1), 0.0);
}

}  // namespace
}  // namespace dexphase::control
