// Cartesian fingertip impedance (Hogan): each fingertip of the phase is held to a
// position setpoint in B by a spring and a damper, mapped to joint torques through the
// fingertip Jacobian, in torque mode:
//
//   F_i   = K (x_d,i - x_i) + D (xd_d,i - xd_i) + f_i        (N, in B)
//   tau   = sum_i J_i^T F_i + g(q)                             (kp = kd = 0 on the joints)
//
// Fingers that share a dof (a gripper's, through mimic joints) sum their J_i^T F_i on it.
//
// servo_damping: true hands the damper's -D xd_i = -D J qd to the hand's joint servo (the
// diagonal of J^T D J as the joints' kd; hand_tip_damping_to_servo): the same torque at
// the measured velocity, but the hand closes it at its own rate, without the bus's delay.
//
// Independent fingers, free motion or impedance-constrained contact (docs/control-laws.md).
#include <cmath>

#include "model/cartesian_space.hpp"

namespace dexphase::control::builtin {
namespace {

class CartesianImpedance final : public ControlLaw {
 public:
  CartesianImpedance(const HandModel& hand, std::vector<int> fingers, const Eigen::Vector3d& k,
                     const Eigen::Vector3d& d, bool gravity, bool servo_damping)
      : fingers_(std::move(fingers)), k_(k), d_(d), gravity_(gravity), servo_damping_(servo_damping),
        continuation_(hand, fingers_) {}

  int motion_size() const override { return 3 * static_cast<int>(fingers_.size()); }
  int force_size() const override { return 3 * static_cast<int>(fingers_.size()); }

  void initial_setpoint(Setpoint& sp) const override {
    for (std::size_t i = 0; i < fingers_.size(); ++i) {
      sp.kp.segment<3>(3 * static_cast<Eigen::Index>(i)) = k_;
      sp.kd.segment<3>(3 * static_cast<Eigen::Index>(i)) = d_;
    }
    sp.f.setZero();
  }

  void measure(const DataManager& dm, Eigen::VectorXd& x, Eigen::VectorXd& xd) const override {
    measure_tips(dm, fingers_, x, xd);
  }

  void continue_from(const DataManager& dm, const HandCommand& last, Eigen::VectorXd& x) const override {
    continuation_.continue_from(dm, last, x);
  }

  void compute(const DataManager& dm, const Setpoint& sp, HandCommand& cmd) override {
    begin_tip_forces(dm, fingers_, gravity_, cmd);
    for (std::size_t i = 0; i < fingers_.size(); ++i) {
      const int f = fingers_[i];
      const auto k = 3 * static_cast<Eigen::Index>(i);
      const Eigen::Vector3d D = sp.kd.segment<3>(k);
      // with servo damping the hand's servo applies -D xd (below)
      const Eigen::Vector3d xd = servo_damping_ ? Eigen::Vector3d::Zero() : Eigen::Vector3d(dm.tip_velocity_B(f));
      const Eigen::Vector3d F = sp.kp.segment<3>(k).cwiseProduct(sp.x.segment<3>(k) - dm.tip_position_B(f)) +
                                D.cwiseProduct(sp.xd.segment<3>(k) - xd) + sp.f.segment<3>(k);
      add_tip_force(dm, f, F, cmd);
      if (servo_damping_) hand_tip_damping_to_servo(dm, f, D, cmd);
    }
  }

  void publish(const DataManager& dm, const Setpoint& sp, CommandContext& cc) const override {
    for (std::size_t i = 0; i < fingers_.size(); ++i) {
      const int f = fingers_[i];
      const auto k = 3 * static_cast<Eigen::Index>(i);
      // the desired force: what the tip would push with if held where it is
      const Eigen::Vector3d F = static_force(dm, sp, i);
      const double n = F.norm();
      cc.set_tip(f, sp.x.segment<3>(k), sp.xd.segment<3>(k), sp.xdd.segment<3>(k), n,
                 n > 0.0 ? Eigen::Vector3d(F / n) : Eigen::Vector3d::Zero(), dm.tick_count());
    }
  }

  // |K (x_d - x)| over the phase's fingers (N): the impedance force of the setpoint gap
  double effort(const DataManager& dm, const Setpoint& sp) const override {
    double sq = 0.0;
    for (std::size_t i = 0; i < fingers_.size(); ++i) {
      const auto k = 3 * static_cast<Eigen::Index>(i);
      sq += sp.kp.segment<3>(k).cwiseProduct(sp.x.segment<3>(k) - dm.tip_position_B(fingers_[i])).squaredNorm();
    }
    return std::sqrt(sq);
  }

 private:
  Eigen::Vector3d static_force(const DataManager& dm, const Setpoint& sp, std::size_t i) const {
    const auto k = 3 * static_cast<Eigen::Index>(i);
    return sp.kp.segment<3>(k).cwiseProduct(sp.x.segment<3>(k) - dm.tip_position_B(fingers_[i])) +
           sp.f.segment<3>(k);
  }

  std::vector<int> fingers_;
  Eigen::Vector3d k_, d_;
  bool gravity_;
  bool servo_damping_;
  TipContinuation continuation_;
};

}  // namespace

void register_cartesian_laws(Registry& r) {
  r.add_law(kCartesianImpedance,
            {[](YamlReader& rd, const BuildContext& ctx) -> std::unique_ptr<ControlLaw> {
               const Eigen::Vector3d k = read_xyz(rd, "stiffness", 200.0, true);
               const Eigen::Vector3d d = read_xyz(rd, "damping", 4.0, true);
               const bool g = rd.boolean("gravity_compensation", true);
               const bool servo = rd.boolean("servo_damping", false);
               if (ctx.fingers.empty()) {
                 rd.error("", std::string(kCartesianImpedance) + " needs the phase's fingers (`fingers:`)");
                 return nullptr;
               }
               return std::make_unique<CartesianImpedance>(ctx.hand, ctx.fingers, k, d, g, servo);
             },
             "fingertip impedance in B, tau = J^T (K (x_d - x) + D (xd_d - xd) + f) + g(q). setpoint: tip "
             "positions (m), 3 per finger; f: feedforward tip force (N), 3 per finger. params: stiffness (N/m, "
             "number or [x, y, z], default 200), damping (N s/m, default 4), gravity_compensation (default true), "
             "servo_damping (default false: the damper -D J qd through the hand's joint servo, kd = diag(J^T D J), "
             "closed at the hand's rate without the bus's delay; the joints' coupling stays in tau_ff)",
             Manifest{{param::value("stiffness", "number or [x, y, z]", "N/m", "200", "K, each >= 0"),
                       param::value("damping", "number or [x, y, z]", "N s/m", "4", "D, each >= 0"),
                       param::flag("gravity_compensation", true, "add the model's gravity torques"),
                       param::flag("servo_damping", false,
                                   "close the damper through the hand's joint servo, kd = diag(J^T D J)")}}});
}

}  // namespace dexphase::control::builtin
