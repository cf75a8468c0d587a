// torque_residual: the generalized momentum observer (De Luca, Albu-Schaeffer, Haddadin,
// Hirzinger 2006) on each finger's joints, the paper's "joint torque" evidence for a
// contact away from the fingertips (a link collision), which no fingertip sensor sees.
//
// With p = M(q) qd the generalized momentum, the hand's dynamics give
//   dp/dt = tau_m + tau_ext - g(q) + C(q, qd)^T qd
// and the residual
//   r(t) = K_O ( p(t) - p(0) - integral_0^t (tau_m + C^T qd - g + r) ds )
// follows the external joint torque through a first-order lag of time constant 1/K_O:
//   dr/dt = K_O (tau_ext - r).
//   M(q)       HandModel::mass_matrix at the measured q
//   C^T qd     (C^T qd)_i = 1/2 qd^T (dM/dq_i) qd, by a forward difference of M along q_i
//   g(q)       the gravity torques the data manager computes (DataManager::gravity_torques)
//   tau_m      the actuators' torque: SensorFrame::tau, the measured joint torque (in the
//              simulation the joint servo's torque, sensors.joint_torque noise added),
//              minus the URDF joint damping times qd (the passive torque the joint adds)
// The residual is integrated once per tick (forward Euler, the previous r), from the
// first tick after a reset (r = 0 there). It sees every external torque, the fingertips'
// grasp forces too: with `minus_tip_forces` (the default) the torque the fingertip force
// sensors explain, J_tip^T f_tip (f_tip the force on the tip, in B), passed through the
// same first-order lag, is subtracted, and what is left acts away from the fingertips
// (a link touching something). The feature is the largest |r_j - tips_j| over the chosen
// fingers' joints (N m), high-passed first when `cutoff_hz` > 0 (HighPass2, primed on
// its first sample): a slowly varying model error (the skin's compliance, the carry's own
// acceleration) falls below the cut-off while a contact's onset passes. Everything is sized at construction: the tick path
// allocates nothing.
#include <algorithm>
#include <cmath>
#include <vector>

#include "builtin/builtins.hpp"
#include "dexphase/control/builtin/energy_filter.hpp"
#include "dexphase/control/core/data_manager.hpp"

namespace dexphase::control::builtin {
namespace {

class TorqueResidual final : public Feature {
 public:
  TorqueResidual(const HandModel& hand, std::vector<int> dofs, double gain_per_s, bool minus_tips, double cutoff_hz,
                 double period_s)
      : hand_(hand), dofs_(std::move(dofs)), k_(gain_per_s), minus_tips_(minus_tips), highpass_(cutoff_hz > 0.0) {
    const int n = hand.dof();
    M_.setZero(n, n);
    Mh_.setZero(n, n);
    X_h_.resize(hand.links().size());
    q_h_.setZero(n);
    p_.setZero(n);
    p0_.setZero(n);
    integral_.setZero(n);
    r_.setZero(n);
    beta_.setZero(n);
    tips_.setZero(n);
    tmp_.setZero(n);
    damping_.setZero(n);
    for (int d = 0; d < n; ++d) damping_[d] = hand.dof_joint(d).damping;
    filters_.resize(static_cast<std::size_t>(n));
    if (highpass_)
      for (HighPass2& h : filters_) h.design(cutoff_hz, period_s);
    // a follower's damping torque -c qd_f reaches its leader as -m^2 c qd_l
    for (const Joint& j : hand.joints())
      if (j.is_follower()) damping_[j.dof] += j.mimic_multiplier * j.mimic_multiplier * j.damping;
  }

  void reset() override {
    primed_ = false;
    for (HighPass2& h : filters_) h.reset();
  }

  double update(const DataManager& dm) override {
    const SensorFrame& s = dm.sensors();
    const Eigen::VectorXd& qd = s.qd;
    hand_.mass_matrix(dm.X_BL(), M_);
    p_.noalias() = M_ * qd;
    if (!primed_) {
      p0_ = p_;
      integral_.setZero();
      r_.setZero();
      tips_.setZero();
      primed_ = true;
      return 0.0;
    }
    // C^T qd on the chosen dofs: M is block diagonal per branch of the tree, so a dof's
    // derivative of M touches its own finger only
    tmp_.noalias() = M_ * qd;
    const double e0 = qd.dot(tmp_);
    for (int d : dofs_) {
      q_h_ = s.q;
      q_h_[d] += kStep;
      hand_.forward_kinematics(q_h_, X_h_);
      hand_.mass_matrix(X_h_, Mh_);
      tmp_.noalias() = Mh_ * qd;
      beta_[d] = 0.5 * (qd.dot(tmp_) - e0) / kStep;
    }
    const Eigen::VectorXd& g = dm.gravity_torques();
    const double dt = dm.dt_s();
    double best = 0.0;
    for (int d : dofs_) {
      const double tau_m = s.tau[d] - damping_[d] * qd[d];
      integral_[d] += dt * (tau_m + beta_[d] - g[d] + r_[d]);
      r_[d] = k_ * (p_[d] - p0_[d] - integral_[d]);
      double v = r_[d];
      if (minus_tips_) {
        // what the fingertip sensors explain, J_tip^T f_tip, through the residual's own lag
        double tips = 0.0;
        for (int f = 0; f < static_cast<int>(hand_.fingers().size()); ++f)
          tips += dm.tip_jacobian_B(f).col(d).dot(dm.tip_force_B(f));
        tips_[d] += k_ * dt * (tips - tips_[d]);
        v -= tips_[d];
      }
      if (highpass_) v = filters_[static_cast<std::size_t>(d)].step(v);
      best = std::max(best, std::abs(v));
    }
    return best;
  }

 private:
  static constexpr double kStep = 1e-6;  // rad or m, the difference step of dM/dq

  const HandModel& hand_;
  std::vector<int> dofs_;
  double k_;
  bool minus_tips_;
  bool highpass_;
  bool primed_ = false;
  std::vector<HighPass2> filters_;
  Eigen::MatrixXd M_, Mh_;
  std::vector<Eigen::Isometry3d> X_h_;
  Eigen::VectorXd q_h_, p_, p0_, integral_, r_, beta_, tips_, tmp_, damping_;
};

}  // namespace

void register_observer_features(Registry& r) {
  r.add_feature(
      "torque_residual",
      {FeatureKind::kSensor,
       [](YamlReader& rd, const BuildContext& ctx) -> std::unique_ptr<Feature> {
         std::vector<int> fingers;
         if (rd.has("finger") && rd.has("fingers")) {
           rd.error("fingers", "give `finger` or `fingers`, not both");
           rd.accept("finger");
           rd.accept("fingers");
           return nullptr;
         }
         if (rd.has("finger")) {
           const int f = read_finger(rd, "finger", ctx.hand);
           if (f < 0) return nullptr;
           fingers.push_back(f);
         } else if (rd.has("fingers")) {
           for (const std::string& name : rd.strings("fingers")) {
             const int f = ctx.hand.finger_index(name);
             if (f < 0) {
               std::string names;
               for (const auto& fi : ctx.hand.fingers()) names += (names.empty() ? "" : ", ") + fi.name;
               rd.error("fingers", "unknown finger `" + name + "`; the hand's fingers are " + names);
               return nullptr;
             }
             fingers.push_back(f);
           }
           if (fingers.empty()) {
             rd.error("fingers", "expected at least one finger name");
             return nullptr;
           }
         } else {
           for (int f = 0; f < static_cast<int>(ctx.hand.fingers().size()); ++f) fingers.push_back(f);
         }
         const double gain = rd.number("gain_per_s", 200.0, Range::positive_at_most(1e5));
         if (gain * ctx.control_period_s >= 1.0) {
           rd.error("gain_per_s", "the observer gain times the control period must stay below 1 (forward Euler), got " +
                                      std::to_string(gain * ctx.control_period_s));
           return nullptr;
         }
         const bool minus_tips = rd.boolean("minus_tip_forces", true);
         const double cutoff = rd.number("cutoff_hz", 0.0, Range::at_least(0.0));
         if (cutoff >= 0.5 / ctx.control_period_s) {
           rd.error("cutoff_hz", "the cut-off must lie below the control rate's Nyquist frequency (" +
                                     std::to_string(0.5 / ctx.control_period_s) + " Hz)");
           return nullptr;
         }
         return std::make_unique<TorqueResidual>(ctx.hand, dofs_of(ctx.hand, fingers), gain, minus_tips, cutoff,
                                                 ctx.control_period_s);
       },
       "largest |r| over the fingers' joints of the momentum observer's residual r = K_O (M qd - p0 - "
       "integral(tau + C^T qd - g + r)), the external joint torque through a lag 1/K_O, less what the fingertip "
       "sensors explain (N m). params: finger or fingers (default all), gain_per_s (K_O, 1/s, default 200), "
       "minus_tip_forces (default true), cutoff_hz (a high-pass, default 0: none)",
       Manifest{{param::value("finger", "finger", "", "", "one finger of the hand (or `fingers`)"),
                 param::value("fingers", "list of fingers", "", "all", "fingers of the hand (or `finger`)"),
                 param::number("gain_per_s", "1/s", Range::positive_at_most(1e5), "200",
                               "the observer gain K_O: the residual's bandwidth (rad/s), K_O dt < 1"),
                 param::number("cutoff_hz", "Hz", Range::at_least(0.0), "0",
                               "a second-order high-pass on the residual (energy_filter.hpp; 0: none): a slowly "
                               "varying model error falls below it, a contact's onset passes"),
                 param::flag("minus_tip_forces", true,
                             "subtract J_tip^T f_tip (the fingertip sensors' share, through the same lag): what "
                             "is left acts away from the fingertips")},
                true}});
}

}  // namespace dexphase::control::builtin
