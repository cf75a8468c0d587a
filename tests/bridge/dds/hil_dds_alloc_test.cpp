// Both real-time loops over DDS allocate nothing: a plant thread serves the grasp_cube
// Bullet world over DDS (DdsPlantServer), the controller runs the task through DdsHand and
// hil::ControllerSession in this thread. The allocation counter (per thread) is armed from
// tick 200 to tick 1200 of the controller, and on the plant from its cycle 200 until the
// controller's window closes (at most its cycle 1200): on the controller, clock wait, read, watchdogs,
// executive tick, write (dds_write of the command on this thread), timing, session log;
// on the plant, everything but the Bullet world's own step: clock wait, session polls,
// the command taken, the state published (dds_write on the plant's thread). Both sides share one
// process, so each dds_write also delivers locally into the other side's reader (and runs
// its listener) on the writing thread: counted too. Cyclone's own threads and the
// heartbeat/event sender are off the tick path and not counted.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <thread>

#include "dexphase/bridge/dds/dds_hand.hpp"
#include "dexphase/bridge/dds/dds_plant_server.hpp"
#include "dexphase/bridge/dds/stream_type.hpp"
#include "dexphase/control/spec/scene_loader.hpp"
#include "dexphase/hil/controller_session.hpp"
#include "dexphase/sim/sim_hand.hpp"
#include "dexphase/sim/world.hpp"
#include "support/alloc_counter.hpp"
#include "support/temp_root.hpp"

namespace dexphase {
namespace {

// Counts the allocations of the calling thread from its 200th cycle to its 1200th, or to
// an earlier close() (the window's length, in cycles, is `counted`).
struct CycleWindow {
  std::uint64_t cycles = 0, counted = 0, allocations = 0;
  bool open = false;
  void cycle() {
    ++cycles;
    if (cycles == 200) {
      open = true;
      testing::AllocCounter::count = 0;
      testing::AllocCounter::armed = true;
    } else if (cycles == 1200) {
      close();
    }
  }
  void close() {
    if (!open) return;
    testing::AllocCounter::armed = false;
    allocations = testing::AllocCounter::count;
    counted = cycles - 200;
    open = false;
  }
};

TEST(HilDdsAlloc, ControllerLoopAllocatesNothing) {
  ASSERT_TRUE(testing::AllocCounter::available()) << "allocation counter unavailable (sanitizer build)";
  control::LoadedScene scene = control::load_scene_file(DEXPHASE_SCENES_DIR "/grasp_cube.yaml");
  ASSERT_TRUE(scene.ok());
  bridge::dds::DdsOptions dds;
  dds.domain = 76;  // its own (tests/bridge/dds/CMakeLists.txt lists them all)
  dds.prefix = "dexphase_alloc_test";
  const double rate = scene.spec.task.control_rate_hz;

  // the plant
  sim::World world(scene.spec, *scene.hand);
  sim::SimHand sim_hand(world);
  hil::PlantOptions po;
  po.rate_hz = rate;
  po.once = true;
  po.pause_until_first_command = true;
  po.max_duration_s = 30;
  po.command_timeout = std::chrono::milliseconds(250);  // this machine is shared: no false stops
  // the plant's cycles, counted through its step (once per cycle, on its loop's thread)
  CycleWindow plant_window;
  // A loaded machine makes the plant skip deadlines (a step per cycle it ran, not per
  // period): its window closes with the controller's, long before the session's end (its
  // stop message allocates), however few cycles the plant ran by then.
  std::atomic<bool> controller_window_closed{false};
  auto step = [&] {
    if (controller_window_closed.load(std::memory_order_acquire)) plant_window.close();
    plant_window.cycle();
    // the simulated hand's own step is not the transport's loop: Bullet allocates at
    // contact onset (new manifolds); a real hand's driver stands here instead
    const bool armed = testing::AllocCounter::armed;
    testing::AllocCounter::armed = false;
    world.step(sim_hand.command());
    testing::AllocCounter::armed = armed;
  };
  bridge::dds::DdsPlantServer server(sim_hand,
                                     hil::make_hello(hil::Role::kPlant, "plant", *scene.hand, sim_hand.layout(), rate),
                                     po, dds, nullptr, step);
  std::thread plant([&] { server.run(nullptr); });

  // the controller
  const control::SensorLayout layout = sim_hand.layout();
  control::ExecutiveOptions eo;
  eo.gravity_B = world.X_WB().linear().transpose() * scene.spec.physics.gravity;
  control::Executive exec(scene.spec.task, *scene.hand, layout, control::Registry::builtin(), eo);
  bridge::dds::DdsHand hand(dds, layout);
  hand.set_task(&exec.task());
  hil::SessionLog log;
  log.set_task(&exec.task());
  const dexphase::testing::TempRoot dir("dexphase_hil_dds_alloc");  // removed when the test ends
  log.open((dir.path() / "session.jsonl").string());
  hil::ControllerOptions co;
  co.duration_s = 5;
  co.state_timeout = std::chrono::milliseconds(250);
  hil::ControllerSession session(hand, exec, hil::make_hello(hil::Role::kController, "controller", *scene.hand, layout, rate),
                                 co, &log);
  CycleWindow window;
  session.on_tick([&](std::chrono::nanoseconds, const hil::TimingStats&) {
    window.cycle();
    if (window.counted > 0) controller_window_closed.store(true, std::memory_order_release);
  });
  const hil::ControllerResult r = session.run(nullptr);
  plant.join();
  log.close(r.reason);
  EXPECT_EQ(r.end, hil::SessionEnd::kTaskEnded) << r.reason;
  EXPECT_EQ(exec.outcome_name(), "success");
  std::printf("controller: %llu ticks, window %llu; plant: %llu cycles stepped, window %llu\n",
              static_cast<unsigned long long>(r.ticks), static_cast<unsigned long long>(window.counted),
              static_cast<unsigned long long>(plant_window.cycles), static_cast<unsigned long long>(plant_window.counted));
  ASSERT_EQ(window.counted, 1000u);
  EXPECT_EQ(window.allocations, 0u) << "allocations in 1000 ticks of the controller's loop";
  ASSERT_GE(plant_window.counted, 100u) << "the plant's window holds cycles";
  EXPECT_EQ(plant_window.allocations, 0u) << "allocations in the plant's cycles during the controller's window";
  EXPECT_EQ(bridge::dds::stream_pool_misses(), 0u) << "stream samples that did not fit the pool";
  EXPECT_GT(r.timing.round_trip.n, 1000u) << "commands came back as states";
}

}  // namespace
}  // namespace dexphase
