// Internal: the helpers both CAN links use (frame timing constants, Hello conversion,
// AUTH companion matching, error-frame counting).
#pragma once

#include <linux/can/error.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "dexphase/bridge/can/can_link.hpp"
#include "dexphase/hil/rt_loop.hpp"

namespace dexphase::bridge::can::detail {

using std::chrono::milliseconds;
using std::chrono::nanoseconds;

inline constexpr nanoseconds kAlivePeriod = std::chrono::duration_cast<nanoseconds>(std::chrono::duration<double>(1.0 / kHeartbeatHz));
inline constexpr nanoseconds kHelloPeriod = std::chrono::duration_cast<nanoseconds>(std::chrono::duration<double>(1.0 / kHelloHz));
inline constexpr nanoseconds kUpCheckPeriod = milliseconds(100);
inline constexpr int kMaxFramesPerPump = 1024;
// a secured frame whose AUTH companion did not follow within this time is refused (missing
// MAC); the sender writes both in one call
inline constexpr nanoseconds kAuthPairTimeout = milliseconds(500);

// signed distance from b to a on the 8-bit sequence circle
inline int seq_diff(std::uint8_t a, std::uint8_t b) { return static_cast<std::int8_t>(static_cast<std::uint8_t>(a - b)); }

inline std::uint64_t parse_hash(const std::string& hex) {
  try {
    return std::stoull(hex, nullptr, 16);
  } catch (const std::exception&) {
    return hash32(hex);
  }
}


// Our Hello for the bus `bus` lays out (kHelloPrismaticBit set when it has a prismatic joint).
inline HelloMsg hello_msg(const hil::Hello& h, const BusLayout& bus) {
  HelloMsg m;
  m.protocol_version = static_cast<std::uint8_t>(h.protocol_version | (bus.has_prismatic() ? kHelloPrismaticBit : 0u));
  m.dof = static_cast<std::uint8_t>(h.layout.dof);
  m.fingers = static_cast<std::uint8_t>(h.layout.fingers);
  m.skin_samples = static_cast<std::uint8_t>(h.layout.skin_samples_per_tick);
  m.bus = bus.kind;
  m.hand_hash = parse_hash(h.hand_model_hash);
  m.rate_mhz = static_cast<std::uint32_t>(std::llround(h.control_rate_hz * 1000.0));
  m.session_id = h.session_id;
  m.names_digest = names_digest(h.joint_names);
  m.nonce = h.nonce;
  m.peer_nonce = h.peer_nonce;
  return m;
}

// The remote side's Hello, from its HELLO frames and what we know ourselves: names are
// not on the bus, only their digest. The version's kHelloPrismaticBit is flipped when our
// layout `bus` has a prismatic joint: a peer that scales its fields otherwise (one built
// before the prismatic scales: 2 where we send 130) shows another protocol version.
inline hil::Hello hello_from(const HelloMsg& m, hil::Role role, const std::string& iface, const std::optional<hil::Hello>& mine,
                             const BusLayout& bus) {
  hil::Hello h;
  h.role = role;
  h.name = std::string(role == hil::Role::kPlant ? "hand side" : "controller") + " on CAN " + iface;
  // two hand sides on one bus are told apart by their nonces
  if (m.nonce != 0) h.name += " (nonce " + hil::hex_id(m.nonce) + ")";
  h.protocol_version = m.protocol_version ^ (bus.has_prismatic() ? kHelloPrismaticBit : 0u);
  h.hand_model_hash = hil::hex_id(m.hand_hash);
  h.hand_name = mine && parse_hash(mine->hand_model_hash) == m.hand_hash ? mine->hand_name : std::string("unknown hand");
  if (mine && names_digest(mine->joint_names) == m.names_digest) {
    h.joint_names = mine->joint_names;
  } else {
    char buf[64];
    std::snprintf(buf, sizeof buf, "(%d joints, names digest %08x)", m.dof, m.names_digest);
    h.joint_names = {buf};
  }
  h.control_rate_hz = m.rate_mhz / 1000.0;
  h.layout.dof = m.dof;
  h.layout.fingers = m.fingers;
  h.layout.skin_samples_per_tick = m.skin_samples;
  h.session_id = m.session_id;
  h.nonce = m.nonce;
  h.peer_nonce = m.peer_nonce;
  return h;
}

inline NodeState node_state_of(control::HandState s) {
  switch (s) {
    case control::HandState::kActive: return NodeState::kActive;
    case control::HandState::kStopping: return NodeState::kStopping;
    case control::HandState::kFault: return NodeState::kFault;
    case control::HandState::kInactive: break;
  }
  return NodeState::kInactive;
}

// --- AUTH companions ---

// a secured frame waits for its companion; a third one displaces the oldest (refused)
inline void pend(PendingAuth& p, const canfd_frame& f, nanoseconds now, AuthCounters& c) {
  if (p.count == static_cast<int>(p.frame.size())) {
    c.count(AuthVerdict::kMissing);
    p.frame[0] = p.frame[1];
    p.at[0] = p.at[1];
    p.count = 1;
  }
  p.frame[static_cast<std::size_t>(p.count)] = f;
  p.at[static_cast<std::size_t>(p.count)] = now;
  ++p.count;
}

inline void drop(PendingAuth& p, int i) {
  for (int k = i; k + 1 < p.count; ++k) {
    p.frame[static_cast<std::size_t>(k)] = p.frame[static_cast<std::size_t>(k + 1)];
    p.at[static_cast<std::size_t>(k)] = p.at[static_cast<std::size_t>(k + 1)];
  }
  --p.count;
}

// The pending frame `auth` authenticates (newest first) into `out`: true when it is genuine
// and fresh. A companion that authenticates none is a bad MAC and takes the newest pending
// frame with it (the frame it was sent for, as the sender writes both together).
inline bool match(PendingAuth& p, const canfd_frame& auth, Authenticator& a, AuthCounters& c, canfd_frame& out) {
  const std::uint64_t now_us = freshness_clock_us();
  for (int i = p.count - 1; i >= 0; --i) {
    const canfd_frame& f = p.frame[static_cast<std::size_t>(i)];
    if (!a.companion_mac_ok(f, auth, now_us)) continue;
    const AuthVerdict v = a.accept_companion(f, auth, now_us);
    c.count(v);
    out = f;
    drop(p, i);
    return v == AuthVerdict::kOk;
  }
  c.count(AuthVerdict::kBadMac);
  if (p.count > 0) drop(p, p.count - 1);
  return false;
}

inline void expire(PendingAuth& p, nanoseconds now, AuthCounters& c) {
  while (p.count > 0 && now - p.at[0] > kAuthPairTimeout) {
    c.count(AuthVerdict::kMissing);
    drop(p, 0);
  }
}

inline std::unique_ptr<Authenticator> make_auth(const CanOptions& o) {
  if (o.key.empty()) return nullptr;
  return std::make_unique<Authenticator>(o.key, o.freshness_window);
}

inline void count_error(const canfd_frame& f, CanStats& s) {
  ++s.error_frames;
  if (f.can_id & CAN_ERR_BUSOFF)
    ++s.errors_bus_off;
  else if (f.can_id & CAN_ERR_CRTL)
    ++s.errors_controller;
  else if (f.can_id & CAN_ERR_PROT)
    ++s.errors_protocol;
  else
    ++s.errors_other;
}

}  // namespace dexphase::bridge::can::detail
