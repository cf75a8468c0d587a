// SimHand: the simulated hand behind the HandBackend seam. The controller reads the
// sensor frames the World samples and writes commands that the World's joint
// controllers close at the physics rate; it cannot tell this hand from hardware.
//
// Lifecycle: a SimHand starts inactive. Inactive (or stopping, never reached here): the
// sensors flow, write() refuses every command, and the joint controllers hold nothing:
// zero torque, zero gains (the fingers go limp under gravity; only the URDF joint
// damping acts). activate() always succeeds; the command is relaxed until the first
// write(). deactivate() relaxes it again.
//
// Commands are checked before they are stored (control::check_command_values against the
// hand's URDF limits: sizes, finite values, efforts, velocities, position setpoints,
// gains): a refused command is never applied, the hand keeps the last valid one, and the
// refusal is counted by reason (refused()).
//
// Command delay (scene `physics.command_delay_periods`, default 0): a command takes effect
// that many control periods after it is written, as behind a bus whose hand applies each
// command on its next cycle (one period, the usual case). Until the first delayed command
// arrives the hand keeps the relaxed command. The pending commands live in a ring sized
// once at construction: write() copies, it does not allocate.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "dexphase/control/core/command_guard.hpp"
#include "dexphase/control/core/hand_backend.hpp"
#include "dexphase/sim/world.hpp"

namespace dexphase::sim {

class SimHand : public control::HandBackend {
 public:
  // `world` must outlive the hand.
  explicit SimHand(World& world);

  // layout: the hand's dof and fingers, skin_samples_per_tick = skin rate / control rate
  control::SensorLayout layout() const override;
  bool activate(std::string* why) override;
  void deactivate() override;

  // --- realtime ---
  control::HandState state() const override { return state_; }
  // The World's last sampled frame (stamp = simulated time). False when it has been read already.
  bool read(control::SensorFrame& out) override;
  // Store `cmd` for the next World::step (with a command delay of d periods: the step d
  // writes later). False (and nothing stored) when inactive or when `cmd` is not sized for
  // the hand, or when its values are refused (see above).
  bool write(const control::HandCommand& cmd) override;
  // Commands refused by reason, and the last refusal.
  std::uint64_t refused(control::CommandRefusal r) const { return refused_[static_cast<std::size_t>(r)]; }
  std::uint64_t refused() const { return refused_total_; }
  const control::CommandVerdict& last_refusal() const { return last_refusal_; }
  const control::CommandLimits& limits() const { return limits_; }
  int command_delay_periods() const { return static_cast<int>(pending_.size()); }

  // The command the next World::step applies: the last one written while active, relaxed otherwise.
  const control::HandCommand& command() const { return cmd_; }

 private:
  World& world_;
  control::HandState state_ = control::HandState::kInactive;
  control::HandCommand cmd_;
  std::uint64_t last_read_ = 0;
  std::vector<control::HandCommand> pending_;  // written, not yet applied (ring, oldest at writes_ % size)
  std::uint64_t writes_ = 0;                   // writes since activation
  control::CommandLimits limits_;
  std::array<std::uint64_t, control::kCommandRefusalKinds> refused_{};
  std::uint64_t refused_total_ = 0;
  control::CommandVerdict last_refusal_;
};

}  // namespace dexphase::sim
