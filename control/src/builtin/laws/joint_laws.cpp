// dexphase's own joint-space control laws. Cartesian, force and cooperative object laws
// live beside them (see docs/control-laws.md).
#include "builtin/builtins.hpp"
#include "dexphase/control/core/data_manager.hpp"

namespace dexphase::control {

double ControlLaw::effort(const DataManager&, const Setpoint&) const { return 0.0; }

void Setpoint::resize(int motion, int force) {
  x = Eigen::VectorXd::Zero(motion);
  xd = Eigen::VectorXd::Zero(motion);
  xdd = Eigen::VectorXd::Zero(motion);
  f = Eigen::VectorXd::Zero(force);
  kp = Eigen::VectorXd::Zero(motion);
  kd = Eigen::VectorXd::Zero(motion);
}

namespace builtin {
namespace {

// Per-joint impedance closed by the hand's joint controllers:
//   tau = g(q) + kp (q_des - q) + kd (qd_des - qd)
class JointImpedance final : public ControlLaw {
 public:
  JointImpedance(std::vector<int> dofs, Eigen::VectorXd kp, Eigen::VectorXd kd, bool gravity)
      : dofs_(std::move(dofs)), kp_(std::move(kp)), kd_(std::move(kd)), gravity_(gravity) {}

  int motion_size() const override { return static_cast<int>(dofs_.size()); }
  void initial_setpoint(Setpoint& sp) const override {
    sp.kp = kp_;
    sp.kd = kd_;
  }
  void measure(const DataManager& dm, Eigen::VectorXd& x, Eigen::VectorXd& xd) const override {
    for (std::size_t i = 0; i < dofs_.size(); ++i) {
      x[static_cast<Eigen::Index>(i)] = dm.sensors().q[dofs_[i]];
      xd[static_cast<Eigen::Index>(i)] = dm.sensors().qd[dofs_[i]];
    }
  }
  void continue_from(const DataManager&, const HandCommand& last, Eigen::VectorXd& x) const override {
    // a joint that was held by a previous impedance setpoint keeps that setpoint
    for (std::size_t i = 0; i < dofs_.size(); ++i)
      if (last.kp.size() > dofs_[i] && last.kp[dofs_[i]] > 0.0) x[static_cast<Eigen::Index>(i)] = last.q_des[dofs_[i]];
  }
  void compute(const DataManager& dm, const Setpoint& sp, HandCommand& cmd) override {
    for (std::size_t i = 0; i < dofs_.size(); ++i) {
      const int d = dofs_[i];
      const auto k = static_cast<Eigen::Index>(i);
      cmd.q_des[d] = sp.x[k];
      cmd.qd_des[d] = sp.xd[k];
      cmd.kp[d] = sp.kp[k];
      cmd.kd[d] = sp.kd[k];
      cmd.tau_ff[d] = gravity_ ? dm.gravity_torques()[d] : 0.0;
    }
  }
  double effort(const DataManager& dm, const Setpoint& sp) const override {
    double sq = 0.0;
    for (std::size_t i = 0; i < dofs_.size(); ++i) {
      const auto k = static_cast<Eigen::Index>(i);
      const double e = sp.kp[k] * (sp.x[k] - dm.sensors().q[dofs_[i]]);
      sq += e * e;
    }
    return std::sqrt(sq);
  }

 private:
  std::vector<int> dofs_;
  Eigen::VectorXd kp_, kd_;
  bool gravity_;
};

// No stiffness, no damping: the fingers go limp (gravity compensated when asked).
class Relax final : public ControlLaw {
 public:
  Relax(std::vector<int> dofs, bool gravity) : dofs_(std::move(dofs)), gravity_(gravity) {}
  int motion_size() const override { return static_cast<int>(dofs_.size()); }
  void initial_setpoint(Setpoint&) const override {}
  void measure(const DataManager& dm, Eigen::VectorXd& x, Eigen::VectorXd& xd) const override {
    for (std::size_t i = 0; i < dofs_.size(); ++i) {
      x[static_cast<Eigen::Index>(i)] = dm.sensors().q[dofs_[i]];
      xd[static_cast<Eigen::Index>(i)] = dm.sensors().qd[dofs_[i]];
    }
  }
  void compute(const DataManager& dm, const Setpoint&, HandCommand& cmd) override {
    for (int d : dofs_) {
      cmd.q_des[d] = dm.sensors().q[d];
      cmd.qd_des[d] = 0.0;
      cmd.kp[d] = 0.0;
      cmd.kd[d] = 0.0;
      cmd.tau_ff[d] = gravity_ ? dm.gravity_torques()[d] : 0.0;
    }
  }

 private:
  std::vector<int> dofs_;
  bool gravity_;
};

// A gain given as one number for every joint or as a list, one per joint.
Eigen::VectorXd read_gain(YamlReader& r, const std::string& key, double def, std::size_t n) {
  Eigen::VectorXd out = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(n), def);
  if (!r.has(key)) {
    r.accept(key);
    return out;
  }
  if (r.node()[key].IsSequence()) {
    auto v = r.numbers(key, n);
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (v[i] < 0) r.error(key, "gains must be >= 0");
      out[static_cast<Eigen::Index>(i)] = v[i];
    }
    return out;
  }
  out.setConstant(r.number(key, def, Range::at_least(0.0)));
  return out;
}

}  // namespace

void register_laws(Registry& r) {
  r.add_law("joint_impedance",
            {[](YamlReader& rd, const BuildContext& ctx) -> std::unique_ptr<ControlLaw> {
               const auto n = ctx.dofs.size();
               Eigen::VectorXd kp = read_gain(rd, "kp", 2.0, n);
               Eigen::VectorXd kd = read_gain(rd, "kd", 0.05, n);
               const bool g = rd.boolean("gravity_compensation", true);
               return std::make_unique<JointImpedance>(ctx.dofs, kp, kd, g);
             },
             "per-joint impedance of the phase's fingers. params: kp (N m/rad), kd (N m s/rad), "
             "gravity_compensation (default true)",
             Manifest{{param::value("kp", "number or one per joint", "N m/rad", "2", "stiffness, >= 0"),
                       param::value("kd", "number or one per joint", "N m s/rad", "0.05", "damping, >= 0"),
                       param::flag("gravity_compensation", true, "add the model's gravity torques")}}});
  r.add_law("relax", {[](YamlReader& rd, const BuildContext& ctx) -> std::unique_ptr<ControlLaw> {
                        return std::make_unique<Relax>(ctx.dofs, rd.boolean("gravity_compensation", true));
                      },
                      "zero stiffness and damping. params: gravity_compensation (default true)",
                      Manifest{{param::flag("gravity_compensation", true, "add the model's gravity torques")}}});
}

}  // namespace builtin
}  // namespace dexphase::control
