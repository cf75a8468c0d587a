#include "model/cartesian_space.hpp"

#include <algorithm>
#include <sstream>

namespace dexphase::control::builtin {

SetpointSpace space_of(const BuildContext& ctx) {
  SetpointSpace s;
  s.fingers = static_cast<int>(ctx.fingers.size());
  s.motion = ctx.law_motion_size;
  if (!ctx.phase) return s;
  s.law_type = ctx.phase->law.type;
  if (s.law_type == kCartesianImpedance || s.law_type == kNormalForce) {
    s.kind = SetpointSpace::Kind::kTips;
    s.force_law = s.law_type == kNormalForce;
  } else if (s.law_type == kObjectImpedance) {
    s.kind = SetpointSpace::Kind::kObject;
  }
  return s;
}

std::string tip_laws_text() { return std::string("a fingertip law (") + kCartesianImpedance + ", " + kNormalForce + ")"; }
std::string object_laws_text() { return std::string("an object law (") + kObjectImpedance + ")"; }

bool require_space(YamlReader& r, const SetpointSpace& s, bool tips_ok, bool object_ok, const std::string& what) {
  if ((tips_ok && s.kind == SetpointSpace::Kind::kTips) || (object_ok && s.kind == SetpointSpace::Kind::kObject))
    return true;
  std::string need;
  if (tips_ok && object_ok) {
    need = tip_laws_text() + " or " + object_laws_text();
  } else {
    need = tips_ok ? tip_laws_text() : object_laws_text();
  }
  const std::string has = s.law_type.empty() ? std::string("none") : "`" + s.law_type + "`";
  r.error("", what + " needs " + need + "; this phase's law is " + has);
  accept_all(r);
  return false;
}

void accept_all(YamlReader& r) {
  if (!r.node().IsMap()) return;
  for (auto it = r.node().begin(); it != r.node().end(); ++it)
    if (it->first.IsScalar()) r.accept(it->first.Scalar());
}

// --- continuing a tip setpoint ---

TipContinuation::TipContinuation(const HandModel& hand, std::vector<int> fingers)
    : hand_(hand), fingers_(std::move(fingers)), q_(Eigen::VectorXd::Zero(hand.dof())),
      X_BL_(hand.links().size(), Eigen::Isometry3d::Identity()) {}

namespace {

bool held_by_stiffness(const HandModel& hand, int finger, const HandCommand& last) {
  for (int d : hand.fingers()[static_cast<std::size_t>(finger)].dofs)
    if (last.kp.size() > d && last.kp[d] > 0.0) return true;
  return false;
}

}  // namespace

void TipContinuation::continue_from(const DataManager& dm, const HandCommand& last,
                                    Eigen::Ref<Eigen::VectorXd> x) const {
  // joints held by stiffness continue at q_des, the others where they are
  bool any_held = false;
  q_ = dm.sensors().q;
  for (int f : fingers_) {
    for (int d : hand_.fingers()[static_cast<std::size_t>(f)].dofs) {
      if (last.kp.size() > d && last.kp[d] > 0.0) {
        q_[d] = last.q_des[d];
        any_held = true;
      }
    }
  }
  if (any_held) hand_.forward_kinematics(q_, X_BL_);
  const CommandContext& cc = dm.command_context();
  for (std::size_t i = 0; i < fingers_.size(); ++i) {
    const int f = fingers_[i];
    auto xi = x.segment<3>(3 * static_cast<Eigen::Index>(i));
    if (held_by_stiffness(hand_, f, last)) {
      const Finger& fg = hand_.fingers()[static_cast<std::size_t>(f)];
      xi = X_BL_[static_cast<std::size_t>(fg.tip_link)] * fg.p_tip_L;
    } else if (static_cast<std::size_t>(f) < cc.tip_tick.size() &&
               CommandContext::fresh(cc.tip_tick[static_cast<std::size_t>(f)], dm.tick_count())) {
      xi = cc.tip_setpoint_B.col(f);
    }
  }
}

void measure_tips(const DataManager& dm, const std::vector<int>& fingers, Eigen::Ref<Eigen::VectorXd> x,
                  Eigen::Ref<Eigen::VectorXd> xd) {
  for (std::size_t i = 0; i < fingers.size(); ++i) {
    x.segment<3>(3 * static_cast<Eigen::Index>(i)) = dm.tip_position_B(fingers[i]);
    xd.segment<3>(3 * static_cast<Eigen::Index>(i)) = dm.tip_velocity_B(fingers[i]);
  }
}

std::uint64_t finger_mask(const std::vector<int>& fingers) {
  std::uint64_t m = 0;
  for (int f : fingers) m |= std::uint64_t{1} << f;
  return m;
}

void begin_tip_forces(const DataManager& dm, const std::vector<int>& fingers, bool gravity, HandCommand& cmd) {
  for (int f : fingers) {
    for (int d : dm.hand().fingers()[static_cast<std::size_t>(f)].dofs) {
      cmd.tau_ff[d] = gravity ? dm.gravity_torques()[d] : 0.0;
      cmd.q_des[d] = dm.sensors().q[d];
      cmd.qd_des[d] = 0.0;
      cmd.kp[d] = 0.0;
      cmd.kd[d] = 0.0;
    }
  }
}

void add_tip_force(const DataManager& dm, int finger, const Eigen::Vector3d& f_B, HandCommand& cmd) {
  const auto& J = dm.tip_jacobian_B(finger);
  for (int d : dm.hand().fingers()[static_cast<std::size_t>(finger)].dofs) cmd.tau_ff[d] += J.col(d).dot(f_B);
}

void hand_tip_damping_to_servo(const DataManager& dm, int finger, const Eigen::Vector3d& D, HandCommand& cmd) {
  const auto& J = dm.tip_jacobian_B(finger);
  const auto& dofs = dm.hand().fingers()[static_cast<std::size_t>(finger)].dofs;
  const Eigen::VectorXd& qd = dm.sensors().qd;
  for (int d : dofs) {
    const Eigen::Vector3d DJd = D.cwiseProduct(J.col(d));
    double coupling = 0.0;
    for (int e : dofs)
      if (e != d) coupling += DJd.dot(J.col(e)) * qd[e];
    cmd.tau_ff[d] -= coupling;
    cmd.kd[d] += DJd.dot(J.col(d));
    cmd.qd_des[d] = 0.0;
  }
}

double tip_sphere_radius(const HandModel& hand, int finger) {
  const Finger& f = hand.fingers()[static_cast<std::size_t>(finger)];
  for (const Shape& s : hand.links()[static_cast<std::size_t>(f.tip_link)].collisions)
    if (s.type == Shape::Type::kSphere && (s.X_LS.translation() - f.p_tip_L).norm() < 1e-6) return s.size.x();
  return 0.0;
}

// --- params ---

Eigen::Vector3d read_xyz(YamlReader& r, const std::string& key, double def, bool non_negative) {
  if (!r.has(key)) {
    r.accept(key);
    return Eigen::Vector3d::Constant(def);
  }
  if (r.node()[key].IsSequence()) {
    const auto v = r.numbers(key, 3);
    if (v.size() != 3) return Eigen::Vector3d::Constant(def);
    for (double e : v) {
      if (non_negative && e < 0.0) {
        std::ostringstream os;
        os << "expected numbers >= 0, got " << e;
        r.error(key, os.str());
        return Eigen::Vector3d::Constant(def);
      }
    }
    return {v[0], v[1], v[2]};
  }
  return Eigen::Vector3d::Constant(r.number(key, def, non_negative ? Range::at_least(0.0) : Range::any()));
}

std::string phase_fingers_text(const BuildContext& ctx) {
  std::string out;
  for (int f : ctx.fingers) out += (out.empty() ? "" : ", ") + ctx.hand.fingers()[static_cast<std::size_t>(f)].name;
  return out.empty() ? std::string("none") : out;
}

bool read_finger_map(YamlReader& r, const std::string& key, const BuildContext& ctx, Points3& values,
                     std::vector<bool>& given) {
  values = Points3::Zero(3, static_cast<Eigen::Index>(ctx.fingers.size()));
  given.assign(ctx.fingers.size(), false);
  YAML::Node m = r.child(key);
  if (!m.IsDefined()) return true;
  if (!m.IsMap()) {
    r.error(key, "expected a map of finger name to [x, y, z]");
    return false;
  }
  bool ok = true;
  for (auto it = m.begin(); it != m.end(); ++it) {
    const std::string name = it->first.as<std::string>("");
    const std::string path = r.child_path(key) + "." + name;
    const int f = ctx.hand.finger_index(name);
    std::ptrdiff_t slot = -1;
    for (std::size_t i = 0; i < ctx.fingers.size(); ++i)
      if (ctx.fingers[i] == f) slot = static_cast<std::ptrdiff_t>(i);
    if (slot < 0) {
      std::string msg;
      if (f < 0) {
        std::string all;
        for (const auto& fg : ctx.hand.fingers()) all += (all.empty() ? "" : ", ") + fg.name;
        msg = "unknown finger `" + name + "`; the hand's fingers are " + all;
      } else {
        msg = "finger `" + name + "` is not commanded by this phase (its fingers: " + phase_fingers_text(ctx) + ")";
      }
      r.diags().error(loc_of(it->first, r.file()), path, msg);
      ok = false;
      continue;
    }
    const YAML::Node v = it->second;
    if (!(v.IsSequence() && v.size() == 3)) {
      const std::string got = v.IsSequence() ? std::to_string(v.size()) + " items" : std::string("not a list");
      r.diags().error(loc_of(v, r.file()), path, "expected a list of 3 numbers [x, y, z] (m), got " + got);
      ok = false;
      continue;
    }
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    bool good = true;
    for (std::size_t k = 0; good && k < 3; ++k) {
      const std::optional<double> x = r.number_at(v[k], path + "." + std::to_string(k), "a number (m)");
      if (x) p[static_cast<Eigen::Index>(k)] = *x;
      good = x.has_value();
    }
    if (!good) {
      ok = false;
      continue;
    }
    values.col(slot) = p;
    given[static_cast<std::size_t>(slot)] = true;
  }
  return ok;
}

MinJerkProfile min_jerk_profile(double u) {
  u = std::clamp(u, 0.0, 1.0);
  const double u2 = u * u;
  return {u2 * u * (10.0 - 15.0 * u + 6.0 * u2), 30.0 * u2 * (1.0 - u) * (1.0 - u),
          60.0 * u * (1.0 - u) * (1.0 - 2.0 * u)};
}

// --- gain schedule ---

void GainSchedule::read(YamlReader& r, int motion_size) {
  kp0_ = Eigen::VectorXd::Zero(motion_size);
  kd0_ = Eigen::VectorXd::Zero(motion_size);
  YAML::Node list = r.child("gain_schedule");
  if (!list.IsDefined()) return;
  if (!list.IsSequence() || list.size() == 0) {
    r.error("gain_schedule", "expected a list of {t, scale} points, e.g. [{t: 0, scale: 0.2}, {t: 0.1, scale: 1}]");
    return;
  }
  for (std::size_t i = 0; i < list.size(); ++i) {
    YamlReader item(list[i], r.child_path("gain_schedule") + "." + std::to_string(i), r.file(), r.diags());
    Point p{};
    p.t_s = item.required_number("t", time_range());
    p.kp_scale = item.required_number("scale", Range::at_least(0.0));
    p.kd_scale = item.number("kd_scale", p.kp_scale, Range::at_least(0.0));
    item.finish();
    if (!points_.empty() && p.t_s <= points_.back().t_s) {
      std::ostringstream os;
      os << "times must increase: t = " << p.t_s << " s follows t = " << points_.back().t_s << " s";
      item.error("t", os.str());
    }
    points_.push_back(p);
  }
}

std::pair<double, double> GainSchedule::scale_at(double t_s) const {
  if (points_.empty()) return {1.0, 1.0};
  if (t_s <= points_.front().t_s) return {points_.front().kp_scale, points_.front().kd_scale};
  for (std::size_t i = 1; i < points_.size(); ++i) {
    const Point& a = points_[i - 1];
    const Point& b = points_[i];
    if (t_s <= b.t_s) {
      const double u = (t_s - a.t_s) / (b.t_s - a.t_s);
      return {a.kp_scale + u * (b.kp_scale - a.kp_scale), a.kd_scale + u * (b.kd_scale - a.kd_scale)};
    }
  }
  return {points_.back().kp_scale, points_.back().kd_scale};
}

void GainSchedule::start(const Setpoint& from) {
  if (points_.empty()) return;
  kp0_ = from.kp;
  kd0_ = from.kd;
}

void GainSchedule::apply(double t_s, Setpoint& sp) const {
  if (points_.empty()) return;
  const auto [kp, kd] = scale_at(t_s);
  sp.kp = kp0_ * kp;
  sp.kd = kd0_ * kd;
}

}  // namespace dexphase::control::builtin
