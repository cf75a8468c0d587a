// dexphase's own setpoint trajectories, in the law's setpoint space.
#include <cmath>

#include "builtin/builtins.hpp"
#include "dexphase/control/core/data_manager.hpp"

namespace dexphase::control::builtin {
namespace {

// Keep the setpoint where it was (optionally done after `duration_s`).
class Hold final : public Trajectory {
 public:
  explicit Hold(double duration_s) : duration_s_(duration_s) {}
  void start(const DataManager&, const Setpoint&) override {}
  void sample(double, Setpoint& sp) override {
    sp.xd.setZero();
    sp.xdd.setZero();
  }
  bool done(double t_s) const override { return duration_s_ >= 0.0 && t_s >= duration_s_; }

 private:
  double duration_s_;
};

// Minimum-jerk motion from the start setpoint to a target in `duration_s`.
class MinJerk final : public Trajectory {
 public:
  MinJerk(double duration_s, Eigen::VectorXd target, Eigen::Matrix<bool, Eigen::Dynamic, 1> given)
      : T_(duration_s), target_(std::move(target)), given_(std::move(given)), x0_(target_.size()),
        goal_(target_.size()) {}
  void start(const DataManager&, const Setpoint& from) override {
    x0_ = from.x;
    for (Eigen::Index i = 0; i < goal_.size(); ++i) goal_[i] = given_[i] ? target_[i] : from.x[i];
  }
  void sample(double t_s, Setpoint& sp) override {
    const double s = std::clamp(t_s / T_, 0.0, 1.0);
    const double s3 = s * s * s;
    const double p = s3 * (10.0 - 15.0 * s + 6.0 * s * s);
    const double v = (t_s >= T_) ? 0.0 : 30.0 * s * s * (1.0 - s) * (1.0 - s) / T_;
    const double a = (t_s >= T_) ? 0.0 : 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (T_ * T_);
    for (Eigen::Index i = 0; i < goal_.size(); ++i) {
      const double d = goal_[i] - x0_[i];
      sp.x[i] = x0_[i] + p * d;
      sp.xd[i] = v * d;
      sp.xdd[i] = a * d;
    }
  }
  bool done(double t_s) const override { return t_s >= T_; }

 private:
  double T_;
  Eigen::VectorXd target_;
  Eigen::Matrix<bool, Eigen::Dynamic, 1> given_;
  Eigen::VectorXd x0_, goal_;
};

// Constant velocity from the start setpoint (done after `duration_s` when given).
class ConstantVelocity final : public Trajectory {
 public:
  ConstantVelocity(Eigen::VectorXd v, double duration_s) : v_(std::move(v)), T_(duration_s), x0_(v_.size()) {}
  void start(const DataManager&, const Setpoint& from) override { x0_ = from.x; }
  void sample(double t_s, Setpoint& sp) override {
    const double t = T_ >= 0.0 ? std::min(t_s, T_) : t_s;
    sp.x = x0_ + v_ * t;
    if (T_ >= 0.0 && t_s >= T_) {
      sp.xd.setZero();
    } else {
      sp.xd = v_;
    }
    sp.xdd.setZero();
  }
  bool done(double t_s) const override { return T_ >= 0.0 && t_s >= T_; }

 private:
  Eigen::VectorXd v_;
  double T_;
  Eigen::VectorXd x0_;
};

// A map {joint name: value} over the phase's joints.
bool read_joint_map(YamlReader& r, const std::string& key, const BuildContext& ctx, Eigen::VectorXd& values,
                    Eigen::Matrix<bool, Eigen::Dynamic, 1>& given) {
  const auto n = static_cast<Eigen::Index>(ctx.dofs.size());
  values = Eigen::VectorXd::Zero(n);
  given = Eigen::Matrix<bool, Eigen::Dynamic, 1>::Constant(n, false);
  YAML::Node m = r.child(key);
  if (!m.IsDefined()) {
    r.error("", "missing required key `" + key + "` (a map of joint name to value)");
    return false;
  }
  if (!m.IsMap()) {
    r.error(key, "expected a map of joint name to value");
    return false;
  }
  bool ok = true;
  for (auto it = m.begin(); it != m.end(); ++it) {
    const std::string joint = it->first.as<std::string>("");
    const int d = ctx.hand.dof_index(joint);
    Eigen::Index slot = -1;
    for (std::size_t i = 0; i < ctx.dofs.size(); ++i)
      if (ctx.dofs[i] == d) slot = static_cast<Eigen::Index>(i);
    const SourceLoc loc = loc_of(it->first, r.file());
    if (slot < 0) {
      std::string owned;
      for (int q : ctx.dofs) owned += (owned.empty() ? "" : ", ") + ctx.hand.dof_joint(q).name;
      r.diags().error(loc, r.child_path(key) + "." + joint,
                      "joint `" + joint + "` is not driven by this phase's fingers (its joints: " +
                          (owned.empty() ? std::string("none") : owned) + ")");
      ok = false;
      continue;
    }
    const std::optional<double> v = r.number_at(it->second, r.child_path(key) + "." + joint, "a number");
    if (!v) {
      ok = false;
      continue;
    }
    values[slot] = *v;
    given[slot] = true;
  }
  return ok;
}

}  // namespace

void register_trajectories(Registry& r) {
  r.add_trajectory("hold", {[](YamlReader& rd, const BuildContext&) -> std::unique_ptr<Trajectory> {
                              return std::make_unique<Hold>(rd.number("duration_s", -1.0, time_range()));
                            },
                            "keep the setpoint. params: duration_s (optional: done after it)",
                            Manifest{{param::number("duration_s", "s", time_range(), "none", "done after it (none: never)")}}});
  r.add_trajectory("min_jerk",
                   {[](YamlReader& rd, const BuildContext& ctx) -> std::unique_ptr<Trajectory> {
                      const double T = rd.required_number("duration_s", duration_range());
                      Eigen::VectorXd target;
                      Eigen::Matrix<bool, Eigen::Dynamic, 1> given;
                      if (!read_joint_map(rd, "target", ctx, target, given)) return nullptr;
                      return std::make_unique<MinJerk>(T > 0 ? T : 1.0, target, given);
                    },
                    "minimum-jerk motion to joint targets. params: duration_s, target {joint: value}",
                    Manifest{{param::required_number("duration_s", "s", duration_range(), "the motion's duration"),
                              param::required_value("target", "map: joint -> value", "rad or m",
                                                    "a map of joint name to value", "the joints' targets")}}});
  r.add_trajectory("constant_velocity",
                   {[](YamlReader& rd, const BuildContext& ctx) -> std::unique_ptr<Trajectory> {
                      Eigen::VectorXd v;
                      Eigen::Matrix<bool, Eigen::Dynamic, 1> given;
                      if (!read_joint_map(rd, "velocity", ctx, v, given)) return nullptr;
                      return std::make_unique<ConstantVelocity>(v, rd.number("duration_s", -1.0, time_range()));
                    },
                    "constant joint velocity. params: velocity {joint: rate}, duration_s (optional)",
                    Manifest{{param::required_value("velocity", "map: joint -> rate", "rad/s or m/s",
                                                    "a map of joint name to value", "the joints' rates"),
                              param::number("duration_s", "s", time_range(), "none", "done after it (none: never)")}}});
}

}  // namespace dexphase::control::builtin
