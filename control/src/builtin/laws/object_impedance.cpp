// Cooperative object impedance with internal force control (Schneider and Cannon's
// object impedance; Nagai and Yoshikawa's internal forces). The fingers of the phase
// hold one object; its frame is estimated from the fingertip contacts (grasp.hpp):
//
//   W     = [ K (x_d - c) + D (xd_d - v_c) + m (xdd_d - g) ;      object wrench about c
//             K_r err(R_d, R) + D_r (w_d - w) ]
//   f_ext = G^+ W                                                 contact forces for W
//   s_i   = max(0, f_sq + k_sq (f_sq - LP(n_i . [(I - G^+ G) a]_i)))   squeeze per contact,
//           a = -f_tip (measured forces the tips apply), n_i = unit(c - p_i), or with a
//           squeeze_axis u: n_i = sign(u . (c - p_i)) u,
//           LP a first-order low-pass (squeeze_filter_hz, default 10 Hz)
//   f_int = (I - G^+ G) [s_1 n_1; ...; s_n n_n]                    internal: zero net wrench
//   tau   = sum_i J_c,i^T (f_ext,i + f_int,i) + g(q) + B qd   (fingers that share a dof sum on it)
//
// J_c,i is the Jacobian of the contact point p_i + r n_i, on the fingertip's surface (r: the
// radius of the tip's sphere), not of its centre: a force along the object's face (the
// weight it carries, or the push onto a table) has a lever arm of a few millimetres about
// the distal joint, and the radius changes it by half or more. B qd cancels the hand
// model's joint damping (URDF <dynamics damping>) at the measured joint velocities: near a
// stretched finger a small joint damping is a large damping of the tip along the finger,
// which would make the object lag its setpoint by millimetres per cm/s. The object
// impedance's own damping D remains.
//
// The squeeze loop closes on the measured tip forces. The contact and the fingers ring at
// about 60 Hz; behind a bus, where the hand applies each command up to a period after the
// state it was computed from, the unfiltered loop feeds that ringing back in phase: at 400 Hz with
// one period of delay the squeeze oscillates, the tips micro-slip and acquire_lift_replace's
// grasp is stripped as the lift starts (reproducible in simulation with
// physics.command_delay_periods: 1). The low-pass keeps the loop's correction of slow force
// errors and takes it out of the contact's band. It restarts from the measured force on
// the phase's first tick.
//
// The lines toward the centroid squeeze two fingers facing each other, or fingers spread
// around the object. Three fingers facing one thumb across a box put the centroid near the
// three, and the outer fingers' lines to it run mostly along the face they press: their
// squeeze pushes them off the face, onto their neighbours. A squeeze_axis (in B, the
// normal of the faces the fingers press) makes every contact squeeze along it, toward the
// centroid's side.
//
// Cooperative fingers, free motion or constrained by the environment.
#include <algorithm>
#include <cmath>
#include <optional>

#include "model/cartesian_space.hpp"

namespace dexphase::control::builtin {
namespace {

struct ObjectParams {
  Eigen::Vector3d k = Eigen::Vector3d::Constant(300.0), d = Eigen::Vector3d::Constant(6.0);
  Eigen::Vector3d k_rot = Eigen::Vector3d::Constant(0.3), d_rot = Eigen::Vector3d::Constant(0.005);
  bool orientation = true;
  double mass_kg = 0.0;
  double squeeze_n = 1.0, squeeze_gain = 0.5;
  double max_tip_force_n = 10.0;
  bool gravity = true;
  std::optional<double> contact_radius_m;  // default: the tip link's sphere at the tip point
  bool damping_compensation = true;        // cancel the model's joint damping
  double squeeze_filter_hz = 10.0;         // low-pass of the measured squeeze force (0: none)
  std::optional<Eigen::Vector3d> squeeze_axis;  // unit, in B; none: toward the centroid
};

class ObjectImpedance final : public ControlLaw {
 public:
  ObjectImpedance(const HandModel& hand, std::vector<int> fingers, const ObjectParams& p)
      : fingers_(std::move(fingers)), n_(static_cast<int>(fingers_.size())), p_(p), mask_(finger_mask(fingers_)),
        continuation_(hand, fingers_), grasp_(n_), est_(n_), scratch_est_(n_), P_(Points3::Zero(3, n_)),
        V_(Points3::Zero(3, n_)), normals_(Points3::Zero(3, n_)), f_(Points3::Zero(3, n_)),
        f_ext_(Eigen::VectorXd::Zero(3 * n_)), f_int_(Eigen::VectorXd::Zero(3 * n_)),
        q_sq_(Eigen::VectorXd::Zero(3 * n_)), a_(Eigen::VectorXd::Zero(3 * n_)), a_int_(Eigen::VectorXd::Zero(3 * n_)),
        scratch_tips_(Eigen::VectorXd::Zero(3 * n_)), scratch_xd_(Eigen::VectorXd::Zero(3 * n_)), scratch_P_(Points3::Zero(3, n_)), scratch_V_(Points3::Zero(3, n_)),
        J_c_(3, hand.dof()), squeeze_lp_(static_cast<std::size_t>(n_), 0.0) {
    J_c_.setZero();
    for (int f : fingers_)
      radius_.push_back(p_.contact_radius_m ? *p_.contact_radius_m : tip_sphere_radius(hand, f));
  }

  int motion_size() const override { return p_.orientation ? 6 : 3; }
  int force_size() const override { return 1; }

  void initial_setpoint(Setpoint& sp) const override {
    sp.kp.head<3>() = p_.k;
    sp.kd.head<3>() = p_.d;
    if (p_.orientation) {
      sp.kp.tail<3>() = p_.k_rot;
      sp.kd.tail<3>() = p_.d_rot;
    }
    sp.f[0] = p_.squeeze_n;
  }

  void measure(const DataManager& dm, Eigen::VectorXd& x, Eigen::VectorXd& xd) const override {
    estimate(dm, scratch_P_, scratch_V_, scratch_est_);
    x.head<3>() = scratch_est_.position_B();
    xd.head<3>() = scratch_est_.velocity_B();
    if (p_.orientation) {
      x.tail<3>() = scratch_est_.orientation_coords();
      xd.tail<3>() = n_ == 2 ? Eigen::Vector3d(scratch_est_.angular_velocity_B().cross(scratch_est_.axis_B()))
                             : scratch_est_.angular_velocity_B();
    }
  }

  // the object law on the tick before, with the same fingers, continues exactly; else the
  // object frame of the fingertip setpoints that continue the last command
  void continue_from(const DataManager& dm, const HandCommand& last, Eigen::VectorXd& x) const override {
    const CommandContext& cc = dm.command_context();
    if (CommandContext::fresh(cc.object_tick, dm.tick_count()) && cc.object_fingers == mask_) {
      x.head<3>() = cc.object_setpoint.head<3>();
      if (p_.orientation && cc.object_setpoint_size == 6) x.tail<3>() = cc.object_setpoint.tail<3>();
      return;
    }
    measure_tips(dm, fingers_, scratch_tips_, scratch_xd_);
    continuation_.continue_from(dm, last, scratch_tips_);
    for (int i = 0; i < n_; ++i) scratch_P_.col(i) = scratch_tips_.segment<3>(3 * i);
    scratch_V_.setZero();
    scratch_est_.update(scratch_P_, scratch_V_);
    x.head<3>() = scratch_est_.position_B();
    if (p_.orientation) x.tail<3>() = scratch_est_.orientation_coords();
  }

  void compute(const DataManager& dm, const Setpoint& sp, HandCommand& cmd) override {
    estimate(dm, P_, V_, est_);
    const Eigen::Vector3d& c = est_.position_B();

    // the object wrench about the contacts' centroid
    Wrench W = Wrench::Zero();
    W.head<3>() = sp.kp.head<3>().cwiseProduct(sp.x.head<3>() - c) +
                  sp.kd.head<3>().cwiseProduct(sp.xd.head<3>() - est_.velocity_B()) +
                  p_.mass_kg * (sp.xdd.head<3>() - dm.gravity_B());
    if (p_.orientation) {
      const Eigen::Vector3d err = est_.orientation_error(sp.x.tail<3>());
      const Eigen::Vector3d w_d = est_.angular_velocity_of(sp.x.tail<3>(), sp.xd.tail<3>());
      Eigen::Vector3d M = sp.kp.tail<3>().cwiseProduct(err) + sp.kd.tail<3>().cwiseProduct(w_d - est_.angular_velocity_B());
      // two contacts cannot twist the object about their line
      if (n_ == 2) M -= est_.axis_B() * est_.axis_B().dot(M);
      W.tail<3>() = M;
    }
    grasp_.update(P_, c);
    grasp_.distribute(W, f_ext_);

    // squeeze along the lines toward the centroid, closed on the measured internal forces
    for (int i = 0; i < n_; ++i) a_.segment<3>(3 * i) = -dm.tip_force_B(fingers_[static_cast<std::size_t>(i)]);
    grasp_.project_internal(a_, a_int_);
    const double f_sq = sp.f[0];
    // the filter continues from the last tick, else (a phase's first tick) restarts
    const bool continuing = have_tick_ && last_tick_ + 1 == dm.tick_count();
    have_tick_ = true;
    last_tick_ = dm.tick_count();
    const double alpha = 1.0 - std::exp(-2.0 * M_PI * p_.squeeze_filter_hz * dm.dt_s());
    for (int i = 0; i < n_; ++i) {
      const Eigen::Vector3d n = squeeze_direction(P_.col(i), c);
      normals_.col(i) = n;
      double measured = n.dot(a_int_.segment<3>(3 * i));
      if (p_.squeeze_filter_hz > 0.0) {
        double& lp = squeeze_lp_[static_cast<std::size_t>(i)];
        lp = continuing ? lp + alpha * (measured - lp) : measured;
        measured = lp;
      }
      const double s = std::max(0.0, f_sq + p_.squeeze_gain * (f_sq - measured));
      q_sq_.segment<3>(3 * i) = s * n;
    }
    grasp_.project_internal(q_sq_, f_int_);

    begin_contact_forces(dm, cmd);
    for (int i = 0; i < n_; ++i) {
      Eigen::Vector3d f = f_ext_.segment<3>(3 * i) + f_int_.segment<3>(3 * i);
      const double mag = f.norm();
      if (mag > p_.max_tip_force_n) f *= p_.max_tip_force_n / mag;
      f_.col(i) = f;
      command_contact_force(dm, i, f, cmd);
    }
    end_contact_forces(dm, cmd);
  }

  void publish(const DataManager& dm, const Setpoint& sp, CommandContext& cc) const override {
    const std::uint64_t now = dm.tick_count();
    cc.object_setpoint.setZero();
    cc.object_setpoint.head(sp.x.size()) = sp.x;
    cc.object_setpoint_size = static_cast<int>(sp.x.size());
    cc.object_fingers = mask_;
    cc.object_tick = now;
    cc.object_velocity_B = sp.xd.head<3>();
    cc.object_acceleration_B = sp.xdd.head<3>();
    // each tip's setpoint: where the tip would be with the object at its setpoint
    const Eigen::Vector3d shift = sp.x.head<3>() - est_.position_B();
    for (int i = 0; i < n_; ++i) {
      const int f = fingers_[static_cast<std::size_t>(i)];
      cc.set_tip(f, P_.col(i) + shift, sp.xd.head<3>(), sp.xdd.head<3>(), normals_.col(i).dot(f_.col(i)),
                 normals_.col(i), now);
    }
  }

  // |K (x_d - c)| (N): the object impedance force of the setpoint gap
  double effort(const DataManager& dm, const Setpoint& sp) const override {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int f : fingers_) c += dm.tip_position_B(f);
    c /= static_cast<double>(n_);
    return sp.kp.head<3>().cwiseProduct(sp.x.head<3>() - c).norm();
  }

 private:
  void estimate(const DataManager& dm, Points3& P, Points3& V, ObjectFrameEstimator& est) const {
    for (int i = 0; i < n_; ++i) {
      P.col(i) = dm.tip_position_B(fingers_[static_cast<std::size_t>(i)]);
      V.col(i) = dm.tip_velocity_B(fingers_[static_cast<std::size_t>(i)]);
    }
    est.update(P, V);
  }

  // the unit direction a contact at p squeezes along, in B
  Eigen::Vector3d squeeze_direction(const Eigen::Vector3d& p, const Eigen::Vector3d& c) const {
    const Eigen::Vector3d r = c - p;
    if (p_.squeeze_axis) return r.dot(*p_.squeeze_axis) >= 0.0 ? *p_.squeeze_axis : Eigen::Vector3d(-*p_.squeeze_axis);
    return r.norm() > 0.0 ? Eigen::Vector3d(r.normalized()) : Eigen::Vector3d::Zero();
  }

  // f(d) for each joint of the phase's fingers once (fingers may share a dof: a gripper's,
  // through mimic joints)
  template <class F>
  void for_each_dof_once(const DataManager& dm, F&& f) const {
    const std::vector<Finger>& all = dm.hand().fingers();
    for (int i = 0; i < n_; ++i) {
      for (const int d : all[static_cast<std::size_t>(fingers_[static_cast<std::size_t>(i)])].dofs) {
        bool seen = false;
        for (int e = 0; e < i && !seen; ++e)
          for (const int x : all[static_cast<std::size_t>(fingers_[static_cast<std::size_t>(e)])].dofs) seen |= x == d;
        if (!seen) f(d);
      }
    }
  }

  // the phase's joints in torque mode, tau = 0 before the contact forces add to it
  void begin_contact_forces(const DataManager& dm, HandCommand& cmd) const {
    for_each_dof_once(dm, [&](int d) {
      cmd.tau_ff[d] = 0.0;
      cmd.q_des[d] = dm.sensors().q[d];
      cmd.qd_des[d] = 0.0;
      cmd.kp[d] = 0.0;
      cmd.kd[d] = 0.0;
    });
  }

  // then tau += g(q) + B qd, once per joint
  void end_contact_forces(const DataManager& dm, HandCommand& cmd) const {
    for_each_dof_once(dm, [&](int d) {
      cmd.tau_ff[d] = cmd.tau_ff[d] + (p_.gravity ? dm.gravity_torques()[d] : 0.0) +
                      (p_.damping_compensation ? dm.hand().dof_joint(d).damping * dm.sensors().qd[d] : 0.0);
    });
  }

  // tau += J_c^T f, J_c at the contact point on the tip's surface along the squeeze; fingers
  // that share a dof sum on it (the motor torque whose virtual work is both contact forces')
  void command_contact_force(const DataManager& dm, int i, const Eigen::Vector3d& f_B, HandCommand& cmd) {
    const int finger = fingers_[static_cast<std::size_t>(i)];
    const double r = radius_[static_cast<std::size_t>(i)];
    const Finger& fg = dm.hand().fingers()[static_cast<std::size_t>(finger)];
    const Eigen::Isometry3d& X_BT = dm.X_BL()[static_cast<std::size_t>(fg.tip_link)];
    const Eigen::Vector3d p_c_B = P_.col(i) + r * normals_.col(i);
    dm.hand().point_jacobian(dm.X_BL(), fg.tip_link, X_BT.inverse() * p_c_B, J_c_);
    for (const int d : fg.dofs) cmd.tau_ff[d] += J_c_.col(d).dot(f_B);
  }

  std::vector<int> fingers_;
  int n_;
  ObjectParams p_;
  std::uint64_t mask_;
  TipContinuation continuation_;
  GraspMatrix grasp_;
  ObjectFrameEstimator est_;
  mutable ObjectFrameEstimator scratch_est_;
  Points3 P_, V_, normals_, f_;
  Eigen::VectorXd f_ext_, f_int_, q_sq_, a_, a_int_;
  // scratch for the const calls (measure, continue_from)
  mutable Eigen::VectorXd scratch_tips_, scratch_xd_;
  mutable Points3 scratch_P_, scratch_V_;
  Eigen::Matrix<double, 3, Eigen::Dynamic> J_c_;  // contact-point Jacobian (3 x dof)
  std::vector<double> radius_;                    // per finger (m)
  std::vector<double> squeeze_lp_;                // low-passed measured squeeze per contact (N)
  bool have_tick_ = false;
  std::uint64_t last_tick_ = 0;
};

std::unique_ptr<ControlLaw> make_object_impedance(YamlReader& rd, const BuildContext& ctx) {
  ObjectParams p;
  const int n = static_cast<int>(ctx.fingers.size());
  if (n < 2) {
    rd.error("", std::string(kObjectImpedance) + " needs two or more fingers holding the object; this phase has " +
                     std::to_string(n));
    return nullptr;
  }
  p.k = read_xyz(rd, "stiffness", p.k.x(), true);
  p.d = read_xyz(rd, "damping", p.d.x(), true);
  p.orientation = rd.boolean("orientation", true);
  p.k_rot = read_xyz(rd, "rot_stiffness", p.k_rot.x(), true);
  p.d_rot = read_xyz(rd, "rot_damping", p.d_rot.x(), true);
  p.mass_kg = rd.number("mass", 0.0, Range::at_least(0.0));
  p.squeeze_n = rd.number("squeeze_n", p.squeeze_n, Range::at_least(0.0));
  p.squeeze_gain = rd.number("squeeze_gain", p.squeeze_gain, Range::at_least(0.0));
  p.max_tip_force_n = rd.number("max_tip_force_n", p.max_tip_force_n, Range::positive_only());
  p.gravity = rd.boolean("gravity_compensation", true);
  p.contact_radius_m = rd.optional_number("contact_radius_m", Range::at_least(0.0));
  p.damping_compensation = rd.boolean("damping_compensation", true);
  p.squeeze_filter_hz = rd.number("squeeze_filter_hz", p.squeeze_filter_hz, Range::at_least(0.0));
  if (rd.has("squeeze_axis")) {
    const Eigen::Vector3d u = rd.vec3("squeeze_axis", Eigen::Vector3d::Zero());
    if (!(u.norm() > 1e-9)) {
      if (rd.node()["squeeze_axis"].size() == 3) rd.error("squeeze_axis", "the direction must not be zero");
      return nullptr;
    }
    p.squeeze_axis = u.normalized();
  }
  return std::make_unique<ObjectImpedance>(ctx.hand, ctx.fingers, p);
}

}  // namespace

void register_object_laws(Registry& r) {
  r.add_law(kObjectImpedance,
            {make_object_impedance,
             "cooperative object impedance with internal (squeeze) force control: W = [K (x_d - c) + D (xd_d - "
             "v_c) + m (xdd_d - g); K_r err + D_r (w_d - w)], f = G^+ W + (I - G^+ G) s n, tau = J^T f + g(q). "
             "setpoint: object position in B (m), then orientation coordinates (2 fingers: the tip-to-tip unit "
             "vector; 3+: rotation vector); f: squeeze force per contact (N). params: stiffness (N/m, default "
             "300), damping (N s/m, default 6), orientation (default true), rot_stiffness (N m/rad, default 0.3), "
             "rot_damping (N m s/rad, default 0.005), mass (kg, default 0), squeeze_n (N, default 1), "
             "squeeze_gain (default 0.5), max_tip_force_n (N, default 10), gravity_compensation (default true), "
             "contact_radius_m (m, default: the radius of the tip link's sphere at the tip point, else 0), "
             "damping_compensation (cancel the model's joint damping at the measured joint velocities, default "
             "true), squeeze_filter_hz (Hz, default 10: first-order low-pass of the measured squeeze force the "
             "squeeze loop closes on; 0: none), squeeze_axis ([x, y, z] in B, default none: every contact squeezes "
             "toward the contacts' centroid; given: along this axis, toward the centroid's side)",
             Manifest{{param::value("stiffness", "number or [x, y, z]", "N/m", "300", "K of the object's position"),
                       param::value("damping", "number or [x, y, z]", "N s/m", "6", "D of the object's position"),
                       param::flag("orientation", true, "control the object's orientation too"),
                       param::value("rot_stiffness", "number or [x, y, z]", "N m/rad", "0.3", "K_r"),
                       param::value("rot_damping", "number or [x, y, z]", "N m s/rad", "0.005", "D_r"),
                       param::number("mass", "kg", Range::at_least(0.0), "0", "the object's mass, for m (xdd_d - g)"),
                       param::number("squeeze_n", "N", Range::at_least(0.0), "1", "internal force per contact"),
                       param::number("squeeze_gain", "", Range::at_least(0.0), "0.5", "gain of the squeeze loop"),
                       param::number("max_tip_force_n", "N", Range::positive_only(), "10", "bound of each tip force"),
                       param::flag("gravity_compensation", true, "add the model's gravity torques"),
                       param::number("contact_radius_m", "m", Range::at_least(0.0), "the tip sphere's radius, else 0", "radius of the contact"),
                       param::flag("damping_compensation", true, "cancel the model's joint damping"),
                       param::number("squeeze_filter_hz", "Hz", Range::at_least(0.0), "10", "low-pass of the measured squeeze force (0: none)"),
                       param::value("squeeze_axis", "[x, y, z]", "", "none: toward the centroid", "the axis every contact squeezes along, in B")}}});
}

}  // namespace dexphase::control::builtin
