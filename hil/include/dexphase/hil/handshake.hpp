// Session handshake: before a hand is activated, the controller and the hand side (a
// plant process or a hand's driver) each offer a Hello describing what they were built
// for. The session activates only when both describe the same hand: same hand model hash,
// same joint names in the same order, same control rate, same sensor layout and the same
// protocol version. A mismatch is refused with a message naming both sides.
//
// Transport-agnostic: DDS and CAN transports carry a Hello in their own encoding.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "dexphase/control/core/hand_backend.hpp"
#include "dexphase/control/model/hand_model.hpp"

namespace dexphase::hil {

// Bumped whenever the meaning of any exchanged field changes.
inline constexpr std::uint32_t kProtocolVersion = 4;  // 2: the nonces of one owner per session, refused counts in heartbeats; 3: the CAN skin channel as mean, AC rms and peak; 4: CAN FD commands carry the world marks

enum class Role { kController, kPlant };
const char* to_string(Role r);  // "controller", "plant"

struct Hello {
  Role role = Role::kController;
  std::string name;  // who is speaking, for messages: e.g. "controller grasp_cube (pid 4711)"
  std::uint32_t protocol_version = kProtocolVersion;
  std::string hand_name;        // HandModel::name()
  std::string hand_model_hash;  // HandModel::hash()
  std::vector<std::string> joint_names;  // HandModel::dof_names(), q order
  double control_rate_hz = 0.0;
  control::SensorLayout layout;
  std::uint64_t session_id = 0;  // controller: a fresh id per session; plant: 0
  // One owner per session (docs/hil.md, "Safety and security"): each side's Hello carries a
  // fresh random nonce (make_nonce): the plant's is new for every session it can serve (a
  // restarted plant has a new one), the controller's new for every session. The
  // controller's Hello names the plant's nonce it answers in `peer_nonce`; a plant
  // ignores a controller Hello that does not name its current nonce (an earlier
  // session's, a stored transient-local one), so a session always starts from a fresh
  // handshake. Transports carry both in full (64 bits).
  std::uint64_t nonce = 0;
  std::uint64_t peer_nonce = 0;  // controller: the plant's nonce it answers; plant: 0
};

// A fresh random 64-bit value, never 0 (std::random_device; not realtime).
std::uint64_t make_nonce();

// A session id, nonce or hash as 16 lowercase hex digits, as every message prints them.
std::string hex_id(std::uint64_t v);

// A Hello for `hand` at `rate_hz` (not realtime).
Hello make_hello(Role role, std::string name, const control::HandModel& hand, const control::SensorLayout& layout,
                 double rate_hz);

// Empty when `a` and `b` describe the same hand and protocol; otherwise one line per
// difference, each naming both sides, e.g.
//   hand model hash differs: controller "controller grasp_cube (pid 1)" has 1a2b... (two_finger),
//   plant "plant grasp_cube (pid 2)" has 3c4d... (two_finger)
std::string handshake_mismatch(const Hello& a, const Hello& b);

}  // namespace dexphase::hil
