// Authenticated CAN frames, after AUTOSAR SecOC (docs/can-protocol.md, "Authentication"):
// a pre-shared key per hand, a freshness value per sender and identifier, and a truncated
// CMAC-AES (RFC 4493; AES-128 for a 128-bit key, AES-256 for a 256-bit key) over
// (CAN id, payload length, payload, full 64-bit freshness value).
//
// Freshness: the sender keeps a 64-bit counter per secured identifier, incremented for
// every frame and never behind its wall clock in microseconds (a restarted sender continues
// above the values its predecessor used). The wire carries its low 32 bits; the receiver
// rebuilds the full value as the one nearest to its own clock (within +-35 min), and
// accepts a frame only when the MAC verifies, the value is newer than the last one it
// accepted from that identifier and lies within `window` of its clock. Verifying first and
// then the freshness makes the counts deterministic: a frame whose MAC fails is `bad MAC`,
// a genuine frame sent again is `replay`.
//
// Layouts: SESSION and HEARTBEAT frames (8 bytes, no room) are followed by a companion
// AUTH frame (8 bytes: 0..3 freshness, 4..7 MAC, 32 bits); a CAN FD command carries its
// freshness (4 bytes) and a 64-bit MAC after its joints. Classic command and all state
// frames are not authenticated.
//
// No allocation after construction (the EVP contexts are created once; a MAC restarts the
// keyed context): safe on the tick path.
#pragma once

#include <linux/can.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

struct evp_mac_st;
struct evp_mac_ctx_st;

namespace dexphase::bridge::can {

struct CanKey {
  std::array<std::uint8_t, 32> bytes{};
  int size = 0;  // 16 or 32 bytes; 0: no key
  bool empty() const { return size == 0; }
};

// A key file: hex text holding one key of 32 or 64 hex digits (128 or 256 bits); blank
// lines and lines starting with '#' are ignored, as is whitespace around the key. Throws
// std::runtime_error "FILE:LINE:COL: error: can-key: what was wrong; expected ..." for a
// file that cannot be read or does not hold exactly one such key. `warning` is set when the
// file is readable by group or others.
struct KeyFile {
  CanKey key;
  std::string warning;
};
KeyFile read_key_file(const std::string& path);
// The same from text (`name` for the messages); no permission check.
CanKey parse_key_text(const std::string& text, const std::string& name);

inline constexpr int kCompanionFreshnessBytes = 4;
inline constexpr int kCompanionMacBytes = 4;
inline constexpr int kFdFreshnessBytes = 4;
inline constexpr int kFdMacBytes = 8;
inline constexpr int kFdAuthBytes = kFdFreshnessBytes + kFdMacBytes;  // added to a CAN FD command

// Wall clock in microseconds (CLOCK_REALTIME): the reference of freshness values.
std::uint64_t freshness_clock_us();

// The full freshness value whose low 32 bits are `low32`, nearest to `reference`.
std::uint64_t reconstruct_freshness(std::uint32_t low32, std::uint64_t reference);

// Why a secured frame was refused.
enum class AuthVerdict { kOk, kBadMac, kReplay, kMissing };
const char* to_string(AuthVerdict v);

struct AuthCounters {
  std::uint64_t ok = 0;        // frames authenticated
  std::uint64_t bad_mac = 0;   // MAC did not verify (forged, corrupted, another key)
  std::uint64_t replay = 0;    // genuine MAC, freshness not newer than the last accepted (or outside the window)
  std::uint64_t missing = 0;   // a secured frame without its MAC (no companion, the unauthenticated layout)
  std::uint64_t refused() const { return bad_mac + replay + missing; }
  void count(AuthVerdict v);
};

// The MAC and freshness of one link (one side of the bus).
class Authenticator {
 public:
  // Throws std::runtime_error when OpenSSL cannot set up CMAC with this key.
  explicit Authenticator(const CanKey& key, std::chrono::nanoseconds window = std::chrono::seconds(5));
  ~Authenticator();
  Authenticator(const Authenticator&) = delete;
  Authenticator& operator=(const Authenticator&) = delete;

  // "CMAC-AES-128" or "CMAC-AES-256"
  const char* algorithm() const { return key_size_ == 32 ? "CMAC-AES-256" : "CMAC-AES-128"; }

  // The MAC of (can_id, len, data[0..len), freshness), truncated to `out_len` bytes (<= 16).
  void mac(std::uint32_t can_id, int len, const std::uint8_t* data, std::uint64_t freshness, std::uint8_t* out,
           int out_len);

  // --- sender ---
  // The next freshness value for frames of `can_id` (at least `now_us`).
  std::uint64_t next_freshness(std::uint32_t can_id, std::uint64_t now_us);
  // The companion AUTH frame (id `auth_id`) of `parent` (an 8-byte classic frame).
  void protect_companion(const canfd_frame& parent, std::uint32_t auth_id, canfd_frame& auth, std::uint64_t now_us);
  // Writes freshness and MAC into a CAN FD frame at byte `at` (the payload before it is covered).
  void protect_inline(canfd_frame& f, int at, std::uint64_t now_us);

  // --- receiver ---
  // The MAC of `parent` as its companion `auth` carries it (no freshness check, no state change).
  bool companion_mac_ok(const canfd_frame& parent, const canfd_frame& auth, std::uint64_t now_us);
  // The freshness of a companion whose MAC verified: kOk (recorded as accepted) or kReplay.
  AuthVerdict accept_companion(const canfd_frame& parent, const canfd_frame& auth, std::uint64_t now_us);
  // The verdict on `parent` with its companion; kOk records the freshness as accepted.
  AuthVerdict check_companion(const canfd_frame& parent, const canfd_frame& auth, std::uint64_t now_us);
  // The verdict on a CAN FD frame carrying freshness and MAC at byte `at`.
  AuthVerdict check_inline(const canfd_frame& f, int at, std::uint64_t now_us);

  // last accepted freshness value of `can_id` (0: none)
  std::uint64_t last_accepted(std::uint32_t can_id) const { return accepted_[can_id & CAN_SFF_MASK]; }

 private:
  AuthVerdict accept(std::uint32_t can_id, std::uint64_t fv, std::uint64_t now_us);

  int key_size_ = 0;
  std::uint64_t window_us_;
  evp_mac_st* mac_ = nullptr;
  evp_mac_ctx_st* ctx_ = nullptr;
  std::vector<std::uint64_t> sent_;      // per 11-bit id: the last freshness value sent
  std::vector<std::uint64_t> accepted_;  // per 11-bit id: the last freshness value accepted
};

}  // namespace dexphase::bridge::can
