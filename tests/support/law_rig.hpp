// Test support: one control law of one phase, with a data manager fed by a hand-made
// sensor frame, and the phase's trajectory and actions built through the registry. For
// unit tests of the control laws, trajectories and actions (docs/control-laws.md).
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "dexphase/control/core/data_manager.hpp"
#include "dexphase/control/core/registry.hpp"
#include "task_builder.hpp"

namespace dexphase::testing {

class LawRig {
 public:
  LawRig(const HandModel& h, std::vector<std::string> fingers, const std::string& law_yaml)
      : hand(h), layout(layout_of(h)), dm(h, layout, 1e-3), ctx(h) {
    frame.resize(layout);
    phase.name = "P";
    phase.fingers = std::move(fingers);
    phase.law = plugin(law_yaml, "task.phases.P.law");
    phase.path = "task.phases.P";
    for (const auto& name : phase.fingers) {
      const int f = h.finger_index(name);
      if (f < 0) throw std::runtime_error("LawRig: no finger " + name);
      ctx.fingers.push_back(f);
    }
    ctx.dofs = dofs_of(h, ctx.fingers);
    ctx.phase = &phase;
    ctx.feature_names = &dm.feature_names();
    cmd.resize(h.dof());
    law = Registry::builtin().make_law(phase.law, ctx, diags);
    if (!law) throw std::runtime_error("LawRig: law not built:\n" + diags.str());
    ctx.law_motion_size = law->motion_size();
    ctx.law_force_size = law->force_size();
    sp.resize(law->motion_size(), law->force_size());
    law->initial_setpoint(sp);
    tick();
  }
  LawRig(const LawRig&) = delete;
  LawRig& operator=(const LawRig&) = delete;

  static SensorLayout layout_of(const HandModel& h) {
    SensorLayout l;
    l.dof = h.dof();
    l.fingers = static_cast<int>(h.fingers().size());
    l.skin_samples_per_tick = 1;
    return l;
  }

  // one tick of the data manager on `frame`
  void tick() {
    ++ticks;
    dm.update(std::chrono::milliseconds(ticks), frame);
  }
  // the measured state into the setpoint
  void hold_here() {
    Eigen::VectorXd xd(sp.x.size());
    law->measure(dm, sp.x, xd);
    sp.xd.setZero();
    sp.xdd.setZero();
  }
  // the law's command and its context, as an action phase writes them
  void compute() {
    law->compute(dm, sp, cmd);
    law->publish(dm, sp, dm.command_context());
  }

  std::unique_ptr<Trajectory> trajectory(const std::string& yaml) {
    return Registry::builtin().make_trajectory(plugin(yaml, "task.phases.P.trajectory"), ctx, diags);
  }
  std::unique_ptr<SetpointAction> alert(const std::string& yaml) {
    return Registry::builtin().make_alert_action(plugin(yaml, "task.phases.P.alerts.e"), ctx, diags);
  }
  std::unique_ptr<SetpointAction> startup(const std::string& yaml) {
    return Registry::builtin().make_startup_action(plugin(yaml, "task.phases.P.startup"), ctx, diags);
  }

  // tip position of `finger` at configuration q
  Eigen::Vector3d tip_at(int finger, const Eigen::VectorXd& q) const {
    std::vector<Eigen::Isometry3d> X(hand.links().size());
    hand.forward_kinematics(q, X);
    const Finger& fg = hand.fingers()[static_cast<std::size_t>(finger)];
    return X[static_cast<std::size_t>(fg.tip_link)] * fg.p_tip_L;
  }
  int finger(const std::string& name) const { return hand.finger_index(name); }

  const HandModel& hand;
  SensorLayout layout;
  DataManager dm;
  SensorFrame frame;
  PhaseSpec phase;
  BuildContext ctx;
  HandCommand cmd;
  Diagnostics diags;
  std::unique_ptr<ControlLaw> law;
  Setpoint sp;
  int ticks = 0;
};

inline const HandModel& three_finger_hand() {
  static const HandModel hand = HandModel::from_urdf_file(DEXPHASE_SCENES_DIR "/hands/three_finger.urdf");
  return hand;
}
inline const HandModel& four_finger_hand() {
  static const HandModel hand = HandModel::from_urdf_file(DEXPHASE_SCENES_DIR "/hands/four_finger.urdf");
  return hand;
}

}  // namespace dexphase::testing
