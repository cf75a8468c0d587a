// The simulated sensors of a hand: each a small documented model with its parameters
// (control::SensorSpec, the scene's `sensors:` block), noise and sample rate. The world
// feeds them after every physics substep (`Sensors::substep`) and reads them out once
// per control period (`Sensors::sample`). docs/simulation.md explains every model.
//
// All noise comes from one std::mt19937_64 owned by `Sensors` and seeded from the
// scene's physics.seed: the same scene and seed give the same readings, bit for bit.
// Noise is zero-mean Gaussian with the given standard deviation; a zero deviation draws
// nothing.
//
// Sample rates: encoders, joint torque, fingertip force and stress rate are sampled once
// per control period, at its end (the frame's stamp); their filters run at the physics
// rate. The skin accelerometer has its own rate (a whole multiple of the control rate):
// skin_samples_per_tick samples per period, the last one at the period's end.
#pragma once

#include <Eigen/Core>
#include <chrono>
#include <cstdint>
#include <random>
#include <vector>

#include "dexphase/control/core/hand_backend.hpp"
#include "dexphase/control/spec/scene_spec.hpp"

namespace dexphase::sim {

// The noise source of a hand's sensors: one seeded generator, zero-mean Gaussian draws.
class Noise {
 public:
  explicit Noise(std::uint64_t seed) : rng_(seed) {}
  // N(0, sigma); sigma <= 0 draws nothing and returns 0
  double gaussian(double sigma) { return sigma > 0.0 ? sigma * unit_(rng_) : 0.0; }

 private:
  std::mt19937_64 rng_;
  std::normal_distribution<double> unit_{0.0, 1.0};
};

// A first-order low-pass y' = 2 pi f_c (x - y), discretised exactly for a held input:
// y += alpha (x - y), alpha = 1 - exp(-2 pi f_c dt). f_c <= 0 passes the input through.
double low_pass_alpha(double bandwidth_hz, double dt_s);

// What the world measured on one fingertip during one physics substep.
struct TipInput {
  Eigen::Vector3d force_L = Eigen::Vector3d::Zero();     // contact force on the tip link, tip link frame (N)
  double normal_force_n = 0.0;                           // sum of the normal forces on the tip link (N)
  Eigen::Vector3d velocity_W = Eigen::Vector3d::Zero();  // velocity of the fingertip point (m/s)
  Eigen::Vector3d axis_W = Eigen::Vector3d::UnitX();     // the skin accelerometer's sensing axis (unit)
  double slip_speed_m_per_s = 0.0;  // slip at the strongest tip contact; 0 when not touching
  double texture_wavelength_m = 0.5e-3;  // texture of the surface slid on
  double texture_amplitude_m_per_s2 = 0.0;  // vibration amplitude per m/s of slip
};

// Joint encoders: q_meas = resolution * round(q / resolution) + N(0, noise).
// resolution <= 0 disables quantisation. Velocity: the true joint velocity (a hand's
// joint controllers estimate it at their own, much higher rate); no noise.
struct EncoderModel {
  double resolution_rad = 1e-5;
  double noise_rad = 0.0;
  double measure(double q, Noise& noise) const;
};

// Joint torque: the torque the joint controller applied (after its effort clamp) + N(0, noise).
struct JointTorqueModel {
  double noise_nm = 0.0;
  double measure(double tau, Noise& noise) const;
};

// Fingertip force sensor: the 3-axis contact force on the tip link (sum over its contact
// points of normal and friction impulses over dt), in the tip link frame, through a
// first-order low-pass at bandwidth_hz run at the physics rate, + N(0, noise) per axis.
class TipForceModel {
 public:
  TipForceModel(double bandwidth_hz, double noise_n, double dt_s);
  void substep(const Eigen::Vector3d& force_L) { y_ += alpha_ * (force_L - y_); }
  Eigen::Vector3d measure(Noise& noise) const;
  const Eigen::Vector3d& filtered() const { return y_; }

 private:
  double alpha_;
  double noise_n_;
  Eigen::Vector3d y_ = Eigen::Vector3d::Zero();
};

// Stress-rate sensor (a PVDF-like skin layer): normal stress sigma = F_n / contact_area
// (kPa); its rate of change (first difference at the physics rate, kPa/s) through a
// first-order low-pass at bandwidth_hz, + N(0, noise).
class StressRateModel {
 public:
  StressRateModel(double bandwidth_hz, double noise_kpa_per_s, double contact_area_m2, double dt_s);
  void substep(double normal_force_n);
  double measure(Noise& noise) const;
  double filtered() const { return y_; }

 private:
  double alpha_, noise_, area_m2_, dt_s_;
  double sigma_prev_kpa_ = 0.0;
  double y_ = 0.0;
};

// Skin accelerometer: the acceleration of the fingertip's skin along its sensing axis,
//   a(t) = gain * (a_kin(t) + a_vib(t)) + N(0, noise)
// - a_kin: the kinematic acceleration of the fingertip point along the axis (first
//   difference of its velocity over one physics substep, held until the next). It
//   carries the impact transients at contact onset (with soft contact a pulse of ~8 ms;
//   with rigid contact a 1-2 substep spike) and the jolts of collisions of any of the
//   finger's links, which decelerate the fingertip. No gravity: a piezoelectric, AC
//   coupled sensor.
// - a_vib: texture vibration while the tip slides on a surface:
//   amplitude * v_slip * sin(phi), phi' = 2 pi v_slip / wavelength, with the amplitude and
//   wavelength of the surface slid on; phi is integrated over the substeps and evaluated
//   at each sample's own time.
class SkinAccelModel {
 public:
  SkinAccelModel(double gain, double noise, double dt_s);
  // after one physics substep
  void substep(const TipInput& in);
  // the sample taken `dt_back_s` >= 0 before the end of the last substep
  double measure(double dt_back_s, Noise& noise) const;
  double kinematic() const { return a_kin_; }
  double vibration(double dt_back_s) const;

 private:
  double gain_, noise_, dt_s_;
  bool primed_ = false;
  Eigen::Vector3d v_prev_ = Eigen::Vector3d::Zero();
  double a_kin_ = 0.0;
  double phase_ = 0.0;     // rad
  double vib_amp_ = 0.0;   // m/s^2
  double vib_omega_ = 0.0; // rad/s
};

// All of a hand's sensors.
class Sensors {
 public:
  // Throws std::invalid_argument when substeps_per_tick or skin_samples_per_tick < 1.
  Sensors(const control::SensorSpec& spec, int dof, int fingers, double physics_dt_s, int substeps_per_tick,
          int skin_samples_per_tick, std::uint64_t seed);

  control::SensorLayout layout() const { return layout_; }

  // --- realtime ---
  // After physics substep `substep_in_tick` (0 .. substeps_per_tick-1) of a control
  // period; `tips` holds one entry per finger. Takes the skin samples due in this substep.
  void substep(int substep_in_tick, const std::vector<TipInput>& tips);
  // At the end of a control period: every reading into `out` (presized with layout()).
  void sample(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Eigen::VectorXd& tau,
              std::chrono::nanoseconds stamp, control::SensorFrame& out);

  const TipForceModel& tip_force(int finger) const { return tip_force_[static_cast<std::size_t>(finger)]; }
  const StressRateModel& stress_rate(int finger) const { return stress_[static_cast<std::size_t>(finger)]; }
  const SkinAccelModel& skin(int finger) const { return skin_[static_cast<std::size_t>(finger)]; }

 private:
  control::SensorLayout layout_;
  EncoderModel encoder_;
  JointTorqueModel torque_;
  std::vector<TipForceModel> tip_force_;
  std::vector<StressRateModel> stress_;
  std::vector<SkinAccelModel> skin_;
  std::vector<int> skin_substep_;       // per skin sample of a period: the substep that takes it
  std::vector<double> skin_back_s_;     // and how long before that substep's end it falls
  Eigen::MatrixXd skin_buffer_;         // fingers x samples of the current period
  Noise noise_;
  std::uint64_t sequence_ = 0;
};

}  // namespace dexphase::sim
