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

#include "dexphase/control/hand_backend.hpp"
#include "dexphase/control/hand_model.hpp"

namespace dexphase::hil {

// Bumped whenever the meaning of any exchanged field changes.
inline constexpr std::uint32_t kProtocolVersion = 1;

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
};

// A Hello for `hand` at `rate_hz` (not realtime).
Hello make_hello(Role role, std::string name, const control::HandModel& hand, const control::SensorLayout& layout,
                 double rate_hz);

// Empty when `a` and `b` describe the same hand and protocol; otherwise one line per
// difference, each naming both sides, e.g.
//   hand model hash differs: controller "controller grasp_cube (pid 1)" has 1a2b... (two_finger),
//   plant "plant grasp_cube (pid 2)" has 3c4d... (two_finger)
std::string handshake_mismatch(const Hello& a, const Hello& b);

}  // namespace dexphase::hil
