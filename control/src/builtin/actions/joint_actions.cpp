// dexphase's own alert and startup actions. They take over the setpoint from the phase's
// trajectory and keep it continuous: position is never stepped.
#include <algorithm>

#include "builtin/builtins.hpp"
#include "dexphase/control/core/data_manager.hpp"

namespace dexphase::control::builtin {
namespace {

// Alert: go on along the current motion direction at `factor` times the current
// setpoint velocity (a constant-velocity approach, as in the paper's Figure 2).
class SlowDown final : public SetpointAction {
 public:
  SlowDown(double factor, int n) : factor_(factor), v_(n) {}
  void start(const DataManager&, const Setpoint& current) override { v_ = current.xd * factor_; }
  bool update(const DataManager& dm, double, Setpoint& sp) override {
    sp.x += v_ * dm.dt_s();
    sp.xd = v_;
    sp.xdd.setZero();
    return true;
  }

 private:
  double factor_;
  Eigen::VectorXd v_;
};

// Alert: stop the setpoint where it is.
class Stop final : public SetpointAction {
 public:
  void start(const DataManager&, const Setpoint&) override {}
  bool update(const DataManager&, double, Setpoint& sp) override {
    sp.xd.setZero();
    sp.xdd.setZero();
    return true;
  }
};

// Startup: hold the setpoint where the previous phase left it for `duration_s`.
class HoldStartup final : public SetpointAction {
 public:
  explicit HoldStartup(double duration_s) : duration_s_(duration_s) {}
  void start(const DataManager&, const Setpoint&) override {}
  bool update(const DataManager&, double t_s, Setpoint& sp) override {
    sp.xd.setZero();
    sp.xdd.setZero();
    return t_s < duration_s_;
  }
  double duration_s() const override { return duration_s_; }

 private:
  double duration_s_;
};

// Startup: hold the setpoint and ramp the gains from `from` x nominal to nominal.
class GainRamp final : public SetpointAction {
 public:
  GainRamp(double duration_s, double from, int n) : duration_s_(duration_s), from_(from), kp_(n), kd_(n) {}
  void start(const DataManager&, const Setpoint& current) override {
    kp_ = current.kp;
    kd_ = current.kd;
  }
  bool update(const DataManager&, double t_s, Setpoint& sp) override {
    const double s = std::clamp(t_s / duration_s_, 0.0, 1.0);
    const double scale = from_ + (1.0 - from_) * s;
    sp.kp = kp_ * scale;
    sp.kd = kd_ * scale;
    sp.xd.setZero();
    sp.xdd.setZero();
    return t_s < duration_s_;
  }
  double duration_s() const override { return duration_s_; }

 private:
  double duration_s_, from_;
  Eigen::VectorXd kp_, kd_;
};

}  // namespace

void register_actions(Registry& r) {
  r.add_alert_action("slow_down",
                     {[](YamlReader& rd, const BuildContext& ctx) -> std::unique_ptr<SetpointAction> {
                        const double f = rd.number("factor", 0.2, Range::between(0.0, 1.0));
                        return std::make_unique<SlowDown>(f, ctx.law_motion_size);
                      },
                      "continue at `factor` x the current setpoint velocity. params: factor (0..1, default 0.2)",
                      Manifest{{param::number("factor", "", Range::between(0.0, 1.0), "0.2", "x the setpoint velocity")}}});
  r.add_alert_action("stop", {[](YamlReader&, const BuildContext&) -> std::unique_ptr<SetpointAction> {
                                return std::make_unique<Stop>();
                              },
                              "stop the setpoint where it is", Manifest{}});
  r.add_startup_action("hold",
                       {[](YamlReader& rd, const BuildContext&) -> std::unique_ptr<SetpointAction> {
                          return std::make_unique<HoldStartup>(rd.required_number("duration_s", time_range()));
                        },
                        "hold the setpoint for duration_s. params: duration_s",
                        Manifest{{param::required_number("duration_s", "s", time_range(), "how long")}}});
  r.add_startup_action("gain_ramp",
                       {[](YamlReader& rd, const BuildContext& ctx) -> std::unique_ptr<SetpointAction> {
                          const double T = rd.required_number("duration_s", duration_range());
                          const double from = rd.number("from", 0.1, Range::between(0.0, 1.0));
                          return std::make_unique<GainRamp>(T > 0 ? T : 1.0, from, ctx.law_motion_size);
                        },
                        "hold the setpoint and ramp gains from `from` x nominal. params: duration_s, from",
                        Manifest{{param::required_number("duration_s", "s", duration_range(), "the ramp's duration"),
                                  param::number("from", "", Range::between(0.0, 1.0), "0.1", "the first gains, x nominal")}}});
}

}  // namespace dexphase::control::builtin
