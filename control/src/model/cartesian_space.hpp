// Internal: what the Cartesian and object laws, their trajectories, actions and features
// share: the setpoint space of a phase's law, continuing a setpoint from the hand's last
// command, parameter readers and the gain schedule. See docs/control-laws.md.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "builtin/builtins.hpp"
#include "dexphase/control/core/data_manager.hpp"
#include "dexphase/control/model/grasp.hpp"
#include "builtin/builtins.hpp"  // the registration functions of the files that use it

namespace dexphase::control::builtin {

// dexphase's own law types, by setpoint space.
inline constexpr const char* kCartesianImpedance = "cartesian_impedance";
inline constexpr const char* kNormalForce = "normal_force";
inline constexpr const char* kObjectImpedance = "object_impedance";

// The space of a phase's setpoint, known from its law's type.
struct SetpointSpace {
  enum class Kind {
    kOther,   // joint-space or a user's law
    kTips,    // 3 per finger: fingertip positions in B, the phase's finger order
    kObject,  // object position in B (3), then orientation coordinates (3) when controlled
  };
  Kind kind = Kind::kOther;
  std::string law_type;
  bool force_law = false;  // the normal force is force-controlled (normal_force)
  int fingers = 0;
  int motion = 0;  // the law's motion size
  bool orientation() const { return kind == Kind::kObject && motion == 6; }
};
SetpointSpace space_of(const BuildContext& ctx);
// "a Cartesian fingertip law (cartesian_impedance, normal_force)" and the like, for errors.
std::string tip_laws_text();
std::string object_laws_text();
// Adds "`what` needs ..., this phase's law is `type`" and returns false unless the
// space is one of the allowed kinds. On refusal the other keys count as read (the part
// is not built: they are not also unknown).
bool require_space(YamlReader& r, const SetpointSpace& s, bool tips_ok, bool object_ok, const std::string& what);
// Mark every key of the map as read.
void accept_all(YamlReader& r);

// Continues a fingertip setpoint on phase entry: a finger whose joints the last command
// held with stiffness (kp > 0) continues at the tip position of q_des (forward
// kinematics); one driven in torque mode (kp == 0) by a Cartesian or object law on the
// tick before continues that law's tip setpoint (CommandContext); otherwise the
// measured tip position is kept. Scratch storage is preallocated.
class TipContinuation {
 public:
  TipContinuation(const HandModel& hand, std::vector<int> fingers);
  // x: 3 per finger, holding the measured tip positions; replaced in place (realtime).
  void continue_from(const DataManager& dm, const HandCommand& last, Eigen::Ref<Eigen::VectorXd> x) const;
  const std::vector<int>& fingers() const { return fingers_; }

 private:
  const HandModel& hand_;
  std::vector<int> fingers_;
  mutable Eigen::VectorXd q_;
  mutable std::vector<Eigen::Isometry3d> X_BL_;
};

// Tip positions and velocities of `fingers` stacked 3 per finger (realtime).
void measure_tips(const DataManager& dm, const std::vector<int>& fingers, Eigen::Ref<Eigen::VectorXd> x,
                  Eigen::Ref<Eigen::VectorXd> xd);
// Bit f set for every finger f.
std::uint64_t finger_mask(const std::vector<int>& fingers);
// Put the joints of `fingers` in torque mode with tau = g(q) (or 0), before add_tip_force
// (realtime).
void begin_tip_forces(const DataManager& dm, const std::vector<int>& fingers, bool gravity, HandCommand& cmd);
// Add tau = J^T f of `finger`'s tip force to its joints' torques (realtime). Fingers that
// share a dof (a gripper's fingers on one motor, through mimic joints) sum on it: the
// motor torque whose virtual work is that of both tip forces, sum_i J_i^T f_i.
void add_tip_force(const DataManager& dm, int finger, const Eigen::Vector3d& f_B, HandCommand& cmd);
// After add_tip_force with a force that leaves out the damper's -D xd: hand the tip
// damper -D J qd to the joint servo. The diagonal of B = J^T D J is added to the joints' kd
// (qd_des 0), closed by the hand at its own rate on its own velocity; the coupling between
// the finger's joints, -sum_{e != d} B_de qd_e, stays in tau_ff. Exactly the same torque
// at the measured velocity, but the part the hand applies does not wait for the bus
// (realtime).
void hand_tip_damping_to_servo(const DataManager& dm, int finger, const Eigen::Vector3d& D, HandCommand& cmd);
// The radius of a sphere collision shape of the finger's tip link centred at its tip point
// (m); 0 when it has none. Where a rounded fingertip touches, offset from the tip point.
double tip_sphere_radius(const HandModel& hand, int finger);

// --- params ---

// A gain or a vector given as one number for x, y and z alike or as [x, y, z]. Negative
// values are refused when `non_negative`.
Eigen::Vector3d read_xyz(YamlReader& r, const std::string& key, double def, bool non_negative);
// A map {finger: [x, y, z]} over the phase's fingers: values (3 x fingers, phase order)
// and which fingers were given. Errors name a finger that is not the phase's.
bool read_finger_map(YamlReader& r, const std::string& key, const BuildContext& ctx, Points3& values,
                     std::vector<bool>& given);
// A force value: one number for every entry of the law's force setpoint, or a list of
// force_size numbers (nullopt when absent or bad).
std::optional<Eigen::VectorXd> read_force_values(YamlReader& r, const std::string& key, int force_size);
// Adds an error naming the law unless it has a force setpoint.
bool require_force(YamlReader& r, const BuildContext& ctx, const std::string& what);
// The phase's finger names, for messages.
std::string phase_fingers_text(const BuildContext& ctx);

// Minimum-jerk profile s(u) = 10u^3 - 15u^4 + 6u^5 and its first two derivatives in u,
// for u clamped to [0, 1].
struct MinJerkProfile {
  double s, ds, dds;
};
MinJerkProfile min_jerk_profile(double u);

// Gains that change along a trajectory: the law's nominal stiffness and damping (the
// setpoint's kp and kd when the trajectory starts) scaled by a piecewise-linear function
// of time since the start, held constant before the first and after the last point.
//   gain_schedule: [{t: 0, scale: 0.2}, {t: 0.1, scale: 1.0, kd_scale: 1.0}]
// kd_scale defaults to scale.
class GainSchedule {
 public:
  struct Point {
    double t_s, kp_scale, kd_scale;
  };
  // Read `gain_schedule` when present; errors for unordered times or negative scales.
  void read(YamlReader& r, int motion_size);
  bool empty() const { return points_.empty(); }
  const std::vector<Point>& points() const { return points_; }
  void start(const Setpoint& from);       // realtime: remembers the nominal gains
  void apply(double t_s, Setpoint& sp) const;  // realtime
  // kp and kd scales at t_s.
  std::pair<double, double> scale_at(double t_s) const;

 private:
  std::vector<Point> points_;
  Eigen::VectorXd kp0_, kd0_;
};

}  // namespace dexphase::control::builtin
