// The dexphase CAN protocol (docs/can-protocol.md): one node per finger, 11-bit
// identifiers, little-endian fixed-point payloads, an 8-bit sequence counter per cycle,
// a heartbeat per node carrying its state, and a session frame from the controller.
//
// Identifiers (node n = the finger's index in the HandModel, 0..15):
//   0x080               SESSION    controller -> hand   activate / stop / refuse / alive, session id
//   0x081               HELLO      controller -> hand   the controller's Hello, 11 multiplexed frames
//   0x082               HELLO      hand -> controller   the hand side's Hello, 11 multiplexed frames
//   0x083               SESSION    hand -> controller   accept / refuse
//   0x084, 0x085        AUTH       with a key: freshness and MAC of the SESSION frame before (0x080, 0x083)
//   0x100 + 16 n + k    COMMAND    controller -> node   CAN FD: k = 0, all joints; classic: k = joint
//   0x200 + 16 n + k    STATE      node -> controller   CAN FD: k = 0; classic: k = joint, 8 tip force, 9 tactile
//   0x700 + n           HEARTBEAT  node -> controller   node state, hand hash, joints
//   0x710 + n           AUTH       node -> controller   with a key: freshness and MAC of HEARTBEAT n (auth.hpp)
// Lower identifiers win arbitration: session, then commands, then state, then heartbeats.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "dexphase/control/core/hand_backend.hpp"
#include "dexphase/control/model/hand_model.hpp"
#include "dexphase/control/spec/scene_spec.hpp"

namespace dexphase::bridge::can {

enum class BusKind { kClassic, kFd };
const char* to_string(BusKind k);

// A node's lifecycle, as its heartbeat reports it.
enum class NodeState : std::uint8_t { kInactive = 0, kActive = 1, kFault = 2, kStopping = 3 };
const char* to_string(NodeState s);

inline constexpr int kMaxNodes = 16;
inline constexpr int kMaxJointsFd = 4;       // joints per node on CAN FD (one 64-byte frame)
inline constexpr int kMaxJointsClassic = 8;  // joints per node on classic CAN (one frame each)

namespace id {
inline constexpr std::uint32_t kSession = 0x080;
inline constexpr std::uint32_t kControllerHello = 0x081;
inline constexpr std::uint32_t kPlantHello = 0x082;
inline constexpr std::uint32_t kPlantSession = 0x083;
inline constexpr std::uint32_t kSessionAuth = 0x084;       // companion of kSession
inline constexpr std::uint32_t kPlantSessionAuth = 0x085;  // companion of kPlantSession
inline constexpr std::uint32_t kCommandBase = 0x100;
inline constexpr std::uint32_t kStateBase = 0x200;
inline constexpr std::uint32_t kHeartbeatBase = 0x700;
inline constexpr std::uint32_t kHeartbeatAuthBase = 0x710;  // companion of kHeartbeatBase + n
inline constexpr int kTipFrame = 8;      // classic STATE k for the fingertip force
inline constexpr int kTactileFrame = 9;  // classic STATE k for the skin and stress-rate channels
constexpr std::uint32_t command(int node, int k = 0) { return kCommandBase + 16u * static_cast<std::uint32_t>(node) + static_cast<std::uint32_t>(k); }
constexpr std::uint32_t state(int node, int k = 0) { return kStateBase + 16u * static_cast<std::uint32_t>(node) + static_cast<std::uint32_t>(k); }
constexpr std::uint32_t heartbeat(int node) { return kHeartbeatBase + static_cast<std::uint32_t>(node); }
constexpr std::uint32_t heartbeat_auth(int node) { return kHeartbeatAuthBase + static_cast<std::uint32_t>(node); }
// the AUTH companion id of a secured 8-byte frame (0 for a frame that has none)
constexpr std::uint32_t companion(std::uint32_t can_id) {
  return can_id == kSession ? kSessionAuth
         : can_id == kPlantSession ? kPlantSessionAuth
         : can_id >= kHeartbeatBase && can_id < kHeartbeatBase + 16 ? kHeartbeatAuthBase + (can_id - kHeartbeatBase)
                                                                      : 0u;
}
}  // namespace id

// Fixed-point scales (physical value = raw * scale), one place for codec, DBC and docs.
namespace scale {
// CAN FD
inline constexpr double kFdQ = 1e-6;          // rad, int32
inline constexpr double kFdQdes = 1e-6;       // rad, int32
inline constexpr double kKp = 1e-3;           // N m/rad, uint16
inline constexpr double kKd = 1e-5;           // N m s/rad, uint16
// both buses
inline constexpr double kQd = 1e-3;           // rad/s, int16
inline constexpr double kTau = 1e-4;          // N m, int16
inline constexpr double kForce = 1e-3;        // N, int16
inline constexpr double kStressRate = 0.1;    // kPa/s, int16
inline constexpr double kSkin = 0.01;         // m/s^2, int16 (samples, peak, CAN FD mean), uint16 (AC rms)
inline constexpr double kStamp = 1e-6;        // s, uint32 (wraps after 71.6 min)
// classic
inline constexpr double kClassicQ = 1e-4;     // rad, int16
inline constexpr double kClassicQdes = 1e-4;  // rad, int16
inline constexpr double kClassicQddes = 0.05; // rad/s, int8
inline constexpr double kClassicKp = 0.05;    // N m/rad, uint8
inline constexpr double kClassicKd = 0.001;   // N m s/rad, uint8
inline constexpr double kSkinClassic = 0.02;  // m/s^2, 12-bit AC rms (0..81.9) and tick mean (+-40.96)

// A prismatic joint's fields (a gripper's fingers: m, N, N/m), at the same offsets and
// widths: sized for a gripper's servo (kp 1e2..1e4 N/m, kd 1..100 N s/m, forces to about
// 100 N, strokes of a few cm at micrometre resolution).
namespace prismatic {
// CAN FD
inline constexpr double kFdQ = 1e-7;          // m, int32 (+-214 m)
inline constexpr double kFdQdes = 1e-7;       // m, int32
inline constexpr double kKp = 0.2;            // N/m, uint16 (0..13107)
inline constexpr double kKd = 2e-3;           // N s/m, uint16 (0..131.07)
// both buses
inline constexpr double kQd = 5e-5;           // m/s, int16 (+-1.638)
inline constexpr double kTau = 5e-3;          // N, int16 (+-163.8)
// classic
inline constexpr double kClassicQ = 2e-6;     // m, int16 (+-0.0655)
inline constexpr double kClassicQdes = 2e-6;  // m, int16
inline constexpr double kClassicQddes = 2e-3; // m/s, int8 (+-0.254)
inline constexpr double kClassicKp = 50.0;    // N/m, uint8 (0..12750)
inline constexpr double kClassicKd = 0.5;     // N s/m, uint8 (0..127.5)
}  // namespace prismatic
}  // namespace scale

// How a joint's command and state fields are scaled: by the type of the hand model's joint
// that drives the entry of q (both ends derive it from the same model, whose hash covers
// the joint types, so they agree by construction).
enum class JointKind : std::uint8_t { kRotary, kPrismatic };
const char* to_string(JointKind k);

// The scales and units of one joint's fields (physical value = raw * scale).
struct JointScales {
  double tau, qd;                                                         // both buses
  double fd_q, fd_qdes, fd_kp, fd_kd;                                     // CAN FD
  double classic_q, classic_qdes, classic_qddes, classic_kp, classic_kd;  // classic
  const char *q_unit, *qd_unit, *tau_unit, *kp_unit, *kd_unit;           // for the DBC
};
inline constexpr JointScales kRotaryScales{
    scale::kTau, scale::kQd,
    scale::kFdQ, scale::kFdQdes, scale::kKp, scale::kKd,
    scale::kClassicQ, scale::kClassicQdes, scale::kClassicQddes, scale::kClassicKp, scale::kClassicKd,
    "rad", "rad/s", "N m", "N m/rad", "N m s/rad"};
inline constexpr JointScales kPrismaticScales{
    scale::prismatic::kTau, scale::prismatic::kQd,
    scale::prismatic::kFdQ, scale::prismatic::kFdQdes, scale::prismatic::kKp, scale::prismatic::kKd,
    scale::prismatic::kClassicQ, scale::prismatic::kClassicQdes, scale::prismatic::kClassicQddes,
    scale::prismatic::kClassicKp, scale::prismatic::kClassicKd,
    "m", "m/s", "N", "N/m", "N s/m"};
constexpr const JointScales& scales_of(JointKind k) { return k == JointKind::kPrismatic ? kPrismaticScales : kRotaryScales; }

// HELLO m 0 byte 4: the protocol version, with this bit set when the layout has a
// prismatic joint (its fields at the prismatic scales). A receiver flips the bit when its
// own layout has one, so a peer built before the prismatic scales (or one that disagrees
// on them) reads as another protocol version and the handshake refuses it; a hand without
// prismatic joints sends the version as it always did.
inline constexpr std::uint8_t kHelloPrismaticBit = 0x80;

// One finger's node: which entries of q it carries. A joint on several fingers (mimic
// joints: a gripper's fingers on one actuator) is carried by the first finger's node that
// has it; a node left with no joint sends its finger's sensor frames (tip force, skin) and
// its heartbeat, and receives no command.
struct NodeLayout {
  int finger = -1;
  std::string name;
  std::vector<int> dofs;    // q indices carried by this node, palm to tip
  std::vector<int> shared;  // the finger's other q indices, carried by an earlier node
  std::vector<JointKind> kinds;  // per entry of dofs: how its fields are scaled
  int skin_on_bus = 0;      // skin samples carried per cycle (CAN FD when they fit; 0: rms + peak only)
};

// Byte offsets of the CAN FD frames of one node (they depend on the node's joints).
struct FdOffsets {
  // COMMAND: 0 seq, 1 flags, 2 joints, 3 world marks (bits 0-7 of HandCommand::marks:
  //   the phase-relative parts' anchors, control/model/world_triggers.hpp), then per joint at 4 + 12 i:
  //   +0 tau_ff i16, +2 q_des i32, +6 qd_des i16, +8 kp u16, +10 kd u16;
  //   with a key then, at command_bytes(j): freshness u32 (low 32 bits), MAC 8 bytes (auth.hpp)
  static constexpr int kCmdJoint0 = 4, kCmdJointSize = 12;
  static constexpr int kCmdMarks = 3;
  // STATE: 0 seq, 1 node state, 2 joints | samples << 4, 3 flags, 4 stamp u32 us,
  //   8 fx, 10 fy, 12 fz i16, 14 stress rate i16, 16 skin AC rms u16, 18 skin peak i16,
  //   then per joint at 20 + 8 i: +0 q i32, +4 qd i16, +6 tau i16; then the skin samples
  //   i16, or (no samples on the bus) the skin's tick mean i16
  static constexpr int kStateJoint0 = 20, kStateJointSize = 8;
  static int command_bytes(int joints) { return kCmdJoint0 + kCmdJointSize * joints; }
  static constexpr int kAuthBytes = 12;  // freshness 4 + MAC 8 (auth.hpp: kFdAuthBytes)
  static int state_samples_at(int joints) { return kStateJoint0 + kStateJointSize * joints; }
  // samples 0: the skin mean in their place
  static int state_bytes(int joints, int samples) { return state_samples_at(joints) + 2 * (samples > 0 ? samples : 1); }
};

// The world marks a bus carries with every command (HandCommand::marks, one bit per anchor
// of the scene's phase-relative parts): CAN FD's byte 3, 8 anchors; classic CAN none (its
// command frames have no spare byte). A scene with more anchors than its bus carries is
// refused before a session starts (world_marks_problem).
inline constexpr int kWorldMarksFd = 8;
inline constexpr int kWorldMarksClassic = 0;
constexpr int world_marks_capacity(BusKind kind) { return kind == BusKind::kFd ? kWorldMarksFd : kWorldMarksClassic; }
// Empty when the scene's anchors fit the bus; otherwise what is wrong and what to do.
std::string world_marks_problem(const control::SceneSpec& scene, BusKind kind);

// Everything both ends must agree on for one bus: the nodes, the frame format, the skin
// samples per control tick, and the hand model's hash (checked at session start).
struct BusLayout {
  BusKind kind = BusKind::kFd;
  int dof = 0;
  int skin_samples = 1;  // per control tick (SensorLayout::skin_samples_per_tick)
  std::uint32_t hand_hash = 0;  // low 32 bits of HandModel::hash()
  // with a key (auth.hpp): CAN FD commands carry freshness and MAC; SESSION and HEARTBEAT
  // frames are each followed by an AUTH companion
  bool secured = false;
  std::vector<NodeLayout> nodes;

  // One node per finger; a joint on several fingers goes with the first (NodeLayout).
  // Throws std::invalid_argument when the hand does not fit the protocol (more than 16
  // fingers, a node with more joints than a frame carries, a joint on no finger, a
  // prismatic joint whose limits lie outside the bus's position field).
  static BusLayout of(const control::HandModel& hand, const control::SensorLayout& sensors, BusKind kind,
                      bool secured = false);

  int node_count() const { return static_cast<int>(nodes.size()); }
  // some joint's fields are at the prismatic scales (HELLO carries kHelloPrismaticBit)
  bool has_prismatic() const;
  // frames per control cycle, each way (a node with no joint: no command frame)
  int command_frames(int node) const;
  int state_frames(int node) const;
  // payload bytes of the frames (the CAN FD length is rounded up to a valid DLC; 0: no command)
  int command_len(int node) const;
  // CAN FD with a key: where a node's command carries its freshness and MAC (-1: none)
  int command_auth_at(int node) const;
  int state_len(int node) const;
};

// Low 32 bits of a HandModel::hash() hex string.
std::uint32_t hash32(const std::string& hex_hash);

// Smallest CAN FD payload length (0..8, 12, 16, 20, 24, 32, 48, 64) holding `bytes`; -1 above 64.
int fd_len_for(int bytes);

// Periodic frames outside the control cycle (their rate counts in the bus load).
inline constexpr double kHeartbeatHz = 20.0;  // every node's HEARTBEAT and the controller's SESSION alive
inline constexpr double kHelloHz = 2.0;       // each side's HELLO (11 frames), repeated while the session lasts
inline constexpr int kHelloFrames = 11;

}  // namespace dexphase::bridge::can
