// The simulated closed loop allocates nothing once running: the World's substeps (joint
// controllers, contact processing, sensor models), the sensor sample, SimHand's read and
// write and the executive's tick. Bullet grows its pools when a contact first appears, so
// the count starts once the grasp has closed.
#include <gtest/gtest.h>

#include <string>

#include "dexphase/sim/simulation.hpp"
#include "support/alloc_counter.hpp"
#include "support/sim_scene.hpp"

namespace dexphase::sim {
namespace {

using testing::CountAllocations;
using testing::load_scene;

class SimAllocation : public ::testing::TestWithParam<const char*> {};

TEST_P(SimAllocation, ClosedLoopTicksDoNotAllocate) {
  if (!testing::AllocCounter::available()) GTEST_SKIP() << "no allocation counter under AddressSanitizer";
  auto scene = load_scene(GetParam());
  Simulation sim(scene);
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

INSTANTIATE_TEST_SUITE_P(Scenes, SimAllocation, ::testing::Values("grasp_cube.yaml", "obstacles.yaml"),
                         [](const ::testing::TestParamInfo<const char*>& p) {
                           return std::string(p.param).substr(0, std::string(p.param).find('.'));
                         });

}  // namespace
}  // namespace dexphase::sim
