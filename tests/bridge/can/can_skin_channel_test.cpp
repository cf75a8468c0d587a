// The classic CAN skin channel (docs/can-protocol.md) on the task it must serve: every
// sensor frame of acquire_lift_replace.yaml at 400 Hz (the classic bus's budget rate) goes
// through the classic state frames (encode_state, decode_state) and both skin signals
// through the skin_energy feature's filter (30 Hz high-pass, 5 ms window, max over the
// fingers). The energy the controller reads over the bus is the energy the hand measured:
// in the lowering, where the table detector's band starts at 0.05 (m/s^2)^2, and at the
// landing's impact.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <vector>

#include "dexphase/bridge/can/codec.hpp"
#include "dexphase/control/builtin/energy_filter.hpp"
#include "dexphase/sim/simulation.hpp"
#include "support/sim_scene.hpp"

namespace dexphase::bridge::can {
namespace {

// the skin_energy feature of scenes/acquire_lift_replace.yaml, on one signal
struct SkinEnergy {
  std::vector<control::HighPass2> hp;
  std::vector<control::WindowEnergy> window;
  SkinEnergy(int fingers, double skin_dt_s, int window_ticks) : hp(fingers), window(fingers, control::WindowEnergy(window_ticks)) {
    for (auto& h : hp) h.design(30.0, skin_dt_s);
  }
  double push(const Eigen::MatrixXd& skin) {
    double e = 0.0;
    for (Eigen::Index f = 0; f < skin.rows(); ++f) {
      double sum = 0.0;
      for (Eigen::Index k = 0; k < skin.cols(); ++k) {
        const double y = hp[static_cast<std::size_t>(f)].step(skin(f, k));
        sum += y * y;
      }
      window[static_cast<std::size_t>(f)].push(sum, static_cast<int>(skin.cols()));
      e = std::max(e, window[static_cast<std::size_t>(f)].mean());
    }
    return e;
  }
};

TEST(CanSkinChannel, ClassicBusCarriesTheLoweringAndTheImpactAsMeasured) {
  control::LoadedScene scene = testing::load_scene("acquire_lift_replace.yaml");
  ASSERT_TRUE(scene.ok());
  constexpr double kRate = 400.0;
  scene.spec.task.control_rate_hz = kRate;
  scene.spec.physics.rate_hz = 4000.0;  // 400 Hz does not divide the scene's 1 kHz physics
  sim::Simulation sim(scene);
  const control::SensorLayout layout = sim.hand().layout();
  const BusLayout bus = BusLayout::of(*scene.hand, layout, BusKind::kClassic, true);
  const int fingers = layout.fingers;
  const int window = static_cast<int>(0.005 * kRate + 0.5);
  SkinEnergy measured(fingers, 1.0 / scene.spec.sensors.skin_accel_rate_hz, window);
  SkinEnergy over_bus(fingers, 1.0 / scene.spec.sensors.skin_accel_rate_hz, window);
  control::SensorFrame decoded;
  decoded.resize(layout);
  std::vector<canfd_frame> frames(32);
  CodecCounters counters;
  // the lowering: from 0.15 s after Lower starts (the detector's context) to the landing
  const control::Phase* lower = sim.executive().task().find_phase("Lower");
  ASSERT_NE(lower, nullptr);
  double lower_since = -1.0, landed_at = -1.0, lowering[2] = {0, 0}, impact[2] = {0, 0};
  std::uint8_t seq = 0;
  sim.on_tick([&](const sim::Simulation& s) {
    const control::SensorFrame& frame = s.frame();
    for (int n = 0; n < bus.node_count(); ++n) {
      const int count = encode_state(bus, n, frame, seq, 0, NodeState::kActive, frames.data(), counters);
      StateMeta meta;
      for (int i = 0; i < count; ++i) ASSERT_NE(decode_state(bus, frames[static_cast<std::size_t>(i)], decoded, meta, counters), 0u);
    }
    ++seq;
    const double e_measured = measured.push(frame.skin_accel), e_bus = over_bus.push(decoded.skin_accel);
    const bool in_lower = lower->active();
    if (in_lower && lower_since < 0.0) lower_since = s.time_s();
    // the landing: the object's first contact with the world after Lower started, and 0.1 s after it
    if (lower_since > 0.0 && landed_at < 0.0 && s.ground_truth().objects[0].world_contact_force_W.norm() > 0.0)
      landed_at = s.time_s();
    if (in_lower && landed_at < 0.0 && s.time_s() - lower_since > 0.15) {
      lowering[0] = std::max(lowering[0], e_measured);
      lowering[1] = std::max(lowering[1], e_bus);
    }
    if (landed_at >= 0.0 && s.time_s() - landed_at < 0.1) {
      impact[0] = std::max(impact[0], e_measured);
      impact[1] = std::max(impact[1], e_bus);
    }
  });
  sim.run();
  ASSERT_EQ(sim.task_outcome(), "success");
  ASSERT_GT(lower_since, 0.0);
  ASSERT_GT(landed_at, lower_since);
  std::printf("skin energy, the lowering: %.4f measured, %.4f over classic CAN; the landing: %.3f measured, %.3f over "
              "classic CAN ((m/s^2)^2)\n", lowering[0], lowering[1], impact[0], impact[1]);
  EXPECT_EQ(counters.rejects, 0u);
  EXPECT_GT(lowering[0], 0.005) << "the lowering shakes the skin";
  EXPECT_NEAR(lowering[1], lowering[0], 0.2 * lowering[0]);
  EXPECT_LT(lowering[1], 0.05) << "below the table detector's skin band";
  EXPECT_GT(impact[0], 1.0) << "the landing";
  EXPECT_NEAR(impact[1], impact[0], 0.05 * impact[0]);
}

}  // namespace
}  // namespace dexphase::bridge::can
