// Explicit force control along a contact normal, impedance in the tangent plane: the
// fingertip pushes along the unit normal n (the direction the tip presses the surface)
// with the desired force f_d, corrected by the measured normal force, while the
// tangential motion is held by a spring and a damper:
//
//   f_m  = -n . f_tip                      measured normal force (the sensor reports the
//                                          force the object exerts on the tip)
//   F_n  = f_d + kf (f_d - f_m) + ki int (f_d - f_m) dt - D_n (n . xd)
//   F    = (I - n n^T) (K (x_d - x) + D (xd_d - xd)) + n sat(F_n)
//   tau  = sum_i J_i^T F_i + g(q)         (fingers sharing a dof sum on it)
//
// The integral is clamped (|ki int| <= integral_limit_n) and frozen while F_n is
// saturated in the direction of the error (anti-windup); it restarts at zero on entry.
// Independent fingers, constrained by the environment, stationary or sliding contact.
#include <algorithm>
#include <cmath>

#include "model/cartesian_space.hpp"

namespace dexphase::control::builtin {
namespace {

struct NormalForceParams {
  enum class Mode { kFixed, kToward, kCentroid, kAuto };
  Mode mode = Mode::kAuto;
  Points3 fixed;      // kFixed: unit normals, 3 x fingers
  int toward = -1;    // kToward: the finger pushed toward
  double force_n = 1.0, kf = 0.5, ki = 10.0, integral_limit_n = 1.0, max_force_n = 10.0;
  double normal_damping = 2.0, auto_threshold_n = 0.05;
  Eigen::Vector3d k = Eigen::Vector3d::Constant(200.0), d = Eigen::Vector3d::Constant(4.0);
  bool gravity = true;
};

class NormalForce final : public ControlLaw {
 public:
  NormalForce(const HandModel& hand, std::vector<int> fingers, NormalForceParams p)
      : fingers_(std::move(fingers)), p_(std::move(p)), continuation_(hand, fingers_),
        n_(Points3::Zero(3, static_cast<Eigen::Index>(fingers_.size()))), source_(fingers_.size(), kNone),
        integral_(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(fingers_.size()))) {
    if (p_.mode == NormalForceParams::Mode::kFixed) n_ = p_.fixed;
  }

  int motion_size() const override { return 3 * static_cast<int>(fingers_.size()); }
  int force_size() const override { return static_cast<int>(fingers_.size()); }

  void initial_setpoint(Setpoint& sp) const override {
    for (std::size_t i = 0; i < fingers_.size(); ++i) {
      sp.kp.segment<3>(3 * static_cast<Eigen::Index>(i)) = p_.k;
      sp.kd.segment<3>(3 * static_cast<Eigen::Index>(i)) = p_.d;
    }
    sp.f.setConstant(p_.force_n);
  }

  void measure(const DataManager& dm, Eigen::VectorXd& x, Eigen::VectorXd& xd) const override {
    measure_tips(dm, fingers_, x, xd);
  }

  // also the law's entry: the integral restarts and an `auto` normal is found again
  void continue_from(const DataManager& dm, const HandCommand& last, Eigen::VectorXd& x) const override {
    continuation_.continue_from(dm, last, x);
    entering_ = true;
  }

  void compute(const DataManager& dm, const Setpoint& sp, HandCommand& cmd) override {
    if (entering_) enter(dm);
    const double dt = dm.dt_s();
    begin_tip_forces(dm, fingers_, p_.gravity, cmd);
    for (std::size_t i = 0; i < fingers_.size(); ++i) {
      const int f = fingers_[i];
      const auto k = 3 * static_cast<Eigen::Index>(i);
      const auto ii = static_cast<Eigen::Index>(i);
      update_normal(dm, i);
      const Eigen::Vector3d n = n_.col(ii);
      const Eigen::Vector3d v = dm.tip_velocity_B(f);
      const Eigen::Vector3d imp = sp.kp.segment<3>(k).cwiseProduct(sp.x.segment<3>(k) - dm.tip_position_B(f)) +
                                  sp.kd.segment<3>(k).cwiseProduct(sp.xd.segment<3>(k) - v);
      Eigen::Vector3d F = imp;
      if (n.squaredNorm() > 0.0) {
        const double f_d = sp.f[ii];
        const double err = f_d - (-n.dot(dm.tip_force_B(f)));
        const double raw = f_d + p_.kf * err + p_.ki * integral_[ii] - p_.normal_damping * n.dot(v);
        const double Fn = std::clamp(raw, -p_.max_force_n, p_.max_force_n);
        // anti-windup: integrate unless saturated and the error pushes further
        if (raw == Fn || (raw > 0.0) != (err > 0.0)) integral_[ii] += err * dt;
        if (p_.ki > 0.0) {
          const double lim = p_.integral_limit_n / p_.ki;
          integral_[ii] = std::clamp(integral_[ii], -lim, lim);
        }
        F = imp - n * n.dot(imp) + n * Fn;
      }
      add_tip_force(dm, f, F, cmd);
    }
  }

  void publish(const DataManager& dm, const Setpoint& sp, CommandContext& cc) const override {
    for (std::size_t i = 0; i < fingers_.size(); ++i) {
      const int f = fingers_[i];
      const auto k = 3 * static_cast<Eigen::Index>(i);
      cc.set_tip(f, sp.x.segment<3>(k), sp.xd.segment<3>(k), sp.xdd.segment<3>(k), sp.f[static_cast<Eigen::Index>(i)],
                 n_.col(static_cast<Eigen::Index>(i)), dm.tick_count());
    }
  }

  // |(I - n n^T) K (x_d - x) + n f_d| over the phase's fingers (N)
  double effort(const DataManager& dm, const Setpoint& sp) const override {
    double sq = 0.0;
    for (std::size_t i = 0; i < fingers_.size(); ++i) {
      const auto k = 3 * static_cast<Eigen::Index>(i);
      const Eigen::Vector3d n = n_.col(static_cast<Eigen::Index>(i));
      const Eigen::Vector3d imp =
          sp.kp.segment<3>(k).cwiseProduct(sp.x.segment<3>(k) - dm.tip_position_B(fingers_[i]));
      sq += (imp - n * n.dot(imp) + n * sp.f[static_cast<Eigen::Index>(i)]).squaredNorm();
    }
    return std::sqrt(sq);
  }

 private:
  enum Source { kNone, kVelocity, kForce };

  void enter(const DataManager& dm) {
    entering_ = false;
    integral_.setZero();
    if (p_.mode != NormalForceParams::Mode::kAuto) return;
    // until a contact force says otherwise, push along the motion that brought the tip here
    const CommandContext& cc = dm.command_context();
    for (std::size_t i = 0; i < fingers_.size(); ++i) {
      const int f = fingers_[i];
      n_.col(static_cast<Eigen::Index>(i)).setZero();
      source_[i] = kNone;
      if (static_cast<std::size_t>(f) >= cc.tip_tick.size() ||
          !CommandContext::fresh(cc.tip_tick[static_cast<std::size_t>(f)], dm.tick_count()))
        continue;
      const Eigen::Vector3d v = cc.tip_velocity_B.col(f);
      if (v.norm() > 1e-9) {
        n_.col(static_cast<Eigen::Index>(i)) = v.normalized();
        source_[i] = kVelocity;
      }
    }
  }

  void update_normal(const DataManager& dm, std::size_t i) {
    const auto ii = static_cast<Eigen::Index>(i);
    const int f = fingers_[i];
    switch (p_.mode) {
      case NormalForceParams::Mode::kFixed: return;
      case NormalForceParams::Mode::kToward: {
        const Eigen::Vector3d d = dm.tip_position_B(p_.toward) - dm.tip_position_B(f);
        if (d.norm() > 0.0) n_.col(ii) = d.normalized();
        return;
      }
      case NormalForceParams::Mode::kCentroid: {
        Eigen::Vector3d c = Eigen::Vector3d::Zero();
        for (int g : fingers_) c += dm.tip_position_B(g);
        c /= static_cast<double>(fingers_.size());
        const Eigen::Vector3d d = c - dm.tip_position_B(f);
        if (d.norm() > 0.0) n_.col(ii) = d.normalized();
        return;
      }
      case NormalForceParams::Mode::kAuto: {
        // latched once, the first time the contact force is clear
        if (source_[i] == kForce) return;
        const Eigen::Vector3d fm = dm.tip_force_B(f);
        if (fm.norm() >= p_.auto_threshold_n) {
          n_.col(ii) = -fm.normalized();
          source_[i] = kForce;
        }
        return;
      }
    }
  }

  std::vector<int> fingers_;
  NormalForceParams p_;
  TipContinuation continuation_;
  Points3 n_;                  // unit normals in use (zero: none yet)
  std::vector<Source> source_;
  Eigen::VectorXd integral_;   // int (f_d - f_m) dt per finger (N s)
  mutable bool entering_ = true;
};

std::unique_ptr<ControlLaw> make_normal_force(YamlReader& rd, const BuildContext& ctx) {
  NormalForceParams p;
  if (ctx.fingers.empty()) {
    rd.error("", std::string(kNormalForce) + " needs the phase's fingers (`fingers:`)");
    return nullptr;
  }
  const auto nf = static_cast<Eigen::Index>(ctx.fingers.size());
  bool ok = true;
  if (rd.has("normal") && rd.has("toward")) {
    rd.error("toward", "give either `normal` or `toward`, not both");
    ok = false;
  }
  if (rd.has("toward")) {
    const std::string t = rd.string("toward");
    if (t == "centroid") {
      p.mode = NormalForceParams::Mode::kCentroid;
      if (nf < 2) {
        rd.error("toward", "`toward: centroid` needs two or more fingers in the phase");
        ok = false;
      }
    } else {
      p.mode = NormalForceParams::Mode::kToward;
      p.toward = read_finger(rd, "toward", ctx.hand);
      if (p.toward < 0) {
        ok = false;
      } else if (std::find(ctx.fingers.begin(), ctx.fingers.end(), p.toward) != ctx.fingers.end()) {
        rd.error("toward", "finger `" + t + "` is commanded by this phase; name another finger or `centroid`");
        ok = false;
      }
    }
  } else if (rd.has("normal")) {
    const YAML::Node n = rd.node()["normal"];
    if (n.IsScalar()) {
      const std::string s = rd.string("normal");
      if (s != "auto") {
        rd.error("normal", "expected `auto`, [x, y, z] or a map {finger: [x, y, z]}, got \"" + s + "\"");
        ok = false;
      }
    } else {
      p.mode = NormalForceParams::Mode::kFixed;
      p.fixed = Points3::Zero(3, nf);
      if (n.IsSequence()) {
        const Eigen::Vector3d v = rd.vec3("normal", Eigen::Vector3d::Zero());
        for (Eigen::Index i = 0; i < nf; ++i) p.fixed.col(i) = v;
      } else {
        std::vector<bool> given;
        if (!read_finger_map(rd, "normal", ctx, p.fixed, given)) ok = false;
        for (std::size_t i = 0; ok && i < given.size(); ++i) {
          if (!given[i]) {
            rd.error("normal", "no normal for finger `" +
                                   ctx.hand.fingers()[static_cast<std::size_t>(ctx.fingers[i])].name + "`");
            ok = false;
          }
        }
      }
      for (Eigen::Index i = 0; ok && i < nf; ++i) {
        const double len = p.fixed.col(i).norm();
        if (len <= 0.0) {
          rd.error("normal", "the normal must not be zero");
          ok = false;
        } else {
          p.fixed.col(i) /= len;
        }
      }
    }
  } else {
    rd.accept("normal");
    rd.accept("toward");
  }
  p.force_n = rd.number("force_n", p.force_n, Range::at_least(0.0));
  p.kf = rd.number("kf", p.kf, Range::at_least(0.0));
  p.ki = rd.number("ki", p.ki, Range::at_least(0.0));
  p.integral_limit_n = rd.number("integral_limit_n", p.integral_limit_n, Range::at_least(0.0));
  p.max_force_n = rd.number("max_force_n", p.max_force_n, Range::positive_only());
  p.normal_damping = rd.number("normal_damping", p.normal_damping, Range::at_least(0.0));
  p.auto_threshold_n = rd.number("auto_threshold_n", p.auto_threshold_n, Range::positive_only());
  p.k = read_xyz(rd, "stiffness", p.k.x(), true);
  p.d = read_xyz(rd, "damping", p.d.x(), true);
  p.gravity = rd.boolean("gravity_compensation", true);
  if (!ok) return nullptr;
  return std::make_unique<NormalForce>(ctx.hand, ctx.fingers, std::move(p));
}

}  // namespace

void register_force_laws(Registry& r) {
  r.add_law(kNormalForce,
            {make_normal_force,
             "explicit normal force control, tangential impedance: F = (I - n n^T)(K (x_d - x) + D (xd_d - xd)) + "
             "n sat(f_d + kf e + ki int e - D_n n.xd), e = f_d - f_m. setpoint: tip positions (m), 3 per finger; "
             "f: desired normal force (N), 1 per finger. params: normal (auto | [x, y, z] | {finger: [x, y, z]}, "
             "the direction the tip pushes, in B; default auto: the measured contact force's), or toward (a "
             "finger, or centroid), force_n (N, default 1), kf (default 0.5), ki (1/s, default 10), "
             "integral_limit_n (N, default 1), max_force_n (N, default 10), stiffness (N/m, tangential, default "
             "200), damping (N s/m, default 4), normal_damping (N s/m, default 2), auto_threshold_n (N, default "
             "0.05), gravity_compensation (default true)",
             Manifest{{param::value("normal", "auto, [x, y, z] or {finger: [x, y, z]}", "", "auto",
                                    "the direction the tip pushes, in B (auto: the measured contact force's)"),
                       param::value("toward", "a finger or centroid", "", "none", "push toward it (not with `normal`)"),
                       param::number("force_n", "N", Range::at_least(0.0), "1", "the desired normal force"),
                       param::number("kf", "", Range::at_least(0.0), "0.5", "proportional force gain"),
                       param::number("ki", "1/s", Range::at_least(0.0), "10", "integral force gain"),
                       param::number("integral_limit_n", "N", Range::at_least(0.0), "1", "bound of the integral term"),
                       param::number("max_force_n", "N", Range::positive_only(), "10", "saturation of the normal force"),
                       param::value("stiffness", "number or [x, y, z]", "N/m", "200", "tangential K"),
                       param::value("damping", "number or [x, y, z]", "N s/m", "4", "tangential D"),
                       param::number("normal_damping", "N s/m", Range::at_least(0.0), "2", "D_n along the normal"),
                       param::number("auto_threshold_n", "N", Range::positive_only(), "0.05", "the force from which `auto` has a direction"),
                       param::flag("gravity_compensation", true, "add the model's gravity torques")}}});
}

}  // namespace dexphase::control::builtin
