// Alert and startup actions for fingertip and object setpoints (the paper's Figure 2 and
// Figure 5 transitions). They take the setpoint as the phase holds it and keep its
// position continuous.
#include <cmath>

#include "model/cartesian_space.hpp"

namespace dexphase::control::builtin {
namespace {

constexpr double kTinySpeed = 1e-9;  // m/s: below this a setpoint is not moving
constexpr double kTinyGap = 1e-9;    // m

// The 3-vector blocks of a Cartesian setpoint: one per finger, or the object position
// (its orientation coordinates, when present, are not a block: they hold).
int blocks_of(const SetpointSpace& s) { return s.kind == SetpointSpace::Kind::kTips ? s.fingers : 1; }

// Alert: go on along the setpoint's current direction of motion at a constant speed,
// reached after a linear velocity blend of `blend_s` (0: at once). Position is integrated
// from where the setpoint was, so it never steps.
//   v(tau) = v0 + (v1 - v0) min(tau / blend_s, 1),  x(tau) = x0 + int_0^tau v,  tau = t + dt
class ApproachVelocity final : public SetpointAction {
 public:
  ApproachVelocity(const SetpointSpace& s, double speed, double blend_s, std::optional<Eigen::Vector3d> dir)
      : space_(s), speed_(speed), blend_s_(blend_s), dir_(dir), x0_(Eigen::VectorXd::Zero(s.motion)),
        v0_(Eigen::VectorXd::Zero(s.motion)), v1_(Eigen::VectorXd::Zero(s.motion)) {}

  void start(const DataManager&, const Setpoint& current) override {
    x0_ = current.x;
    v0_ = current.xd;
    v1_.setZero();
    for (int b = 0; b < blocks_of(space_); ++b) {
      const Eigen::Vector3d v = v0_.segment<3>(3 * b);
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      if (v.norm() > kTinySpeed) {
        d = v.normalized();
      } else if (dir_) {
        d = *dir_;
      }
      v1_.segment<3>(3 * b) = speed_ * d;
    }
  }

  bool update(const DataManager& dm, double t_s, Setpoint& sp) override {
    // the first update continues from the previous tick's setpoint: one period ahead
    const double tau = t_s + dm.dt_s();
    const double b = blend_s_;
    if (b > 0.0 && tau < b) {
      sp.x = x0_ + v0_ * tau + (v1_ - v0_) * (tau * tau / (2.0 * b));
      sp.xd = v0_ + (v1_ - v0_) * (tau / b);
      sp.xdd = (v1_ - v0_) / b;
    } else {
      sp.x = x0_ + v0_ * tau + (v1_ - v0_) * (tau - 0.5 * b);
      sp.xd = v1_;
      sp.xdd.setZero();
    }
    return true;
  }

 private:
  SetpointSpace space_;
  double speed_, blend_s_;
  std::optional<Eigen::Vector3d> dir_;
  Eigen::VectorXd x0_, v0_, v1_;
};

// Startup: halt the setpoint inside the object. Each block's goal is the measured contact
// point (tip position, or the object frame's position) advanced along the push direction
// d by force_n / k, k the stiffness along d (d^T K d from the law's gains unless given),
// so that the impedance force settles at force_n; the setpoint moves there from where it
// was along a minimum-jerk profile in duration_s. Orientation coordinates hold.
class HaltInside final : public SetpointAction {
 public:
  enum class Direction { kAuto, kMotion, kFixed };
  HaltInside(const SetpointSpace& s, std::vector<int> fingers, double duration_s, double force_n,
             std::optional<double> stiffness, Direction mode, const Eigen::Vector3d& dir, double threshold_n)
      : space_(s), fingers_(std::move(fingers)), T_(duration_s), force_n_(force_n), stiffness_(stiffness),
        mode_(mode), dir_(dir), threshold_n_(threshold_n), s0_(Eigen::VectorXd::Zero(s.motion)),
        goal_(Eigen::VectorXd::Zero(s.motion)) {}

  void start(const DataManager& dm, const Setpoint& current) override {
    s0_ = current.x;
    goal_ = current.x;
    for (int b = 0; b < blocks_of(space_); ++b) {
      const Eigen::Vector3d contact = contact_point(dm, b);
      const Eigen::Vector3d d = direction(dm, current, b, contact);
      const Eigen::Vector3d kp = current.kp.segment<3>(3 * b);
      const double k = stiffness_ ? *stiffness_ : d.dot(kp.cwiseProduct(d));
      if (d.squaredNorm() > 0.0 && k > 0.0) goal_.segment<3>(3 * b) = contact + d * (force_n_ / k);
    }
  }

  bool update(const DataManager&, double t_s, Setpoint& sp) override {
    if (t_s >= T_) {
      sp.x = goal_;
      sp.xd.setZero();
      sp.xdd.setZero();
      return false;
    }
    const MinJerkProfile m = min_jerk_profile(t_s / T_);
    sp.x = s0_ + m.s * (goal_ - s0_);
    sp.xd = (m.ds / T_) * (goal_ - s0_);
    sp.xdd = (m.dds / (T_ * T_)) * (goal_ - s0_);
    return true;
  }
  double duration_s() const override { return T_; }

 private:
  Eigen::Vector3d contact_point(const DataManager& dm, int b) const {
    if (space_.kind == SetpointSpace::Kind::kTips) return dm.tip_position_B(fingers_[static_cast<std::size_t>(b)]);
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int f : fingers_) c += dm.tip_position_B(f);
    return c / static_cast<double>(fingers_.size());
  }

  // the velocity a Cartesian or object law commanded on the tick before (zero if none)
  Eigen::Vector3d commanded_velocity(const DataManager& dm, int b) const {
    const CommandContext& cc = dm.command_context();
    if (space_.kind == SetpointSpace::Kind::kObject)
      return CommandContext::fresh(cc.object_tick, dm.tick_count()) ? cc.object_velocity_B : Eigen::Vector3d::Zero();
    const auto f = static_cast<std::size_t>(fingers_[static_cast<std::size_t>(b)]);
    if (f < cc.tip_tick.size() && CommandContext::fresh(cc.tip_tick[f], dm.tick_count()))
      return cc.tip_velocity_B.col(static_cast<Eigen::Index>(f));
    return Eigen::Vector3d::Zero();
  }

  // the way the setpoint goes into the object
  Eigen::Vector3d direction(const DataManager& dm, const Setpoint& current, int b, const Eigen::Vector3d& contact) const {
    if (mode_ == Direction::kFixed) return dir_;
    if (mode_ == Direction::kAuto && space_.kind == SetpointSpace::Kind::kTips) {
      // the contact normal: against the force the object exerts on the tip
      const Eigen::Vector3d f = dm.tip_force_B(fingers_[static_cast<std::size_t>(b)]);
      if (f.norm() >= threshold_n_) return -f.normalized();
    }
    // the setpoint's motion; on entry (the phase zeroes it) the motion the last law commanded
    const Eigen::Vector3d v = current.xd.segment<3>(3 * b);
    if (v.norm() > kTinySpeed) return v.normalized();
    const Eigen::Vector3d commanded = commanded_velocity(dm, b);
    if (commanded.norm() > kTinySpeed) return commanded.normalized();
    const Eigen::Vector3d gap = current.x.segment<3>(3 * b) - contact;
    if (gap.norm() > kTinyGap) return gap.normalized();
    if (space_.kind == SetpointSpace::Kind::kObject && dm.gravity_B().norm() > 0.0) return dm.gravity_B().normalized();
    return Eigen::Vector3d::Zero();
  }

  SetpointSpace space_;
  std::vector<int> fingers_;
  double T_, force_n_;
  std::optional<double> stiffness_;
  Direction mode_;
  Eigen::Vector3d dir_;
  double threshold_n_;
  Eigen::VectorXd s0_, goal_;
};

// Startup: ramp the force setpoint from `from` (default: as the phase entered) to `to`
// in duration_s, linearly or along the minimum-jerk profile; motion holds.
class ForceRampStartup final : public SetpointAction {
 public:
  ForceRampStartup(double duration_s, std::optional<Eigen::VectorXd> from, Eigen::VectorXd to, bool smooth)
      : T_(duration_s), from_(std::move(from)), to_(std::move(to)), smooth_(smooth),
        f0_(Eigen::VectorXd::Zero(to_.size())) {}
  void start(const DataManager&, const Setpoint& current) override { f0_ = from_ ? *from_ : current.f; }
  bool update(const DataManager&, double t_s, Setpoint& sp) override {
    sp.xd.setZero();
    sp.xdd.setZero();
    if (t_s >= T_) {
      sp.f = to_;
      return false;
    }
    const double u = t_s / T_;
    sp.f = f0_ + (smooth_ ? min_jerk_profile(u).s : u) * (to_ - f0_);
    return true;
  }
  double duration_s() const override { return T_; }

 private:
  double T_;
  std::optional<Eigen::VectorXd> from_;
  Eigen::VectorXd to_;
  bool smooth_;
  Eigen::VectorXd f0_;
};

std::unique_ptr<SetpointAction> make_approach_velocity(YamlReader& rd, const BuildContext& ctx) {
  const SetpointSpace s = space_of(ctx);
  const double speed = rd.required_number("speed_m_per_s", Range::positive_only());
  const double blend = rd.number("blend_s", 0.0, time_range());
  std::optional<Eigen::Vector3d> dir;
  if (rd.has("direction")) {
    const Eigen::Vector3d d = rd.vec3("direction", Eigen::Vector3d::Zero());
    if (d.norm() <= 0.0) {
      if (rd.node()["direction"].IsSequence() && rd.node()["direction"].size() == 3)
        rd.error("direction", "the direction must not be zero");
      return nullptr;
    }
    dir = d.normalized();
  } else {
    rd.accept("direction");
  }
  if (!require_space(rd, s, true, true, "approach_velocity")) return nullptr;
  return std::make_unique<ApproachVelocity>(s, speed, blend, dir);
}

std::unique_ptr<SetpointAction> make_halt_inside(YamlReader& rd, const BuildContext& ctx) {
  const SetpointSpace s = space_of(ctx);
  const double T = rd.required_number("duration_s", duration_range());
  const double force = rd.required_number("force_n", Range::at_least(0.0));
  const std::optional<double> k = rd.optional_number("stiffness", Range::positive_only());
  const double threshold = rd.number("threshold_n", 0.05, Range::positive_only());
  HaltInside::Direction mode = HaltInside::Direction::kAuto;
  Eigen::Vector3d dir = Eigen::Vector3d::Zero();
  if (rd.has("direction") && rd.node()["direction"].IsSequence()) {
    dir = rd.vec3("direction", Eigen::Vector3d::Zero());
    if (dir.norm() <= 0.0) {
      if (rd.node()["direction"].size() == 3) rd.error("direction", "the direction must not be zero");
      return nullptr;
    }
    dir.normalize();
    mode = HaltInside::Direction::kFixed;
  } else {
    mode = rd.choice("direction", {"auto", "motion"}, "auto") == "motion" ? HaltInside::Direction::kMotion
                                                                         : HaltInside::Direction::kAuto;
  }
  if (!require_space(rd, s, true, true, "halt_inside")) return nullptr;
  if (s.force_law) {
    rd.error("", "halt_inside moves an impedance setpoint; a normal_force phase ramps its force with the "
                 "`force_ramp` startup instead");
    return nullptr;
  }
  return std::make_unique<HaltInside>(s, ctx.fingers, T > 0 ? T : 1.0, force, k, mode, dir, threshold);
}

std::unique_ptr<SetpointAction> make_force_ramp_startup(YamlReader& rd, const BuildContext& ctx) {
  if (!require_force(rd, ctx, "force_ramp")) return nullptr;
  const double T = rd.required_number("duration_s", duration_range());
  auto from = read_force_values(rd, "from_n", ctx.law_force_size);
  auto to = read_force_values(rd, "to_n", ctx.law_force_size);
  const bool smooth = rd.choice("profile", {"linear", "smooth"}, "linear") == "smooth";
  if (!to) {
    if (!rd.has("to_n")) rd.error("", "missing required key `to_n` (N)");
    return nullptr;
  }
  return std::make_unique<ForceRampStartup>(T > 0 ? T : 1.0, from, *to, smooth);
}

}  // namespace

void register_cartesian_actions(Registry& r) {
  r.add_alert_action("approach_velocity",
                     {make_approach_velocity,
                      "go on along the setpoint's direction of motion at a constant speed, position continuous. "
                      "fingertip or object setpoints. params: speed_m_per_s (m/s), blend_s (s, default 0), "
                      "direction ([x, y, z] in B, used when the setpoint is not moving)",
                      Manifest{{param::required_number("speed_m_per_s", "m/s", Range::positive_only(), "the speed"),
                                param::number("blend_s", "s", time_range(), "0", "blend from the current velocity"),
                                param::value("direction", "[x, y, z]", "", "none",
                                             "in B, used when the setpoint is not moving; not zero")}}});
  r.add_startup_action("halt_inside",
                       {make_halt_inside,
                        "halt the setpoint inside the object: move it to the contact point advanced by force_n / "
                        "stiffness along the push direction in duration_s (minimum jerk). fingertip impedance or "
                        "object setpoints. params: duration_s (s), force_n (N), stiffness (N/m, default: the law's "
                        "along the direction), direction (auto | motion | [x, y, z]; default auto: the contact "
                        "normal when the tip force exceeds threshold_n, else the motion), threshold_n (N, default "
                        "0.05)",
                        Manifest{{param::required_number("duration_s", "s", duration_range(), "the halt's duration"),
                                  param::required_number("force_n", "N", Range::at_least(0.0), "the force to press with"),
                                  param::number("stiffness", "N/m", Range::positive_only(), "the law's",
                                                "along the direction"),
                                  param::value("direction", "auto, motion or [x, y, z]", "", "auto",
                                               "auto: the contact normal past threshold_n, else the motion"),
                                  param::number("threshold_n", "N", Range::positive_only(), "0.05",
                                                "the tip force from which `auto` uses the contact normal")}}});
  r.add_startup_action("force_ramp",
                       {make_force_ramp_startup,
                        "ramp the force setpoint, motion held. params: duration_s (s), to_n (N; one number or one "
                        "per force entry), from_n (default: the force on entry), profile (linear | smooth)",
                        Manifest{{param::required_number("duration_s", "s", duration_range(), "the ramp's duration"),
                                  param::required_value("to_n", "number or one per force entry", "N", "N",
                                                        "the final force"),
                                  param::value("from_n", "number or one per force entry", "N", "the force on entry",
                                               "the initial force"),
                                  param::choice("profile", {"linear", "smooth"}, "linear", "the ramp's shape")}}});
}

}  // namespace dexphase::control::builtin
