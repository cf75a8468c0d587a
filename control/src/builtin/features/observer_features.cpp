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
// acceleration) falls below the cut-off while a contact's onset passes.
//
// Three options sharpen what is left to a contact on the links:
//   tip_force_bandwidth_hz  the fingertip force sensors lag the joint torques by their
//       bandwidth (a first-order low-pass, e.g. 200 Hz: 0.8 ms); r is lagged the same
//       before their share is subtracted, so that a fast change of the grip force (a
//       strike, a pull) cancels instead of leaving the lag's difference.
//   tip_contact: pad  the tips' share is taken where the force acts, on the pad's surface
//       (the tip link's sphere around the contact point, radius R) along the direction the
//       fingertip's law pushes (CommandContext::force_normal_B, written this or last
//       tick), not at the sphere's centre: a tangential tip force (the load) has a moment
//       R f_t about the centre that the centre's Jacobian misses. Without a fresh
//       direction, or without such a sphere, the centre.
//   joints: proximal  per-link isolation: only the joints of each finger before its last
//       one are shown. A contact on a link proximal to the finger's last joint (its middle
//       joint, the knuckle) loads those joints and not the last one; an error in the
//       fingertips' share (a tip force the sensors misread) loads every joint of the
//       finger and, on a flexed finger, its last joint most.
// Everything is sized at construction: the tick path allocates nothing.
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
  struct Options {
    double gain_per_s = 200.0;
    bool minus_tips = true;
    double cutoff_hz = 0.0;
    double tip_bandwidth_hz = 0.0;  // 0: no lag
    bool at_pad = false;
  };

  // dofs: the chosen fingers' joints (the observer runs on them); shown: those whose
  // residual the feature reads
  TorqueResidual(const HandModel& hand, std::vector<int> dofs, std::vector<int> shown, const Options& o,
                 double period_s)
      : hand_(hand),
        dofs_(std::move(dofs)),
        k_(o.gain_per_s),
        minus_tips_(o.minus_tips),
        highpass_(o.cutoff_hz > 0.0),
        at_pad_(o.at_pad),
        tip_alpha_(o.tip_bandwidth_hz > 0.0 ? 1.0 - std::exp(-2.0 * kPi * o.tip_bandwidth_hz * period_s) : 1.0) {
    const double cutoff_hz = o.cutoff_hz;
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
    tips_now_.setZero(n);
    lagged_.setZero(n);
    tmp_.setZero(n);
    shown_.assign(static_cast<std::size_t>(n), 0);
    for (int d : shown) shown_[static_cast<std::size_t>(d)] = 1;
    J_pad_.setZero(3, n);
    // the sphere of each fingertip around its contact point (pad radius; 0: none)
    radius_.assign(hand.fingers().size(), 0.0);
    for (std::size_t f = 0; f < hand.fingers().size(); ++f) {
      const Finger& fg = hand.fingers()[f];
      for (const Shape& sh : hand.links()[static_cast<std::size_t>(fg.tip_link)].collisions)
        if (sh.type == Shape::Type::kSphere && (sh.X_LS.translation() - fg.p_tip_L).norm() < 1e-9)
          radius_[f] = sh.size.x();
    }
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
      lagged_.setZero();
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
    // what the fingertip sensors explain, J_tip^T f_tip, at the tip's centre or its pad
    if (minus_tips_) {
      tips_now_.setZero();
      const CommandContext& cc = dm.command_context();
      for (int f = 0; f < static_cast<int>(hand_.fingers().size()); ++f) {
        const std::size_t fi = static_cast<std::size_t>(f);
        const Eigen::Vector3d force = dm.tip_force_B(f);
        const Eigen::Vector3d n = cc.force_normal_B.col(f);
        if (at_pad_ && radius_[fi] > 0.0 && n.squaredNorm() > 0.25 && CommandContext::fresh(cc.tip_tick[fi], dm.tick_count())) {
          const Finger& fg = hand_.fingers()[fi];
          const Eigen::Matrix3d& R_BL = dm.X_BL()[static_cast<std::size_t>(fg.tip_link)].linear();
          const Eigen::Vector3d p_L = fg.p_tip_L + radius_[fi] * (R_BL.transpose() * n.normalized());
          hand_.point_jacobian(dm.X_BL(), fg.tip_link, p_L, J_pad_);
          tips_now_.noalias() += J_pad_.transpose() * force;
        } else {
          tips_now_.noalias() += dm.tip_jacobian_B(f).transpose() * force;
        }
      }
    }
    const Eigen::VectorXd& g = dm.gravity_torques();
    const double dt = dm.dt_s();
    double best = 0.0;
    for (int d : dofs_) {
      const double tau_m = s.tau[d] - damping_[d] * qd[d];
      integral_[d] += dt * (tau_m + beta_[d] - g[d] + r_[d]);
      r_[d] = k_ * (p_[d] - p0_[d] - integral_[d]);
      // the fingertip sensors' own lag, so that the two agree in time (tip_alpha_ 1: none)
      lagged_[d] += tip_alpha_ * (r_[d] - lagged_[d]);
      double v = lagged_[d];
      if (minus_tips_) {
        // the tips' share through the residual's own lag
        tips_[d] += k_ * dt * (tips_now_[d] - tips_[d]);
        v -= tips_[d];
      }
      if (highpass_) v = filters_[static_cast<std::size_t>(d)].step(v);
      if (shown_[static_cast<std::size_t>(d)]) best = std::max(best, std::abs(v));
    }
    return best;
  }

 private:
  static constexpr double kStep = 1e-6;  // rad or m, the difference step of dM/dq
  static constexpr double kPi = 3.14159265358979323846;

  const HandModel& hand_;
  std::vector<int> dofs_;
  double k_;
  bool minus_tips_;
  bool highpass_;
  bool at_pad_;
  double tip_alpha_;
  bool primed_ = false;
  std::vector<char> shown_;     // per dof: read by the feature
  std::vector<double> radius_;  // per finger: the pad sphere's radius (0: none)
  Eigen::Matrix<double, 3, Eigen::Dynamic> J_pad_;
  std::vector<HighPass2> filters_;
  Eigen::MatrixXd M_, Mh_;
  std::vector<Eigen::Isometry3d> X_h_;
  Eigen::VectorXd q_h_, p_, p0_, integral_, r_, beta_, tips_, tips_now_, lagged_, tmp_, damping_;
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
         TorqueResidual::Options o;
         o.gain_per_s = gain;
         o.minus_tips = minus_tips;
         o.cutoff_hz = cutoff;
         o.tip_bandwidth_hz = rd.number("tip_force_bandwidth_hz", 0.0, Range::at_least(0.0));
         if (o.tip_bandwidth_hz > 0.0 && o.tip_bandwidth_hz < 1.0) {
           rd.error("tip_force_bandwidth_hz", "a force sensor's bandwidth of at least 1 Hz, or 0 (none), got " +
                                                  std::to_string(o.tip_bandwidth_hz));
           return nullptr;
         }
         o.at_pad = rd.choice("tip_contact", {"centre", "pad"}, "centre") == "pad";
         const bool proximal = rd.choice("joints", {"all", "proximal"}, "all") == "proximal";
         std::vector<int> dofs = dofs_of(ctx.hand, fingers);
         std::vector<int> shown;
         for (int f : fingers) {
           const std::vector<int>& fd = ctx.hand.fingers()[static_cast<std::size_t>(f)].dofs;
           for (std::size_t i = 0; i < fd.size(); ++i)
             if (!proximal || i + 1 < fd.size()) shown.push_back(fd[i]);
         }
         if (shown.empty()) {
           rd.error("joints", "`proximal` needs a finger of at least two joints; the chosen fingers have one each");
           return nullptr;
         }
         return std::make_unique<TorqueResidual>(ctx.hand, std::move(dofs), std::move(shown), o, ctx.control_period_s);
       },
       "largest |r| over the fingers' joints (all, or each finger's but its last) of the momentum observer's residual r = K_O (M qd - p0 - "
       "integral(tau + C^T qd - g + r)), the external joint torque through a lag 1/K_O, less what the fingertip "
       "sensors explain (N m). params: finger or fingers (default all), gain_per_s (K_O, 1/s, default 200), "
       "minus_tip_forces (default true), cutoff_hz (a high-pass, default 0: none), tip_force_bandwidth_hz (default 0), "
       "tip_contact (centre|pad), joints (all|proximal)",
       Manifest{{param::value("finger", "finger", "", "", "one finger of the hand (or `fingers`)"),
                 param::value("fingers", "list of fingers", "", "all", "fingers of the hand (or `finger`)"),
                 param::number("gain_per_s", "1/s", Range::positive_at_most(1e5), "200",
                               "the observer gain K_O: the residual's bandwidth (rad/s), K_O dt < 1"),
                 param::number("cutoff_hz", "Hz", Range::at_least(0.0), "0",
                               "a second-order high-pass on the residual (energy_filter.hpp; 0: none): a slowly "
                               "varying model error falls below it, a contact's onset passes"),
                 param::number("tip_force_bandwidth_hz", "Hz", Range::at_least(0.0), "0",
                               "the fingertip force sensors' bandwidth (first order; 0: none): the residual is lagged "
                               "the same before their share is subtracted, so that the two agree in time"),
                 param::choice("tip_contact", {"centre", "pad"}, "centre",
                               "where the tips' share is taken: the tip point, or the pad's surface along the "
                               "direction the law pushes (the tip sphere's radius out)"),
                 param::choice("joints", {"all", "proximal"}, "all",
                               "the joints shown: all, or each finger's but its last (a contact on a proximal "
                               "link, e.g. the knuckle, loads those and not the last one)"),
                 param::flag("minus_tip_forces", true,
                             "subtract J_tip^T f_tip (the fingertip sensors' share, through the same lag): what "
                             "is left acts away from the fingertips")},
                true}});
}

}  // namespace dexphase::control::builtin
