#include "dexphase/sim/sim_hand.hpp"

namespace dexphase::sim {

SimHand::SimHand(const World& world) : world_(world) { cmd_.resize(world.hand().dof()); }

control::SensorLayout SimHand::layout() const { return world_.layout(); }

bool SimHand::activate(std::string* /*why*/) {
  if (state_ != control::HandState::kActive) cmd_.relax();
  state_ = control::HandState::kActive;
  return true;
}

void SimHand::deactivate() {
  state_ = control::HandState::kInactive;
  cmd_.relax();
}

bool SimHand::read(control::SensorFrame& out) {
  const control::SensorFrame& f = world_.frame();
  if (f.sequence == last_read_) return false;
  last_read_ = f.sequence;
  out.stamp = f.stamp;
  out.sequence = f.sequence;
  out.q = f.q;
  out.qd = f.qd;
  out.tau = f.tau;
  out.tip_force = f.tip_force;
  out.skin_accel = f.skin_accel;
  out.stress_rate = f.stress_rate;
  return true;
}

bool SimHand::write(const control::HandCommand& cmd) {
  if (state_ != control::HandState::kActive) return false;
  const auto dof = cmd_.tau_ff.size();
  if (cmd.tau_ff.size() != dof || cmd.q_des.size() != dof || cmd.qd_des.size() != dof || cmd.kp.size() != dof ||
      cmd.kd.size() != dof)
    return false;
  cmd_.stamp = cmd.stamp;
  cmd_.sequence = cmd.sequence;
  cmd_.tau_ff = cmd.tau_ff;
  cmd_.q_des = cmd.q_des;
  cmd_.qd_des = cmd.qd_des;
  cmd_.kp = cmd.kp;
  cmd_.kd = cmd.kd;
  return true;
}

}  // namespace dexphase::sim
