// The simulated sensors against known physics: a static squeeze of a known force, the
// skin accelerometer's transient at contact onset and its texture vibration during a
// scripted slide, the stress-rate pulse, and the sensor models on their own.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include "dexphase/sim/sensors.hpp"
#include "dexphase/sim/simulation.hpp"
#include "dexphase/sim/world.hpp"
#include "support/sim_scene.hpp"

namespace dexphase::sim {
namespace {

using testing::kIdleTask;
using testing::load_scene;
using testing::load_test_scene;

// A test controller: each tick, chosen fingertips push with a force F_B (N, in the base
// frame) through tau = g(q) + J^T F, with a little joint damping, optionally plus a
// Cartesian spring-damper along z that holds the tip's starting height; the other
// fingers hold their joints with an impedance.
struct PushController {
  const World& world;
  std::vector<Eigen::Vector3d> push_B;  // per finger; zero: hold q_hold
  std::vector<double> z_spring;         // per finger: N/m along z (0: none)
  std::vector<double> z0;
  Eigen::VectorXd q_hold;
  std::vector<Eigen::Isometry3d> X_BL;
  Eigen::Matrix<double, 3, Eigen::Dynamic> J;
  Eigen::VectorXd tau_g;
  control::HandCommand cmd;

  explicit PushController(const World& w) : world(w) {
    cmd.resize(w.hand().dof());
    push_B.assign(w.hand().fingers().size(), Eigen::Vector3d::Zero());
    z_spring.assign(w.hand().fingers().size(), 0.0);
    z0.assign(w.hand().fingers().size(), 0.0);
    q_hold = w.ground_truth().q;
    w.hand().forward_kinematics(q_hold, X_BL);
    for (std::size_t f = 0; f < z0.size(); ++f) {
      const control::Finger& fg = w.hand().fingers()[f];
      z0[f] = (X_BL[static_cast<std::size_t>(fg.tip_link)] * fg.p_tip_L).z();
    }
  }

  const control::HandCommand& command() {
    const control::HandModel& hand = world.hand();
    const Eigen::VectorXd& q = world.ground_truth().q;
    hand.forward_kinematics(q, X_BL);
    hand.gravity_torques(X_BL, world.X_WB().linear().transpose() * world.scene().physics.gravity, tau_g);
    cmd.tau_ff = tau_g;
    cmd.kp.setZero();
    cmd.kd.setConstant(0.02);
    cmd.qd_des.setZero();
    cmd.q_des = q_hold;
    for (std::size_t f = 0; f < hand.fingers().size(); ++f) {
      const control::Finger& fg = hand.fingers()[f];
      if (push_B[f].isZero()) {
        for (int d : fg.dofs) cmd.kp[d] = 2.0;
        continue;
      }
      hand.point_jacobian(X_BL, fg.tip_link, fg.p_tip_L, J);
      Eigen::Vector3d F = push_B[f];
      if (z_spring[f] > 0.0) {
        const double z = (X_BL[static_cast<std::size_t>(fg.tip_link)] * fg.p_tip_L).z();
        const double vz = (J * world.ground_truth().qd).z();
        F.z() += -z_spring[f] * (z - z0[f]) - 2.0 * vz;
      }
      cmd.tau_ff += J.transpose() * F;
    }
    return cmd;
  }
};

// the sensed tip force, turned into W with Bullet's tip frame
Eigen::Vector3d sensed_force_W(const World& w, int finger) {
  const int tip = w.hand().fingers()[static_cast<std::size_t>(finger)].tip_link;
  return w.link_pose_W(tip).linear() * w.frame().tip_force.col(finger);
}

// a fixed 40 mm block between the fingertips of the two-finger hand
std::string squeeze_scene(const std::string& fingertip) {
  return R"(
hand:
  urdf: hands/two_finger.urdf
  base: {position: [0, 0, 0.3]}
  initial_q: {left_j1: 0.0, left_j2: 0.1, right_j1: 0.0, right_j2: 0.1}
)" + fingertip + R"(
obstacles:
  - name: block
    shape: {type: box, size: [0.04, 0.04, 0.04]}
    pose: {position: [0, 0, 0.176]}
sensors: {tip_force: {bandwidth_hz: 200, noise: 0}}
physics: {rate_hz: 4000}
)" + kIdleTask;
}

class StaticSqueeze : public ::testing::TestWithParam<const char*> {};

TEST_P(StaticSqueeze, KnownForceReadsBackWithinTwoPercent) {
  auto s = load_test_scene(squeeze_scene(GetParam()));
  World w(s.spec, *s.hand);
  PushController ctl(w);
  ctl.push_B[0] = Eigen::Vector3d(2.0, 0, 0);   // left pushes +x into the block
  ctl.push_B[1] = Eigen::Vector3d(-2.0, 0, 0);  // right pushes -x
  for (int i = 0; i < 1000; ++i) w.step(ctl.command());
  const Eigen::Vector3d fl = sensed_force_W(w, 0), fr = sensed_force_W(w, 1);
  std::printf("left  sensed [%.5f %.5f %.5f] N, normal %.5f N\n", fl.x(), fl.y(), fl.z(),
              w.ground_truth().tips[0].normal_force_n);
  std::printf("right sensed [%.5f %.5f %.5f] N, normal %.5f N\n", fr.x(), fr.y(), fr.z(),
              w.ground_truth().tips[1].normal_force_n);
  // the block pushes back on each tip with the commanded force (2% of 2 N = 0.04 N)
  EXPECT_LT((fl - Eigen::Vector3d(-2.0, 0, 0)).norm(), 0.04);
  EXPECT_LT((fr - Eigen::Vector3d(2.0, 0, 0)).norm(), 0.04);
  EXPECT_NEAR(w.ground_truth().tips[0].normal_force_n, 2.0, 0.04);
  EXPECT_EQ(w.ground_truth().tips[0].other.kind, BodyRef::Kind::kObstacle);
  // and the tips do not slide
  EXPECT_LT(w.ground_truth().tips[0].slip_speed_m_per_s, 1e-4);
}

INSTANTIATE_TEST_SUITE_P(RigidAndSoft, StaticSqueeze,
                         ::testing::Values("", "  fingertip: {contact: {stiffness: 3000, damping: 1}}"),
                         [](const ::testing::TestParamInfo<const char*>& p) {
                           return std::string(p.param).empty() ? std::string("rigid") : std::string("soft");
                         });

TEST(SimSensors, SkinTransientAndStressRatePulseAtContactOnset) {
  auto scene = load_scene("grasp_cube.yaml", {{"sensors.skin_accel.noise", "0.02"}});
  Simulation sim(scene);
  const int m = sim.world().layout().skin_samples_per_tick;
  std::vector<double> skin, stress, normal;
  sim.on_tick([&](const Simulation& s) {
    for (int j = 0; j < m; ++j) skin.push_back(s.world().frame().skin_accel(0, j));
    stress.push_back(s.world().frame().stress_rate[0]);
    normal.push_back(s.ground_truth().tips[0].normal_force_n);
  });
  sim.run(1.2);
  std::size_t onset = 0;
  while (onset < normal.size() && normal[onset] <= 0.0) ++onset;
  ASSERT_LT(onset, normal.size()) << "the left fingertip never touched the cube";
  double before = 0.0, peak = 0.0, stress_peak = 0.0, late = 0.0;
  for (std::size_t k = 100 * m; k < (onset - 10) * m; ++k) before = std::max(before, std::abs(skin[k]));
  std::size_t peak_at = 0;
  for (std::size_t k = onset * m; k < (onset + 20) * m; ++k)
    if (std::abs(skin[k]) > peak) {
      peak = std::abs(skin[k]);
      peak_at = k;
    }
  for (std::size_t k = onset; k < onset + 20; ++k) stress_peak = std::max(stress_peak, stress[k]);
  // width of the pulse: samples above half the peak
  std::size_t wide = 0;
  for (std::size_t k = onset * m; k < (onset + 40) * m; ++k)
    if (std::abs(skin[k]) > 0.5 * peak) ++wide;
  for (std::size_t k = (onset + 150) * m; k < (onset + 250) * m; ++k) late = std::max(late, std::abs(skin[k]));
  const double width_ms = 1e3 * static_cast<double>(wide) / (m * 1000.0);
  std::printf("onset %.3f s: skin before %.3f, peak %.3f m/s^2 at +%.2f ms, half-width %.2f ms, later %.3f; stress rate peak %.1f kPa/s\n",
              static_cast<double>(onset) * 1e-3, before, peak,
              (static_cast<double>(peak_at) / m - static_cast<double>(onset)), width_ms, late, stress_peak);
  // quiet while closing in free space (noise 0.02 and the slow commanded motion)
  EXPECT_LT(before, 0.5);
  // a pulse of several m/s^2 at onset (FIELD-NOTES: ~16 m/s^2 with this soft skin), a few ms wide
  EXPECT_GT(peak, 5.0);
  // (widths in skin samples: simulated time, m samples per 1 ms control tick)
  const auto per_tick = static_cast<std::size_t>(m);
  EXPECT_GT(wide, 1 * per_tick);
  EXPECT_LT(wide, 15 * per_tick);
  // the squeeze settles: the skin goes quiet again
  EXPECT_LT(late, 0.2 * peak);
  // the normal stress rises: a positive stress-rate pulse
  EXPECT_GT(stress_peak, 500.0);
}

// The left finger's proximal link (not its tip) swings into a fixed bar: the jolt reaches
// the fingertip's skin accelerometer through the finger's motion.
TEST(SimSensors, SkinFeelsALinkOtherThanTheTipHittingAnObstacle) {
  auto s = load_test_scene(R"(
hand:
  urdf: hands/two_finger.urdf
  base: {position: [0, 0, 0.3]}
obstacles:
  - name: bar
    shape: {type: box, size: [0.006, 0.04, 0.006]}
    pose: {position: [-0.02, 0, 0.255]}
sensors: {skin_accel: {rate_hz: 4000, noise: 0}}
physics: {rate_hz: 4000}
)" + std::string(kIdleTask));
  World w(s.spec, *s.hand);
  const control::HandModel& hand = w.hand();
  const int proximal = hand.link_index("left_proximal");
  control::HandCommand cmd;
  cmd.resize(hand.dof());
  cmd.kp.setConstant(2.0);
  cmd.kd.setConstant(0.05);
  std::vector<Eigen::Isometry3d> X_BL;
  Eigen::VectorXd tau_g;
  std::vector<double> skin;
  int hit_tick = -1, tick = 0;
  bool tip_touched = false;
  while (w.time_s() < 0.8 - 1e-9) {
    // the left finger's first joint closes at 0.5 rad/s, everything else holds still
    const double t = w.time_s();
    cmd.q_des[0] = 0.5 * t;
    cmd.qd_des[0] = 0.5;
    hand.forward_kinematics(w.ground_truth().q, X_BL);
    hand.gravity_torques(X_BL, Eigen::Vector3d(0, 0, -9.81), tau_g);
    cmd.tau_ff = tau_g;
    w.step(cmd);
    ++tick;
    for (int j = 0; j < w.layout().skin_samples_per_tick; ++j) skin.push_back(w.frame().skin_accel(0, j));
    for (const ContactPoint& c : w.ground_truth().contacts)
      if (hit_tick < 0 && c.a.kind == BodyRef::Kind::kHandLink && c.a.index == proximal &&
          c.b.kind == BodyRef::Kind::kObstacle)
        hit_tick = tick;
    tip_touched = tip_touched || w.ground_truth().tips[0].touching;
  }
  ASSERT_GT(hit_tick, 100) << "the proximal link never hit the bar";
  EXPECT_FALSE(tip_touched);
  const auto m = static_cast<std::size_t>(w.layout().skin_samples_per_tick);
  double before = 0.0, jolt = 0.0;
  for (std::size_t k = 50 * m; k < static_cast<std::size_t>(hit_tick - 5) * m; ++k) before = std::max(before, std::abs(skin[k]));
  for (std::size_t k = static_cast<std::size_t>(hit_tick - 1) * m; k < static_cast<std::size_t>(hit_tick + 20) * m; ++k)
    jolt = std::max(jolt, std::abs(skin[k]));
  std::printf("proximal hits the bar at %.3f s: skin before %.3f, jolt %.3f m/s^2\n", hit_tick * 1e-3, before, jolt);
  EXPECT_GT(jolt, 1.0);
  EXPECT_GT(jolt, 10.0 * before);
}

// DFT magnitude peak of `x` (sampled at fs) in [f_lo, f_hi]; returns {frequency, amplitude}
std::pair<double, double> spectral_peak(const std::vector<double>& x, double fs, double f_lo, double f_hi) {
  const std::size_t n = x.size();
  double mean = 0.0;
  for (double v : x) mean += v / static_cast<double>(n);
  double best_f = 0.0, best_a = 0.0;
  for (std::size_t k = 1; k < n / 2; ++k) {
    const double f = fs * static_cast<double>(k) / static_cast<double>(n);
    if (f < f_lo || f > f_hi) continue;
    std::complex<double> X = 0.0;
    for (std::size_t i = 0; i < n; ++i)
      X += (x[i] - mean) * std::polar(1.0, -2.0 * std::numbers::pi * static_cast<double>(k * i) / static_cast<double>(n));
    const double a = 2.0 * std::abs(X) / static_cast<double>(n);
    if (a > best_a) {
      best_a = a;
      best_f = f;
    }
  }
  return {best_f, best_a};
}

// The left fingertip (soft skin) presses with 1 N on a plate that slides down past it at
// 50 mm/s (a kinematic obstacle; obstacles have the default texture: 0.5 mm wavelength,
// 5 m/s^2 per m/s); a Cartesian spring holds the tip's height against the friction.
// (The slide is in the finger's plane: out of it the finger cannot give way, and an
// impulse solver then applies no friction at all between two bodies that cannot move.)
TEST(SimSensors, SlideVibratesAtSlipSpeedOverWavelength) {
  auto s = load_test_scene(R"(
hand:
  urdf: hands/two_finger.urdf
  base: {position: [0, 0, 0.3]}
  initial_q: {left_j1: 0.05, left_j2: 0.12, right_j1: -0.1, right_j2: 0.1}
  fingertip: {contact: {stiffness: 3000, damping: 1}}
obstacles:
  - name: plate
    shape: {type: box, size: [0.004, 0.06, 0.2]}
    pose: {position: [-0.0175, 0, 0.226]}
    friction: 0.5
    waypoints:
      - {t: 0, position: [-0.0175, 0, 0.226]}
      - {t: 2, position: [-0.0175, 0, 0.126]}
sensors: {skin_accel: {rate_hz: 4000, noise: 0}, tip_force: {noise: 0}}
physics: {rate_hz: 4000}
)" + std::string(kIdleTask));
  World w(s.spec, *s.hand);
  PushController ctl(w);
  ctl.push_B[0] = Eigen::Vector3d(1.0, 0, 0);
  ctl.z_spring[0] = 200.0;
  std::vector<double> skin;
  double slip_min = 1e9, slip_max = 0.0;
  Eigen::Vector3d force_sum = Eigen::Vector3d::Zero();
  int n_force = 0;
  while (w.time_s() < 1.3 - 1e-9) {
    w.step(ctl.command());
    if (w.time_s() <= 1.0 + 1e-9) continue;
    for (int j = 0; j < w.layout().skin_samples_per_tick; ++j) skin.push_back(w.frame().skin_accel(0, j));
    slip_min = std::min(slip_min, w.ground_truth().tips[0].slip_speed_m_per_s);
    slip_max = std::max(slip_max, w.ground_truth().tips[0].slip_speed_m_per_s);
    force_sum += sensed_force_W(w, 0);
    ++n_force;
  }
  const Eigen::Vector3d f = force_sum / n_force;
  const auto [freq, amp] = spectral_peak(skin, 4000.0, 10.0, 1000.0);
  std::printf("slip %.5f..%.5f m/s, vibration peak %.2f Hz amplitude %.4f m/s^2, force [%.4f %.4f %.4f] N\n",
              slip_min, slip_max, freq, amp, f.x(), f.y(), f.z());
  ASSERT_EQ(skin.size(), 1200u);
  // the tip stays nearly put: it slips at the plate's speed
  EXPECT_NEAR(slip_min, 0.05, 1e-3);
  EXPECT_NEAR(slip_max, 0.05, 1e-3);
  // 0.05 m/s over 0.5 mm: 100 Hz, within the DFT's resolution (1 / 0.3 s)
  EXPECT_NEAR(freq, 0.5 * (slip_min + slip_max) / 0.5e-3, 1.0 / 0.3);
  EXPECT_NEAR(amp, 5.0 * 0.05, 0.1 * 5.0 * 0.05);
  // the plate pushes back (-x) and drags the tip along its motion (-z) with the sliding
  // friction, 1.0 x 0.5 times the normal force
  EXPECT_LT(f.x(), -0.8);
  EXPECT_NEAR(f.z(), 0.5 * f.x(), 0.01);
  EXPECT_NEAR(f.y(), 0.0, 1e-6);
}

TEST(SimSensorModels, EncoderQuantisesAndAddsNoise) {
  Noise rng(1);
  EncoderModel e;
  e.resolution_rad = 1e-3;
  EXPECT_DOUBLE_EQ(e.measure(0.12345, rng), 0.123);
  EXPECT_DOUBLE_EQ(e.measure(-0.0016, rng), -0.002);
  e.noise_rad = 1e-3;
  double sum = 0, sum2 = 0;
  for (int i = 0; i < 20000; ++i) {
    const double v = e.measure(0.5, rng) - 0.5;
    sum += v;
    sum2 += v * v;
  }
  EXPECT_NEAR(sum / 20000, 0.0, 5e-5);
  EXPECT_NEAR(std::sqrt(sum2 / 20000), 1e-3, 3e-5);
}

TEST(SimSensorModels, TipForceLowPassHasItsBandwidth) {
  // a step through a first-order low-pass reaches 1 - 1/e after one time constant 1/(2 pi f)
  const double dt = 1.0 / 4000, fc = 10.0;
  TipForceModel m(fc, 0.0, dt);
  const int steps = static_cast<int>(std::round(1.0 / (2 * std::numbers::pi * fc) / dt));
  for (int i = 0; i < steps; ++i) m.substep(Eigen::Vector3d(1, 0, 0));
  EXPECT_NEAR(m.filtered().x(), 1.0 - std::exp(-steps * dt * 2 * std::numbers::pi * fc), 1e-12);
  EXPECT_NEAR(m.filtered().x(), 1.0 - std::exp(-1.0), 0.02);
}

TEST(SimSensorModels, StressRateOfARampIsItsSlopeOverTheArea) {
  // 10 N/s on 5e-5 m^2: 200 kPa/s once the filter has settled
  const double dt = 1.0 / 4000;
  StressRateModel m(200.0, 0.0, 5e-5, dt);
  for (int i = 1; i <= 400; ++i) m.substep(10.0 * i * dt);
  EXPECT_NEAR(m.filtered(), 200.0, 1e-6);
}

TEST(SimSensorModels, SkinSamplesSpreadOverThePeriod) {
  // 4 substeps and 8 skin samples per tick: two samples per substep, the second at its end
  control::SensorSpec spec;
  spec.skin_accel_noise = 0.0;
  Sensors sensors(spec, 1, 1, 0.25e-3, 4, 8, 1);
  std::vector<TipInput> in(1);
  in[0].slip_speed_m_per_s = 0.1;
  in[0].texture_wavelength_m = 1e-3;  // 100 Hz
  in[0].texture_amplitude_m_per_s2 = 10.0;
  control::SensorFrame frame;
  frame.resize(sensors.layout());
  for (int s = 0; s < 4; ++s) sensors.substep(s, in);
  sensors.sample(Eigen::VectorXd::Zero(1), Eigen::VectorXd::Zero(1), Eigen::VectorXd::Zero(1),
                 std::chrono::milliseconds(1), frame);
  // vibration 1.0 m/s^2 at 100 Hz, phase from 0 at t = 0: sample j at (j+1) * 0.125 ms
  for (int j = 0; j < 8; ++j)
    EXPECT_NEAR(frame.skin_accel(0, j), std::sin(2 * std::numbers::pi * 100.0 * (j + 1) * 0.125e-3), 1e-12) << j;
  EXPECT_EQ(frame.sequence, 1u);
  EXPECT_EQ(frame.stamp, std::chrono::milliseconds(1));
}

}  // namespace
}  // namespace dexphase::sim
