// The simulated closed loop allocates nothing once running: the World's substeps (joint
// controllers, contact processing, sensor models), the sensor sample, SimHand's read and
// write (with and without a command delay) and the executive's tick. Bullet grows its
// pools when a contact first appears, so the count starts once the grasp has closed.
#include <gtest/gtest.h>

#include <string>
#include <vector>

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
  const std::string param = GetParam();
  const bool delayed = param.find("+delay") != std::string::npos;  // the hand's command delay ring too
  auto scene = load_scene(param.substr(0, param.find('+')),
                          delayed ? std::vector<control::Override>{{"physics.command_delay_periods", "2"}}
                                  : std::vector<control::Override>{});
  ASSERT_TRUE(scene.ok()) << scene.diagnostics.str();
  Simulation sim(scene);
  ASSERT_EQ(sim.hand().command_delay_periods(), delayed ? 2 : 0);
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

INSTANTIATE_TEST_SUITE_P(Scenes, SimAllocation, ::testing::Values("grasp_cube.yaml", "obstacles.yaml", "grasp_cube.yaml+delay"),
                         [](const ::testing::TestParamInfo<const char*>& p) {
                           const std::string s(p.param);
                           return s.substr(0, s.find('.')) + (s.find("+delay") != std::string::npos ? "_delayed" : "");
                         });

}  // namespace
}  // namespace dexphase::sim
