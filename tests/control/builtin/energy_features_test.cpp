// The short-time energy features (force_energy, skin_accel_energy) on synthetic signals:
// the high-pass's gain below, at and above its cut-off, a step's energy tick by tick,
// how the window length scales a pulse but not a sine, the max over fingers, the skin
// accelerometer's own rate, bad params, and no allocation on the tick path.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "dexphase/control/core/data_manager.hpp"
#include "dexphase/control/builtin/energy_filter.hpp"
#include "dexphase/control/core/registry.hpp"
#include "support/alloc_counter.hpp"
#include "support/task_builder.hpp"

namespace dexphase::control {
namespace {

using testing::two_finger_hand;

// One feature built through the registry on a data manager fed synthetic frames.
struct FeatureRig {
  FeatureRig(const std::string& yaml, int skin_samples = 1) : dm(two_finger_hand(), layout(skin_samples), 1e-3) {
    frame.resize(layout(skin_samples));
    BuildContext ctx(two_finger_hand());
    ctx.control_period_s = 1e-3;
    Diagnostics d;
    auto f = Registry::builtin().make_feature(testing::plugin(yaml, "task.features.e"), ctx, d);
    EXPECT_TRUE(f) << d.str();
    index = dm.add_feature("e", FeatureKind::kSensor, std::move(f));
  }
  static SensorLayout layout(int skin_samples) {
    SensorLayout l;
    l.dof = two_finger_hand().dof();
    l.fingers = 2;
    l.skin_samples_per_tick = skin_samples;
    return l;
  }
  // tick k: tip force x-axis of finger f = force(f, t), skin sample j = skin(f, t_j)
  double tick(const std::function<double(int, double)>& force, const std::function<double(int, double)>& skin = {}) {
    const double t = k * 1e-3;
    for (int f = 0; f < 2; ++f) {
      frame.tip_force(0, f) = force ? force(f, t) : 0.0;
      const int n = static_cast<int>(frame.skin_accel.cols());
      for (int j = 0; j < n; ++j) frame.skin_accel(f, j) = skin ? skin(f, t - 1e-3 + (j + 1) * 1e-3 / n) : 0.0;
    }
    dm.update(std::chrono::milliseconds(k), frame);
    ++k;
    return dm.feature(index);
  }
  DataManager dm;
  SensorFrame frame;
  int index = -1;
  int k = 0;
};

double sine(double a, double f_hz, double t) { return a * std::sin(2 * M_PI * f_hz * t + 0.3); }

TEST(HighPass2, GainIsHalfPowerAtTheCutoffAndFallsAt40dBPerDecade) {
  EXPECT_NEAR(HighPass2::gain(20, 20, 1e-3), 1 / std::sqrt(2.0), 1e-12);
  // an octave below: (f/fc)^2 in the pre-warped frequency
  EXPECT_NEAR(HighPass2::gain(2, 20, 1e-3), 0.00998, 2e-5);
  EXPECT_NEAR(HighPass2::gain(100, 20, 1e-3), 0.99929, 1e-5);
  // the filter's steady-state amplitude (from its mean square over whole periods) matches
  // its design gain
  for (double f : {2.0, 20.0, 100.0}) {
    HighPass2 h;
    h.design(20, 1e-3);
    double ms = 0;
    for (int n = 0; n < 4000; ++n) {
      const double y = h.step(sine(1, f, n * 1e-3));
      if (n >= 3000) ms += y * y / 1000;
    }
    EXPECT_NEAR(std::sqrt(2 * ms), HighPass2::gain(f, 20, 1e-3), 0.01 * HighPass2::gain(f, 20, 1e-3)) << f << " Hz";
  }
}

TEST(ForceEnergy, SineAboveTheCutoffPassesBelowItIsRemoved) {
  // 100 Hz, 0.2 N amplitude, 20 Hz cut-off: energy A^2/2 |H|^2 = 0.019972 N^2
  FeatureRig above("{type: force_energy, window_s: 0.05, cutoff_hz: 20}");
  double e = 0;
  for (int i = 0; i < 1000; ++i) e = above.tick([](int f, double t) { return f == 0 ? sine(0.2, 100, t) : 0.0; });
  const double g = HighPass2::gain(100, 20, 1e-3);
  EXPECT_NEAR(e, 0.02 * g * g, 2e-4);
  // 2 Hz, same amplitude: 1e-4 of the power is left
  FeatureRig below("{type: force_energy, window_s: 0.05, cutoff_hz: 20}");
  for (int i = 0; i < 2000; ++i) e = below.tick([](int f, double t) { return f == 0 ? sine(0.2, 2, t) : 0.0; });
  EXPECT_LT(e, 0.02 * 1.2e-4);
  EXPECT_GT(e, 0.02 * 0.1e-4);
}

TEST(ForceEnergy, StepGivesOnePulseOfEnergyThenNothing) {
  // a constant force gives 0 from the first tick (the filter primes on it)
  FeatureRig rig("{type: force_energy, window_s: 0.005, cutoff_hz: 20}");
  for (int i = 0; i < 100; ++i) EXPECT_EQ(rig.tick([](int, double) { return 2.0; }), 0.0);
  // a 1 N step: the first filtered sample is b0 = 1 / (1 + sqrt2 K + K^2), K = tan(pi 20 ms / 1 s)
  const double K = std::tan(M_PI * 0.02);
  const double b0 = 1 / (1 + std::sqrt(2.0) * K + K * K);
  const double e0 = rig.tick([](int, double) { return 3.0; });
  EXPECT_NEAR(e0, b0 * b0 / 5, 1e-12);  // a full 5-tick window with one non-zero sample
  // the high-passed step decays (0.915, 0.753, 0.606, 0.474, 0.357 ...): the window's mean
  // square peaks when it holds the first five samples
  double peak = e0;
  int peak_tick = 0;
  for (int i = 1; i < 10; ++i) {
    const double e = rig.tick([](int, double) { return 3.0; });
    if (e > peak) {
      peak = e;
      peak_tick = i;
    }
  }
  EXPECT_NEAR(peak, 0.42476, 1e-4);
  EXPECT_EQ(peak_tick, 4);
  double late = 0;
  for (int i = 0; i < 200; ++i) late = rig.tick([](int, double) { return 3.0; });
  EXPECT_LT(late, 1e-6);
}

TEST(ForceEnergy, WindowLengthScalesAPulseButNotASine) {
  auto pulse = [](int, double t) { return std::abs(t - 0.1) < 1e-6 ? 1.0 : 0.0; };
  auto peak_of = [&](const std::string& yaml) {
    FeatureRig rig(yaml);
    double peak = 0;
    for (int i = 0; i < 300; ++i) peak = std::max(peak, rig.tick(pulse));
    return peak;
  };
  const double p5 = peak_of("{type: force_energy, window_s: 0.005, cutoff_hz: 100}");
  const double p20 = peak_of("{type: force_energy, window_s: 0.020, cutoff_hz: 100}");
  // a one-tick pulse: its energy is spread over the window
  EXPECT_NEAR(p5 / p20, 4.0, 0.4);
  // a 100 Hz sine (sin^2 repeats every 5 ms): the same mean square in 5 and 50 ms
  auto sine_energy = [&](const std::string& yaml) {
    FeatureRig rig(yaml);
    double e = 0;
    for (int i = 0; i < 500; ++i) e = rig.tick([](int, double t) { return sine(1, 100, t); });
    return e;
  };
  const double s5 = sine_energy("{type: force_energy, window_s: 0.005, cutoff_hz: 20}");
  const double s50 = sine_energy("{type: force_energy, window_s: 0.05, cutoff_hz: 20}");
  EXPECT_NEAR(s5, s50, 1e-3 * s50);
  EXPECT_NEAR(s50, 0.5 * std::pow(HighPass2::gain(100, 20, 1e-3), 2), 2e-3);
}

TEST(ForceEnergy, MaxOverFingersAndAxesChosen) {
  FeatureRig both("{type: force_energy, window_s: 0.05, cutoff_hz: 20}");
  FeatureRig left("{type: force_energy, finger: left, window_s: 0.05, cutoff_hz: 20}");
  FeatureRig tangential("{type: force_energy, fingers: [left, right], axes: yz, window_s: 0.05, cutoff_hz: 20}");
  auto f = [](int finger, double t) { return sine(finger == 0 ? 0.1 : 0.3, 100, t); };
  double eb = 0, el = 0, et = 0;
  for (int i = 0; i < 500; ++i) {
    eb = both.tick(f);
    el = left.tick(f);
    et = tangential.tick(f);
  }
  const double g2 = std::pow(HighPass2::gain(100, 20, 1e-3), 2);
  EXPECT_NEAR(eb, 0.5 * 0.09 * g2, 1e-4);  // the right finger's
  EXPECT_NEAR(el, 0.5 * 0.01 * g2, 1e-4);
  EXPECT_EQ(et, 0.0);  // the signal is on the x axis only
}

TEST(SkinAccelEnergy, RunsAtTheAccelerometersRate) {
  // 4 samples per 1 ms tick: 4 kHz; a 500 Hz vibration passes a 30 Hz cut-off, 5 Hz does not
  FeatureRig rig("{type: skin_accel_energy, window_s: 0.01, cutoff_hz: 30}", 4);
  double e = 0;
  for (int i = 0; i < 300; ++i) e = rig.tick({}, [](int f, double t) { return f == 1 ? sine(2.0, 500, t) : 0.0; });
  EXPECT_NEAR(e, 2.0 * std::pow(HighPass2::gain(500, 30, 0.25e-3), 2), 0.02);
  FeatureRig slow("{type: skin_accel_energy, window_s: 0.01, cutoff_hz: 30}", 4);
  for (int i = 0; i < 1000; ++i) e = slow.tick({}, [](int, double t) { return sine(2.0, 5, t); });
  EXPECT_LT(e, 2.0 * 1e-3);
}

TEST(EnergyFeatures, BadParamsAreErrorsWithTheirPath) {
  BuildContext ctx(two_finger_hand());
  ctx.control_period_s = 1e-3;
  for (const char* yaml : {"{type: force_energy, window_s: 0.0005}", "{type: force_energy, cutoff_hz: 600}",
                           "{type: force_energy, axes: xw}", "{type: skin_accel_energy, finger: thumb}",
                           "{type: skin_accel_energy, fingers: [left, thumb]}",
                           "{type: force_energy, finger: left, fingers: [right]}", "{type: force_energy, window: 1}"}) {
    Diagnostics d;
    EXPECT_FALSE(Registry::builtin().make_feature(testing::plugin(yaml, "task.features.e"), ctx, d)) << yaml;
    EXPECT_NE(d.str().find("task.features.e"), std::string::npos) << d.str();
  }
}

TEST(EnergyFeatures, TickPathAllocatesNothing) {
  if (!testing::AllocCounter::available()) GTEST_SKIP() << "allocation counter unavailable under ASan";
  FeatureRig force("{type: force_energy, window_s: 0.02}");
  FeatureRig skin("{type: skin_accel_energy, window_s: 0.02}", 4);
  auto f = [](int, double t) { return sine(1, 50, t); };
  force.tick(f);
  skin.tick({}, f);
  testing::CountAllocations count;
  for (int i = 0; i < 1000; ++i) {
    force.tick(f);
    skin.tick({}, f);
  }
  EXPECT_EQ(count.count(), 0u);
}

}  // namespace
}  // namespace dexphase::control
