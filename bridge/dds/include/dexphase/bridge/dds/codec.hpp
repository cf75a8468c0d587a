// Codecs between the control structs and the DDS samples of idl/dexphase_hand.idl. Pure
// functions: no DDS calls, no allocation for the streaming types (state, command, event),
// so they run on the tick path. A sample that does not fit the bounds of the IDL
// (MAX_DOF joints, MAX_FINGERS fingers, MAX_SKIN skin samples per tick) or the
// receiver's layout is refused (false), never truncated silently.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

#include "dexphase/control/core/hand_backend.hpp"
#include "dexphase/control/core/recorder.hpp"
#include "dexphase/hil/link.hpp"
#include "dexphase_hand.h"

namespace dexphase::control {
class Task;
}

namespace dexphase::bridge::dds {

struct StateMeta {
  std::uint64_t command_sequence = 0;
  std::uint64_t session_id = 0;
  control::HandState state = control::HandState::kInactive;
};

std::uint8_t encode_hand_state(control::HandState s);
control::HandState decode_hand_state(std::uint8_t v);  // unknown values: kFault

// --- realtime ---
bool encode_state(const control::SensorFrame& f, const StateMeta& meta, dexphase_msg_HandState& out);
// `out` must be presized (SensorFrame::resize) for the layout the sample carries.
bool decode_state(const dexphase_msg_HandState& m, control::SensorFrame& out, StateMeta& meta);
bool encode_command(const control::HandCommand& c, std::uint64_t session_id, dexphase_msg_HandCommand& out);
// `out` must be presized (HandCommand::resize) for the sample's dof. Decoding checks the
// layout only: the values, the session and the sequence are whatever the writer sent; the
// plant checks them before the hand applies anything (control::CommandGuard).
bool decode_command(const dexphase_msg_HandCommand& m, control::HandCommand& out, std::uint64_t& session_id);
// Names from `task` (may be null: names stay empty); `safe_reason` (may be null) for a
// safe-phase record (Executive::safe_reason()).
void encode_event(const control::Record& r, const control::Task* task, std::uint64_t session_id,
                  dexphase_msg_Event& out, const char* safe_reason = nullptr);

// --- not realtime ---
// False when a joint name or the hash does not fit, or there are more than MAX_DOF joints
// (the name is truncated to fit).
bool encode_hello(const hil::Hello& h, dexphase_msg_Hello& out);
hil::Hello decode_hello(const dexphase_msg_Hello& m);
void encode_session(const hil::SessionMessage& s, dexphase_msg_Session& out);  // reason truncated to fit
hil::SessionMessage decode_session(const dexphase_msg_Session& m);

// An event record as a monitor receives it.
struct EventSample {
  std::uint64_t session_id = 0;
  std::chrono::nanoseconds t{0};
  control::RecordKind kind = control::RecordKind::kCommit;
  bool kind_known = true;  // false: a kind this build does not know (`kind` is then meaningless)
  std::string event, phase, to, constraint, reason;
  double confidence = 0.0, value = 0.0, limit = 0.0;
  bool hard = false;
};
EventSample decode_event(const dexphase_msg_Event& m);

}  // namespace dexphase::bridge::dds
