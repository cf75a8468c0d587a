#include "dexphase/sim/sim_hand.hpp"

#include <algorithm>

namespace dexphase::sim {

SimHand::SimHand(World& world) : world_(world), limits_(control::CommandLimits::of(world.hand())) {
  const int dof = world.hand().dof();
  cmd_.resize(dof);
  pending_.resize(static_cast<std::size_t>(std::max(0, world.scene().physics.command_delay_periods)));
  for (control::HandCommand& c : pending_) c.resize(dof);
}

control::SensorLayout SimHand::layout() const { return world_.layout(); }

bool SimHand::activate(std::string* /*why*/) {
  if (state_ != control::HandState::kActive) {
    cmd_.relax();
    writes_ = 0;
  }
  state_ = control::HandState::kActive;
  return true;
}

void SimHand::deactivate() {
  state_ = control::HandState::kInactive;
  cmd_.relax();
  writes_ = 0;
}

bool SimHand::read(control::SensorFrame& out) {
  const control::SensorFrame& f = world_.frame();
  if (f.sequence == last_read_) return false;
  last_read_ = f.sequence;
  out = f;  // presized by the caller for the layout: no allocation
  return true;
}

bool SimHand::write(const control::HandCommand& cmd) {
  if (state_ != control::HandState::kActive) return false;
  const control::CommandVerdict v = control::check_command_values(cmd, limits_);
  if (!v.ok()) {
    ++refused_[static_cast<std::size_t>(v.reason)];
    ++refused_total_;
    last_refusal_ = v;
    return false;
  }
  // the task's world marks reach the world now, ahead of any command delay: a bus delays
  // actuation, not the instant the task's phases changed (world_triggers.hpp)
  world_.note_marks(cmd.marks);
  // every command has the hand's size (checked above, resized at construction): the
  // assignments copy without allocating
  if (pending_.empty()) {
    cmd_ = cmd;
    return true;
  }
  // the slot of the command written pending_.size() writes ago: apply it, then reuse it
  control::HandCommand& slot = pending_[writes_ % pending_.size()];
  if (writes_ >= pending_.size()) cmd_ = slot;
  slot = cmd;
  ++writes_;
  return true;
}

}  // namespace dexphase::sim
