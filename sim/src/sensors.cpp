#include "dexphase/sim/sensors.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace dexphase::sim {

double low_pass_alpha(double bandwidth_hz, double dt_s) {
  if (bandwidth_hz <= 0.0) return 1.0;
  return 1.0 - std::exp(-2.0 * std::numbers::pi * bandwidth_hz * dt_s);
}

double EncoderModel::measure(double q, Noise& noise) const {
  const double quantised = resolution_rad > 0.0 ? resolution_rad * std::round(q / resolution_rad) : q;
  return quantised + noise.gaussian(noise_rad);
}

double JointTorqueModel::measure(double tau, Noise& noise) const { return tau + noise.gaussian(noise_nm); }

TipForceModel::TipForceModel(double bandwidth_hz, double noise_n, double dt_s)
    : alpha_(low_pass_alpha(bandwidth_hz, dt_s)), noise_n_(noise_n) {}

Eigen::Vector3d TipForceModel::measure(Noise& noise) const {
  Eigen::Vector3d f = y_;
  if (noise_n_ > 0.0)
    for (int i = 0; i < 3; ++i) f[i] += noise.gaussian(noise_n_);
  return f;
}

StressRateModel::StressRateModel(double bandwidth_hz, double noise_kpa_per_s, double contact_area_m2, double dt_s)
    : alpha_(low_pass_alpha(bandwidth_hz, dt_s)), noise_(noise_kpa_per_s), area_m2_(contact_area_m2), dt_s_(dt_s) {
  if (!(contact_area_m2 > 0.0)) throw std::invalid_argument("sensors.stress_rate.contact_area must be positive");
}

void StressRateModel::substep(double normal_force_n) {
  const double sigma_kpa = normal_force_n / area_m2_ * 1e-3;
  const double rate = (sigma_kpa - sigma_prev_kpa_) / dt_s_;
  sigma_prev_kpa_ = sigma_kpa;
  y_ += alpha_ * (rate - y_);
}

double StressRateModel::measure(Noise& noise) const { return y_ + noise.gaussian(noise_); }

SkinAccelModel::SkinAccelModel(double gain, double noise, double dt_s) : gain_(gain), noise_(noise), dt_s_(dt_s) {}

void SkinAccelModel::substep(const TipInput& in) {
  if (!primed_) {
    v_prev_ = in.velocity_W;
    primed_ = true;
  }
  a_kin_ = (in.velocity_W - v_prev_).dot(in.axis_W) / dt_s_;
  v_prev_ = in.velocity_W;
  // texture vibration: frequency and amplitude follow the slip speed
  const double v = in.slip_speed_m_per_s;
  if (v > 0.0 && in.texture_wavelength_m > 0.0) {
    vib_omega_ = 2.0 * std::numbers::pi * v / in.texture_wavelength_m;
    vib_amp_ = in.texture_amplitude_m_per_s2 * v;
  } else {
    vib_omega_ = 0.0;
    vib_amp_ = 0.0;
  }
  phase_ = std::fmod(phase_ + vib_omega_ * dt_s_, 2.0 * std::numbers::pi);
}

double SkinAccelModel::vibration(double dt_back_s) const {
  if (vib_amp_ == 0.0) return 0.0;
  return vib_amp_ * std::sin(phase_ - vib_omega_ * dt_back_s);
}

double SkinAccelModel::measure(double dt_back_s, Noise& noise) const {
  return gain_ * (a_kin_ + vibration(dt_back_s)) + noise.gaussian(noise_);
}

Sensors::Sensors(const control::SensorSpec& spec, int dof, int fingers, double physics_dt_s, int substeps_per_tick,
                 int skin_samples_per_tick, std::uint64_t seed)
    : noise_(seed) {
  if (substeps_per_tick < 1) throw std::invalid_argument("Sensors: substeps_per_tick must be at least 1");
  if (skin_samples_per_tick < 1) throw std::invalid_argument("Sensors: skin_samples_per_tick must be at least 1");
  layout_.dof = dof;
  layout_.fingers = fingers;
  layout_.skin_samples_per_tick = skin_samples_per_tick;
  encoder_.resolution_rad = spec.encoder_resolution;
  encoder_.noise_rad = spec.encoder_noise;
  torque_.noise_nm = spec.joint_torque_noise;
  for (int f = 0; f < fingers; ++f) {
    tip_force_.emplace_back(spec.tip_force_bandwidth_hz, spec.tip_force_noise, physics_dt_s);
    stress_.emplace_back(spec.stress_rate_bandwidth_hz, spec.stress_rate_noise, spec.stress_rate_contact_area,
                         physics_dt_s);
    skin_.emplace_back(spec.skin_accel_gain, spec.skin_accel_noise, physics_dt_s);
  }
  // skin sample j of a period falls at (j+1) T / M; the first substep ending at or after
  // it takes it (integer arithmetic: no rounding drift)
  const int n = substeps_per_tick, m = skin_samples_per_tick;
  const double period_s = physics_dt_s * n;
  for (int j = 0; j < m; ++j) {
    const int s = ((j + 1) * n + m - 1) / m - 1;
    skin_substep_.push_back(s);
    skin_back_s_.push_back(period_s * (static_cast<double>(s + 1) / n - static_cast<double>(j + 1) / m));
  }
  skin_buffer_.setZero(fingers, m);
}

void Sensors::substep(int substep_in_tick, const std::vector<TipInput>& tips) {
  const int fingers = layout_.fingers;
  for (int f = 0; f < fingers; ++f) {
    const TipInput& in = tips[static_cast<std::size_t>(f)];
    tip_force_[static_cast<std::size_t>(f)].substep(in.force_L);
    stress_[static_cast<std::size_t>(f)].substep(in.normal_force_n);
    skin_[static_cast<std::size_t>(f)].substep(in);
  }
  for (std::size_t j = 0; j < skin_substep_.size(); ++j) {
    if (skin_substep_[j] != substep_in_tick) continue;
    for (int f = 0; f < fingers; ++f)
      skin_buffer_(f, static_cast<Eigen::Index>(j)) = skin_[static_cast<std::size_t>(f)].measure(skin_back_s_[j], noise_);
  }
}

void Sensors::sample(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Eigen::VectorXd& tau,
                     std::chrono::nanoseconds stamp, control::SensorFrame& out) {
  out.stamp = stamp;
  out.sequence = ++sequence_;
  for (int i = 0; i < layout_.dof; ++i) {
    out.q[i] = encoder_.measure(q[i], noise_);
    out.qd[i] = qd[i];
    out.tau[i] = torque_.measure(tau[i], noise_);
  }
  for (int f = 0; f < layout_.fingers; ++f) {
    out.tip_force.col(f) = tip_force_[static_cast<std::size_t>(f)].measure(noise_);
    out.stress_rate[f] = stress_[static_cast<std::size_t>(f)].measure(noise_);
  }
  out.skin_accel = skin_buffer_;
}

}  // namespace dexphase::sim
