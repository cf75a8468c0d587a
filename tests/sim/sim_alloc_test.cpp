// The simulated closed loop allocates nothing once running: the World's substeps (joint
// controllers, contact processing, sensor models), the sensor sample, SimHand's read and
// write (with and without a command delay) and the executive's tick. Bullet grows its
// pools when a contact first appears, so the count starts once the grasp has closed.
#include <gtest/gtest.h>

#include <string>

#include "dexphase/sim/simulation.hpp"
#include "support/alloc_counter.hpp"
#include "support/sim_scene.hpp"

namespace dexphase::sim {
namespace {

using testing::CountAllocations;
using testing::load_scene;

struct AllocCase {
  const char* scene;
  int command_delay_periods;  // > 0: the hand's delay ring is on the tick path too
  const char* name;
};

class SimAllocation : public ::testing::TestWithParam<AllocCase> {};

TEST_P(SimAllocation, ClosedLoopTicksDoNotAllocate) {
  if (!testing::AllocCounter::available()) GTEST_SKIP() << "no allocation counter under AddressSanitizer";
  const AllocCase& c = GetParam();
  auto scene = load_scene(c.scene, {{"physics.command_delay_periods", std::to_string(c.command_delay_periods)}});
  ASSERT_TRUE(scene.ok()) << scene.diagnostics.str();
  Simulation sim(scene);
  ASSERT_EQ(sim.hand().command_delay_periods(), c.command_delay_periods);
  for (int i = 0; i < 1200; ++i) sim.step();
  ASSERT_FALSE(sim.finished());
  std::uint64_t bare = 0, closed = 0;
  {
    CountAllocations count;
    for (int i = 0; i < 4 * 500; ++i) sim.world().bare_substep();
    bare = count.count();
  }
  {
    CountAllocations count;
    for (int i = 0; i < 500; ++i) sim.step();
    closed = count.count();
  }
  {
    // the counter counts in this binary
    CountAllocations count;
    std::string s(1000, 'x');
    EXPECT_EQ(s.size(), 1000u);
    EXPECT_GE(count.count(), 1u);
  }
  EXPECT_EQ(bare, 0u) << "Bullet itself allocated";
  EXPECT_EQ(closed, 0u);
}

INSTANTIATE_TEST_SUITE_P(Scenes, SimAllocation,
                         ::testing::Values(AllocCase{"grasp_cube.yaml", 0, "grasp_cube"},
                                           AllocCase{"obstacles.yaml", 0, "obstacles"},
                                           AllocCase{"grasp_cube.yaml", 2, "grasp_cube_delayed"}),
                         [](const ::testing::TestParamInfo<AllocCase>& p) { return std::string(p.param.name); });

}  // namespace
}  // namespace dexphase::sim
