// Codecs: pure functions between the control structs and SocketCAN frames
// (docs/can-protocol.md has every byte). No allocation, no I/O: safe on the tick path.
//
// Classic frames are built in a canfd_frame (the first 16 bytes of the two structs have
// the same layout); to_classic/from_classic convert when a can_frame is wanted.
// A joint's fields take its kind's scales (NodeLayout::kinds, JointScales: rotary or
// prismatic). Out-of-range values saturate to the field's range and are counted in `saturated`.
// Decoders never trust the frame: a wrong length, an unknown node or joint index, a
// flag that does not belong, is a reject (the frame changes nothing).
#pragma once

#include <linux/can.h>

#include <cstdint>
#include <string>
#include <vector>

#include "dexphase/bridge/can/protocol.hpp"

namespace dexphase::bridge::can {

struct CodecCounters {
  std::uint64_t saturated = 0;  // fields clamped to their range while encoding
  std::uint64_t rejects = 0;    // frames refused while decoding
};

// What a received frame is, from its identifier alone.
enum class FrameKind { kOther, kSession, kHello, kCommand, kState, kHeartbeat, kAuth, kError };
struct FrameId {
  FrameKind kind = FrameKind::kOther;
  int node = -1;
  int k = 0;  // frame index within the node's command or state message
};
FrameId classify(const canfd_frame& f);

// SESSION frames (0x080 controller -> hand, 0x083 hand -> controller), 8 bytes:
// 0 kind, 1 reason code, 2 seq, 3 reserved, 4..7 session id (low 32 bits)
struct SessionMsg {
  enum class Kind : std::uint8_t { kActivate = 0, kAccept = 1, kRefuse = 2, kStop = 3, kAlive = 4 };
  Kind kind = Kind::kAlive;
  std::uint8_t reason = 0;  // RefuseCode for kRefuse
  std::uint8_t seq = 0;
  std::uint32_t session_id = 0;
};
enum class RefuseCode : std::uint8_t { kNone = 0, kHandshake = 1, kNotReady = 2, kBackend = 3 };

// HEARTBEAT (0x700 + node), 8 bytes: 0 node state, 1 seq, 2 joints, 3 fault code,
// 4..7 the commands the hand side refused so far (every reason; saturates at 2^32 - 1;
// the hand model's hash travels in HELLO and is checked at the handshake)
struct HeartbeatMsg {
  NodeState state = NodeState::kInactive;
  std::uint8_t seq = 0;
  std::uint8_t joints = 0;
  std::uint8_t fault_code = 0;  // FaultCode
  std::uint32_t commands_refused = 0;
};
enum class FaultCode : std::uint8_t { kNone = 0, kCommandTimeout = 1, kBackend = 2 };

// HELLO (0x081 controller, 0x082 hand side): 11 classic frames; every frame: byte 0 the
// multiplexer m, 1..3 the tag (the low 24 bits of the sender's nonce), 4..7 the value:
// m 0: 4 protocol version (bit 7: kHelloPrismaticBit), 5 dof, 6 skin samples per tick,
//      7 fingers (bits 0-6) | bus FD (bit 7)
// m 1, 2: hand model hash, low / high 32 bits;  m 3: control rate (mHz)
// m 4, 5: session id, low / high 32 bits;      m 6: joint-names digest (FNV-1a 32)
// m 7, 8: the sender's nonce, low / high;      m 9, 10: peer nonce (the nonce it answers), low / high
// Frames of two senders on one id never mix: a receiver assembles per tag (HelloAssembler).
struct HelloMsg {
  std::uint8_t protocol_version = 0;
  std::uint8_t dof = 0, fingers = 0, skin_samples = 0;
  BusKind bus = BusKind::kFd;
  std::uint64_t hand_hash = 0;
  std::uint32_t rate_mhz = 0;
  std::uint64_t session_id = 0;
  std::uint32_t names_digest = 0;
  std::uint64_t nonce = 0, peer_nonce = 0;
};
std::uint32_t names_digest(const std::vector<std::string>& joint_names);
inline std::uint32_t hello_tag(std::uint64_t nonce) { return static_cast<std::uint32_t>(nonce & 0xffffffu); }

// --- session, heartbeat, hello (classic 8-byte frames on either bus) ---
void encode_session(std::uint32_t can_id, const SessionMsg& m, canfd_frame& out);
bool decode_session(const canfd_frame& f, SessionMsg& m, CodecCounters& c);
void encode_heartbeat(int node, const HeartbeatMsg& m, canfd_frame& out);
bool decode_heartbeat(const canfd_frame& f, HeartbeatMsg& m, CodecCounters& c);
void encode_hello(std::uint32_t can_id, const HelloMsg& m, canfd_frame out[kHelloFrames]);
// One HELLO frame into `m`; returns its bit (1 << multiplexer), 0 on reject (a nonce frame
// whose value does not match its own tag is one). `tag` is set to the frame's tag.
unsigned decode_hello(const canfd_frame& f, HelloMsg& m, std::uint32_t& tag, CodecCounters& c);
inline constexpr unsigned kHelloComplete = (1u << kHelloFrames) - 1u;

// Assembles the HELLO frames of one identifier, per sender: frames go to the assembly of
// their tag (two at a time; a third sender takes the least recently used one), so
// interleaved HELLOs of two senders each complete and never mix. No allocation.
class HelloAssembler {
 public:
  // One HELLO frame; true when it completed a Hello, returned in `out` (the assembly then
  // starts over, the sender repeats its HELLO).
  bool feed(const canfd_frame& f, HelloMsg& out, CodecCounters& c);
  void clear();

 private:
  struct Slot {
    bool busy = false;
    std::uint32_t tag = 0;
    unsigned parts = 0;
    std::uint64_t used = 0;
    HelloMsg msg;
  };
  std::array<Slot, 2> slots_{};
  std::uint64_t clock_ = 0;
};

// --- commands (controller -> node) ---
// Fills out[0 .. layout.command_frames(node)); returns the count.
int encode_command(const BusLayout& layout, int node, const control::HandCommand& cmd, std::uint8_t seq,
                   canfd_frame* out, CodecCounters& c);
// One received command frame into `cmd` (presized for layout.dof). Sets `seq` and
// returns the bit of the node's message it filled (bit k), 0 on reject. The values (finite
// by construction: fixed point) are checked against the hand's limits by the plant
// (control::CommandGuard), the 8-bit sequence with control::sequence_newer.
unsigned decode_command(const BusLayout& layout, const canfd_frame& f, control::HandCommand& cmd, std::uint8_t& seq,
                        CodecCounters& c);
// The bits of a complete command message of `node`.
unsigned command_parts(const BusLayout& layout, int node);

// --- state (node -> controller) ---
// What a state frame says besides the sensor values.
struct StateMeta {
  std::uint8_t seq = 0;
  NodeState node_state = NodeState::kInactive;  // set when has_state
  std::uint8_t echo = 0;                        // the last command seq the node applied; set when has_echo
  bool has_state = false, has_echo = false;
};
int encode_state(const BusLayout& layout, int node, const control::SensorFrame& frame, std::uint8_t seq,
                 std::uint8_t echo, NodeState state, canfd_frame* out, CodecCounters& c);
// One received state frame into `frame` (presized with the session's SensorLayout).
// Returns the bit it filled (as decode_command), 0 on reject.
unsigned decode_state(const BusLayout& layout, const canfd_frame& f, control::SensorFrame& frame, StateMeta& meta,
                      CodecCounters& c);
unsigned state_parts(const BusLayout& layout, int node);

// The skin channel of one tick as classic CAN (and CAN FD when the samples do not fit)
// carries it: the mean, the rms about the mean and the largest-magnitude sample (signed).
struct SkinStats {
  double mean = 0.0;    // m/s^2
  double ac_rms = 0.0;  // m/s^2, sqrt(mean of (a - mean)^2)
  double peak = 0.0;    // m/s^2
};
// From the statistics, `samples` values with the same mean, the same AC rms and the same
// peak (with 3 or more samples, as far as the peak leaves room: an AC rms the peak alone
// exceeds gives the others no spread). The controller's skin-energy features, which
// high-pass the signal, then see what the hand measured: a reconstruction from the rms
// alone turned the tick's slow motion into vibration (docs/can-protocol.md).
void skin_from_stats(const SkinStats& stats, int samples, double* out);

can_frame to_classic(const canfd_frame& f);
canfd_frame from_classic(const can_frame& f);

}  // namespace dexphase::bridge::can
