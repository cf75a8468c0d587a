// CommandGuard: the plant side's check of every command before a hand applies it. One
// place for every plant (the DDS and CAN plant links through hil::PlantSession, the
// simulated hand): a command is applied only when
//   - it belongs to the current session (the session id the transport carried),
//   - its sequence number is newer than the last applied (RFC 1982 serial-number
//     arithmetic on the transport's field width: CAN carries 8 bits, DDS 64),
//   - its sizes match the hand,
//   - every value is finite,
//   - |tau_ff| is within the joint's effort limit, |qd_des| within its velocity limit, a
//     position setpoint within its position limits, the gains non-negative and below the
//     caps (CommandLimits). A setpoint no gain acts on (q_des with kp = 0, qd_des with
//     kd = 0) has no effect: only its finiteness is checked.
// A refused command is counted by reason; the plant keeps applying the last valid one.
//
// Pure and allocation-free (realtime); no I/O.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "dexphase/control/hand_backend.hpp"

namespace dexphase::control {

class HandModel;

enum class CommandRefusal : std::uint8_t {
  kNone,
  kWrongSession,   // not the current session's command
  kStaleSequence,  // not newer than the last applied
  kSizeMismatch,   // vectors not sized for the hand
  kNonFinite,      // NaN or infinity
  kOutOfRange,     // beyond a joint's limit or a gain cap
  kWrongSender,    // not from the session's controller (a transport that knows the sender: DDS)
};
constexpr int kCommandRefusalKinds = 7;  // including kNone
// "none", "wrong_session", "stale_sequence", "size_mismatch", "non_finite", "out_of_range",
// "wrong_sender"
const char* to_string(CommandRefusal r);

// True when serial number `a` is newer than `b` on a `bits`-wide field (RFC 1982: newer
// when the forward distance from b to a is in [1, 2^(bits-1)) ). bits in [1, 64].
bool sequence_newer(std::uint64_t a, std::uint64_t b, int bits = 64);

// The limits a command is checked against, per dof. Infinite where the hand gives none
// (URDF limits of 0, lower == upper).
struct CommandLimits {
  static constexpr double kDefaultKpMax = 1.0e4;  // N m/rad (N/m)
  static constexpr double kDefaultKdMax = 1.0e3;  // N m s/rad (N s/m)

  Eigen::VectorXd effort;    // |tau_ff| <= effort
  Eigen::VectorXd velocity;  // |qd_des| <= velocity (where kd > 0)
  Eigen::VectorXd lower, upper;  // lower <= q_des <= upper (where kp > 0)
  double kp_max = kDefaultKpMax;
  double kd_max = kDefaultKdMax;

  int dof() const { return static_cast<int>(effort.size()); }
  // No range limits, only finiteness and non-negative gains below the default caps (not realtime).
  static CommandLimits unbounded(int dof);
  // The hand's URDF effort, velocity and position limits (not realtime).
  static CommandLimits of(const HandModel& hand, double kp_max = kDefaultKpMax, double kd_max = kDefaultKdMax);
};

// What a check found: the first offending value, when refused.
struct CommandVerdict {
  CommandRefusal reason = CommandRefusal::kNone;
  const char* field = "";  // "tau_ff", "q_des", "qd_des", "kp", "kd", "session", "sequence", "size"
  int dof = -1;            // the joint's dof index, -1 when not about one joint
  double value = 0.0;      // the offending value (the sequence or session for those)
  double limit = 0.0;      // the bound it broke (out_of_range)
  std::uint64_t got = 0, expected = 0;  // wrong_session: the sessions; stale_sequence: the sequence, the last applied
  bool ok() const { return reason == CommandRefusal::kNone; }
};

// Sizes, finiteness and ranges of one command (realtime).
CommandVerdict check_command_values(const HandCommand& cmd, const CommandLimits& limits);

// Clamps a finite command into `limits` (the controller's side of the same rule: tau_ff
// within +-effort, gains within [0, cap], q_des within the position limits where kp > 0,
// qd_des within +-velocity where kd > 0), so that check_command_values accepts it.
// Returns whether anything was clamped (realtime; non-finite values are left alone).
bool saturate_command(HandCommand& cmd, const CommandLimits& limits);

// A readable account of a verdict, naming the joint when `joint_names` has it (not
// realtime): "non_finite (joint left_j1 tau_ff nan)".
std::string describe(const CommandVerdict& v, const std::vector<std::string>& joint_names = {});

// The first non-finite value of a sensor frame (realtime): false and `field`, `index`
// set when one was found ("q", "qd", "tau", "tip_force", "skin_accel", "stress_rate"; the
// index is the flat element index, a dof for q, qd, tau).
bool frame_finite(const SensorFrame& f, const char** field, int* index, double* value);

// The session-aware check with its counters.
class CommandGuard {
 public:
  CommandGuard() = default;
  // `sequence_bits`: the width of the sequence field the commands' numbers came from.
  explicit CommandGuard(CommandLimits limits, int sequence_bits = 64);

  // A new session: commands of `session_id` only, sequence counted afresh. 0: none (every
  // command is refused as wrong_session). Counters are kept; the consecutive run restarts.
  void start_session(std::uint64_t session_id);
  // Check `cmd` carried with `session_id` (realtime). `carried_dof`: the joint count the
  // transport carried (-1: it sized the command itself), refused as size_mismatch when it
  // is not the hand's. Checked in order: session, size, sequence, values. On ok() the
  // command counts as the last applied.
  CommandVerdict admit(const HandCommand& cmd, std::uint64_t session_id, int carried_dof = -1);
  // `n` commands the transport refused before they reached admit() because they did not
  // come from the session's controller (kWrongSender; realtime). They are counted, but they
  // neither end the consecutive run of the controller's own commands nor extend it: another
  // participant's traffic cannot end the owner's session.
  void count_wrong_sender(std::uint64_t n);

  std::uint64_t session() const { return session_; }
  std::uint64_t applied() const { return applied_; }
  std::uint64_t refused() const { return refused_total_; }
  std::uint64_t refused(CommandRefusal r) const { return counts_[static_cast<std::size_t>(r)]; }
  // Refusals since the last command applied.
  std::uint64_t consecutive() const { return consecutive_; }
  const CommandVerdict& last_refusal() const { return last_; }
  const CommandLimits& limits() const { return limits_; }
  // {"wrong_session":n,...} members for every reason, e.g. for a summary (not realtime).
  std::string counts_json() const;
  // "3 refused (non_finite 2, stale_sequence 1)" or "none refused" (not realtime).
  std::string counts_text() const;

 private:
  CommandLimits limits_;
  int bits_ = 64;
  std::uint64_t session_ = 0;
  bool have_last_ = false;
  std::uint64_t last_seq_ = 0;
  std::uint64_t applied_ = 0, refused_total_ = 0, consecutive_ = 0;
  std::array<std::uint64_t, kCommandRefusalKinds> counts_{};
  CommandVerdict last_;
};

}  // namespace dexphase::control
