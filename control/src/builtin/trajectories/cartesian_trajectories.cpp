// Trajectories in Cartesian setpoint spaces (fingertips in B, or the object) and force
// ramps, each with an optional gain schedule (cartesian_space.hpp). They start from the
// setpoint they are given, so a phase shift never steps the setpoint.
#include <cmath>

#include "model/cartesian_space.hpp"

namespace dexphase::control::builtin {
namespace {

// Minimum-jerk motion from the start setpoint to a goal in `duration_s`: position,
// velocity and acceleration are continuous, velocity and acceleration zero at both ends.
// Coordinates not given keep their start value.
class MinJerkMotion final : public Trajectory {
 public:
  MinJerkMotion(double duration_s, bool offset, Eigen::VectorXd goal, std::vector<bool> given, GainSchedule gains)
      : T_(duration_s), offset_(offset), spec_(std::move(goal)), given_(std::move(given)), gains_(std::move(gains)),
        x0_(Eigen::VectorXd::Zero(spec_.size())), d_(Eigen::VectorXd::Zero(spec_.size())) {}
  void start(const DataManager&, const Setpoint& from) override {
    x0_ = from.x;
    for (Eigen::Index i = 0; i < d_.size(); ++i) {
      const bool g = given_[static_cast<std::size_t>(i)];
      d_[i] = !g ? 0.0 : (offset_ ? spec_[i] : spec_[i] - x0_[i]);
    }
    gains_.start(from);
  }
  void sample(double t_s, Setpoint& sp) override {
    if (t_s >= T_) {
      // exactly the goal at and after the end
      sp.x = x0_ + d_;
      sp.xd.setZero();
      sp.xdd.setZero();
    } else {
      const MinJerkProfile m = min_jerk_profile(t_s / T_);
      sp.x = x0_ + m.s * d_;
      sp.xd = (m.ds / T_) * d_;
      sp.xdd = (m.dds / (T_ * T_)) * d_;
    }
    gains_.apply(t_s, sp);
  }
  bool done(double t_s) const override { return t_s >= T_; }

 private:
  double T_;
  bool offset_;
  Eigen::VectorXd spec_;
  std::vector<bool> given_;
  GainSchedule gains_;
  Eigen::VectorXd x0_, d_;
};

// Constant velocity from the start setpoint (done after `duration_s` when given).
class ConstantVelocityMotion final : public Trajectory {
 public:
  ConstantVelocityMotion(Eigen::VectorXd v, double duration_s, GainSchedule gains)
      : v_(std::move(v)), T_(duration_s), gains_(std::move(gains)), x0_(Eigen::VectorXd::Zero(v_.size())) {}
  void start(const DataManager&, const Setpoint& from) override {
    x0_ = from.x;
    gains_.start(from);
  }
  void sample(double t_s, Setpoint& sp) override {
    const bool over = T_ >= 0.0 && t_s >= T_;
    sp.x = x0_ + v_ * (over ? T_ : t_s);
    if (over) {
      sp.xd.setZero();
    } else {
      sp.xd = v_;
    }
    sp.xdd.setZero();
    gains_.apply(t_s, sp);
  }
  bool done(double t_s) const override { return T_ >= 0.0 && t_s >= T_; }

 private:
  Eigen::VectorXd v_;
  double T_;
  GainSchedule gains_;
  Eigen::VectorXd x0_;
};

// Ramp the desired force from `from` (default: the setpoint's force at the start) to
// `to` in `duration_s`, linearly or with the minimum-jerk profile; the motion holds.
class ForceRampTrajectory final : public Trajectory {
 public:
  ForceRampTrajectory(double duration_s, std::optional<Eigen::VectorXd> from, Eigen::VectorXd to, bool smooth,
                      GainSchedule gains)
      : T_(duration_s), from_(std::move(from)), to_(std::move(to)), smooth_(smooth), gains_(std::move(gains)),
        f0_(Eigen::VectorXd::Zero(to_.size())) {}
  void start(const DataManager&, const Setpoint& from) override {
    f0_ = from_ ? *from_ : from.f;
    gains_.start(from);
  }
  void sample(double t_s, Setpoint& sp) override {
    const double u = std::clamp(t_s / T_, 0.0, 1.0);
    const double s = smooth_ ? min_jerk_profile(u).s : u;
    sp.f = f0_ + s * (to_ - f0_);
    if (t_s >= T_) sp.f = to_;
    sp.xd.setZero();
    sp.xdd.setZero();
    gains_.apply(t_s, sp);
  }
  bool done(double t_s) const override { return t_s >= T_; }

 private:
  double T_;
  std::optional<Eigen::VectorXd> from_;
  Eigen::VectorXd to_;
  bool smooth_;
  GainSchedule gains_;
  Eigen::VectorXd f0_;
};

// Hold the setpoint while the gain schedule runs (any law).
class HoldWithGains final : public Trajectory {
 public:
  HoldWithGains(double duration_s, GainSchedule gains) : T_(duration_s), gains_(std::move(gains)) {}
  void start(const DataManager&, const Setpoint& from) override { gains_.start(from); }
  void sample(double t_s, Setpoint& sp) override {
    sp.xd.setZero();
    sp.xdd.setZero();
    gains_.apply(t_s, sp);
  }
  bool done(double t_s) const override { return T_ >= 0.0 && t_s >= T_; }

 private:
  double T_;
  GainSchedule gains_;
};

double read_duration(YamlReader& rd) {
  const double T = rd.required_number("duration_s", duration_range());
  return T > 0.0 ? T : 1.0;
}

// A per-finger tip vector given as {finger: [x, y, z]} (key `map_key`) into a 3-per-finger
// vector; returns false on errors.
bool read_tip_vectors(YamlReader& rd, const std::string& key, const BuildContext& ctx, Eigen::VectorXd& out,
                      std::vector<bool>& given_coords, bool allow_plain_vector) {
  const auto n = static_cast<Eigen::Index>(ctx.fingers.size());
  out = Eigen::VectorXd::Zero(3 * n);
  given_coords.assign(static_cast<std::size_t>(3 * n), false);
  if (allow_plain_vector && rd.node()[key].IsSequence()) {
    // one vector for every finger of the phase
    const auto v = rd.numbers(key, 3);
    if (v.size() != 3) return false;
    for (Eigen::Index i = 0; i < 3 * n; ++i) {
      out[i] = v[static_cast<std::size_t>(i % 3)];
      given_coords[static_cast<std::size_t>(i)] = true;
    }
    return true;
  }
  Points3 values;
  std::vector<bool> given;
  if (!read_finger_map(rd, key, ctx, values, given)) return false;
  for (Eigen::Index i = 0; i < n; ++i) {
    out.segment<3>(3 * i) = values.col(i);
    for (int k = 0; k < 3; ++k) given_coords[static_cast<std::size_t>(3 * i + k)] = given[static_cast<std::size_t>(i)];
  }
  return true;
}

// Exactly one of `a` and `b`; the error names both.
int one_of(YamlReader& rd, const std::string& a, const std::string& b) {
  const bool ha = rd.has(a), hb = rd.has(b);
  if (ha == hb) {
    rd.error("", ha ? "give either `" + a + "` or `" + b + "`, not both" : "missing `" + a + "` or `" + b + "`");
    rd.accept(a);
    rd.accept(b);
    return -1;
  }
  return ha ? 0 : 1;
}

std::unique_ptr<Trajectory> make_min_jerk_tip(YamlReader& rd, const BuildContext& ctx) {
  const SetpointSpace s = space_of(ctx);
  if (!require_space(rd, s, true, false, "min_jerk_tip")) return nullptr;
  const double T = read_duration(rd);
  const int which = one_of(rd, "target", "offset");
  GainSchedule gains;
  gains.read(rd, s.motion);
  if (which < 0) return nullptr;
  Eigen::VectorXd goal;
  std::vector<bool> given;
  if (!read_tip_vectors(rd, which == 0 ? "target" : "offset", ctx, goal, given, which == 1)) return nullptr;
  return std::make_unique<MinJerkMotion>(T, which == 1, goal, given, std::move(gains));
}

std::unique_ptr<Trajectory> make_object_min_jerk(YamlReader& rd, const BuildContext& ctx) {
  const SetpointSpace s = space_of(ctx);
  if (!require_space(rd, s, false, true, "object_min_jerk")) return nullptr;
  const double T = read_duration(rd);
  const int which = one_of(rd, "target", "offset");
  GainSchedule gains;
  gains.read(rd, s.motion);
  if (which < 0) return nullptr;
  const auto v = rd.numbers(which == 0 ? "target" : "offset", 3);
  if (v.size() != 3) return nullptr;
  Eigen::VectorXd goal = Eigen::VectorXd::Zero(s.motion);
  std::vector<bool> given(static_cast<std::size_t>(s.motion), false);
  for (int i = 0; i < 3; ++i) {
    goal[i] = v[static_cast<std::size_t>(i)];
    given[static_cast<std::size_t>(i)] = true;
  }
  return std::make_unique<MinJerkMotion>(T, which == 1, goal, given, std::move(gains));
}

std::unique_ptr<Trajectory> make_constant_velocity(YamlReader& rd, const BuildContext& ctx, bool object) {
  const SetpointSpace s = space_of(ctx);
  if (!require_space(rd, s, !object, object, object ? "object_constant_velocity" : "constant_velocity_tip"))
    return nullptr;
  const double T = rd.number("duration_s", -1.0, duration_range());
  GainSchedule gains;
  gains.read(rd, s.motion);
  Eigen::VectorXd v = Eigen::VectorXd::Zero(s.motion);
  if (!rd.has("velocity")) {
    rd.error("", "missing required key `velocity` (m/s, [vx, vy, vz]" + std::string(object ? "" : " or {finger: [vx, vy, vz]}") + ")");
    rd.accept("velocity");
    return nullptr;
  }
  if (object) {
    const auto vv = rd.numbers("velocity", 3);
    if (vv.size() != 3) return nullptr;
    for (int i = 0; i < 3; ++i) v[i] = vv[static_cast<std::size_t>(i)];
  } else {
    std::vector<bool> given;
    if (!read_tip_vectors(rd, "velocity", ctx, v, given, true)) return nullptr;
  }
  return std::make_unique<ConstantVelocityMotion>(v, T, std::move(gains));
}

}  // namespace

// A force value given as one number for every entry of the law's force setpoint or as a
// list of force_size numbers. Used by the force_ramp trajectory and startup action.
std::optional<Eigen::VectorXd> read_force_values(YamlReader& rd, const std::string& key, int force_size) {
  if (!rd.has(key)) {
    rd.accept(key);
    return std::nullopt;
  }
  if (rd.node()[key].IsSequence()) {
    const auto v = rd.numbers(key, static_cast<std::size_t>(force_size));
    if (v.size() != static_cast<std::size_t>(force_size)) return std::nullopt;
    Eigen::VectorXd out(force_size);
    for (int i = 0; i < force_size; ++i) out[i] = v[static_cast<std::size_t>(i)];
    return out;
  }
  return Eigen::VectorXd::Constant(force_size, rd.number(key, 0.0));
}

bool require_force(YamlReader& rd, const BuildContext& ctx, const std::string& what) {
  if (ctx.law_force_size > 0) return true;
  const std::string law = ctx.phase && ctx.phase->law.present() ? "`" + ctx.phase->law.type + "`" : std::string("none");
  rd.error("", what + " ramps the law's force setpoint, and this phase's law (" + law +
                   ") has none; use normal_force, object_impedance or cartesian_impedance");
  accept_all(rd);
  return false;
}

namespace {

std::unique_ptr<Trajectory> make_force_ramp(YamlReader& rd, const BuildContext& ctx) {
  if (!require_force(rd, ctx, "force_ramp")) return nullptr;
  const double T = read_duration(rd);
  auto from = read_force_values(rd, "from_n", ctx.law_force_size);
  auto to = read_force_values(rd, "to_n", ctx.law_force_size);
  const bool smooth = rd.choice("profile", {"linear", "smooth"}, "linear") == "smooth";
  GainSchedule gains;
  gains.read(rd, ctx.law_motion_size);
  if (!to) {
    if (!rd.has("to_n")) rd.error("", "missing required key `to_n` (N)");
    return nullptr;
  }
  return std::make_unique<ForceRampTrajectory>(T, from, *to, smooth, std::move(gains));
}

}  // namespace

void register_cartesian_trajectories(Registry& r) {
  r.add_trajectory("min_jerk_tip",
                   {make_min_jerk_tip,
                    "minimum-jerk fingertip motion in B. params: duration_s (s), target {finger: [x, y, z]} (m, "
                    "absolute) or offset {finger: [dx, dy, dz]} or [dx, dy, dz] (m, from the start), gain_schedule",
                    Manifest{{param::required_number("duration_s", "s", duration_range(), "the motion's duration"),
                              param::value("target", "{finger: [x, y, z]}", "m", "none", "absolute targets (or `offset`)"),
                              param::value("offset", "{finger: [dx, dy, dz]} or [dx, dy, dz]", "m", "none",
                                           "from the start (or `target`)"),
                              param::value("gain_schedule", "list of {t, scale}", "", "none", "gain scale over time (s, x nominal)")}}});
  r.add_trajectory("object_min_jerk",
                   {make_object_min_jerk,
                    "minimum-jerk object motion in B (orientation held). params: duration_s (s), target [x, y, z] "
                    "or offset [dx, dy, dz] (m), gain_schedule",
                    Manifest{{param::required_number("duration_s", "s", duration_range(), "the motion's duration"),
                              param::value("target", "[x, y, z]", "m", "none", "absolute target (or `offset`)"),
                              param::value("offset", "[dx, dy, dz]", "m", "none", "from the start (or `target`)"),
                              param::value("gain_schedule", "list of {t, scale}", "", "none", "gain scale over time (s, x nominal)")}}});
  r.add_trajectory("constant_velocity_tip",
                   {[](YamlReader& rd, const BuildContext& ctx) { return make_constant_velocity(rd, ctx, false); },
                    "constant fingertip velocity. params: velocity ([vx, vy, vz] for every finger or {finger: [vx, "
                    "vy, vz]}, m/s), duration_s (optional), gain_schedule",
                    Manifest{{param::required_value("velocity", "[vx, vy, vz] or {finger: [vx, vy, vz]}", "m/s",
                                                    "m/s, [vx, vy, vz] or {finger: [vx, vy, vz]}", "the tips' velocity"),
                              param::number("duration_s", "s", duration_range(), "none", "done after it (none: never)"),
                              param::value("gain_schedule", "list of {t, scale}", "", "none", "gain scale over time (s, x nominal)")}}});
  r.add_trajectory("object_constant_velocity",
                   {[](YamlReader& rd, const BuildContext& ctx) { return make_constant_velocity(rd, ctx, true); },
                    "constant object velocity. params: velocity [vx, vy, vz] (m/s), duration_s (optional), "
                    "gain_schedule",
                    Manifest{{param::required_value("velocity", "[vx, vy, vz]", "m/s", "m/s, [vx, vy, vz]",
                                                    "the object's velocity"),
                              param::number("duration_s", "s", duration_range(), "none", "done after it (none: never)"),
                              param::value("gain_schedule", "list of {t, scale}", "", "none", "gain scale over time (s, x nominal)")}}});
  r.add_trajectory("force_ramp",
                   {make_force_ramp,
                    "ramp the force setpoint, motion held. params: to_n (N; one number or one per force entry), "
                    "from_n (default: the force at the start), duration_s, profile (linear | smooth), gain_schedule",
                    Manifest{{param::required_value("to_n", "number or one per force entry", "N", "N", "the final force"),
                              param::value("from_n", "number or one per force entry", "N", "the force at the start",
                                           "the initial force"),
                              param::required_number("duration_s", "s", duration_range(), "the motion's duration"),
                              param::choice("profile", {"linear", "smooth"}, "linear", "the ramp's shape"),
                              param::value("gain_schedule", "list of {t, scale}", "", "none", "gain scale over time (s, x nominal)")}}});
  r.add_trajectory("hold_with_gains",
                   {[](YamlReader& rd, const BuildContext& ctx) -> std::unique_ptr<Trajectory> {
                      const double T = rd.number("duration_s", -1.0, duration_range());
                      GainSchedule gains;
                      gains.read(rd, ctx.law_motion_size);
                      if (gains.empty() && !rd.has("gain_schedule"))
                        rd.error("", "missing required key `gain_schedule` (a list of {t, scale})");
                      return std::make_unique<HoldWithGains>(T, std::move(gains));
                    },
                    "hold the setpoint (any law) while gains follow gain_schedule. params: gain_schedule, "
                    "duration_s (optional)",
                    Manifest{{param::required_value("gain_schedule", "list of {t, scale}", "", "a list of {t, scale}",
                                                    "gain scale over time (s, x nominal)"),
                              param::number("duration_s", "s", duration_range(), "none", "done after it (none: never)")}}});
}

}  // namespace dexphase::control::builtin
