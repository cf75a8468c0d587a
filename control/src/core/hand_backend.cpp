#include "dexphase/control/core/hand_backend.hpp"

namespace dexphase::control {

void SensorFrame::resize(const SensorLayout& layout) {
  stamp = std::chrono::nanoseconds{0};
  sequence = 0;
  q.setZero(layout.dof);
  qd.setZero(layout.dof);
  tau.setZero(layout.dof);
  tip_force.setZero(3, layout.fingers);
  skin_accel.setZero(layout.fingers, layout.skin_samples_per_tick);
  stress_rate.setZero(layout.fingers);
}

void HandCommand::resize(int dof) {
  stamp = std::chrono::nanoseconds{0};
  sequence = 0;
  tau_ff.setZero(dof);
  q_des.setZero(dof);
  qd_des.setZero(dof);
  kp.setZero(dof);
  kd.setZero(dof);
}

void HandCommand::relax() {
  // q_des and qd_des do not act with zero gains; they keep their values
  tau_ff.setZero();
  kp.setZero();
  kd.setZero();
}

const char* to_string(HandState s) {
  switch (s) {
    case HandState::kInactive: return "inactive";
    case HandState::kActive: return "active";
    case HandState::kStopping: return "stopping";
    case HandState::kFault: return "fault";
  }
  return "unknown";
}

}  // namespace dexphase::control
