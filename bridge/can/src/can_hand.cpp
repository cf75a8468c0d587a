#include "dexphase/bridge/can/can_hand.hpp"

#include "dexphase/control/core/command_guard.hpp"

#include <linux/can/error.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "dexphase/hil/rt_loop.hpp"

namespace dexphase::bridge::can {
namespace {

using std::chrono::milliseconds;
using std::chrono::nanoseconds;

constexpr nanoseconds kAlivePeriod = std::chrono::duration_cast<nanoseconds>(std::chrono::duration<double>(1.0 / kHeartbeatHz));
constexpr nanoseconds kHelloPeriod = std::chrono::duration_cast<nanoseconds>(std::chrono::duration<double>(1.0 / kHelloHz));
constexpr nanoseconds kUpCheckPeriod = milliseconds(100);
constexpr int kMaxFramesPerPump = 1024;
// a secured frame whose AUTH companion did not follow within this time is refused (missing
// MAC); the sender writes both in one call
constexpr nanoseconds kAuthPairTimeout = milliseconds(500);

// signed distance from b to a on the 8-bit sequence circle
int seq_diff(std::uint8_t a, std::uint8_t b) { return static_cast<std::int8_t>(static_cast<std::uint8_t>(a - b)); }

std::uint64_t parse_hash(const std::string& hex) {
  try {
    return std::stoull(hex, nullptr, 16);
  } catch (const std::exception&) {
    return hash32(hex);
  }
}

std::string hex16(std::uint64_t v) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

HelloMsg hello_msg(const hil::Hello& h, BusKind bus) {
  HelloMsg m;
  m.protocol_version = static_cast<std::uint8_t>(h.protocol_version);
  m.dof = static_cast<std::uint8_t>(h.layout.dof);
  m.fingers = static_cast<std::uint8_t>(h.layout.fingers);
  m.skin_samples = static_cast<std::uint8_t>(h.layout.skin_samples_per_tick);
  m.bus = bus;
  m.hand_hash = parse_hash(h.hand_model_hash);
  m.rate_mhz = static_cast<std::uint32_t>(std::llround(h.control_rate_hz * 1000.0));
  m.session_id = h.session_id;
  m.names_digest = names_digest(h.joint_names);
  m.nonce = h.nonce;
  m.peer_nonce = h.peer_nonce;
  return m;
}

// The remote side's Hello, from its HELLO frames and what we know ourselves: names are
// not on the bus, only their digest.
hil::Hello hello_from(const HelloMsg& m, hil::Role role, const std::string& iface, const std::optional<hil::Hello>& mine) {
  hil::Hello h;
  h.role = role;
  h.name = std::string(role == hil::Role::kPlant ? "hand side" : "controller") + " on CAN " + iface;
  // two hand sides on one bus are told apart by their nonces
  if (m.nonce != 0) h.name += " (nonce " + hex16(m.nonce) + ")";
  h.protocol_version = m.protocol_version;
  h.hand_model_hash = hex16(m.hand_hash);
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

NodeState node_state_of(control::HandState s) {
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
void pend(PendingAuth& p, const canfd_frame& f, nanoseconds now, AuthCounters& c) {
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

void drop(PendingAuth& p, int i) {
  for (int k = i; k + 1 < p.count; ++k) {
    p.frame[static_cast<std::size_t>(k)] = p.frame[static_cast<std::size_t>(k + 1)];
    p.at[static_cast<std::size_t>(k)] = p.at[static_cast<std::size_t>(k + 1)];
  }
  --p.count;
}

// The pending frame `auth` authenticates (newest first) into `out`: true when it is genuine
// and fresh. A companion that authenticates none is a bad MAC and takes the newest pending
// frame with it (the frame it was sent for, as the sender writes both together).
bool match(PendingAuth& p, const canfd_frame& auth, Authenticator& a, AuthCounters& c, canfd_frame& out) {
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

void expire(PendingAuth& p, nanoseconds now, AuthCounters& c) {
  while (p.count > 0 && now - p.at[0] > kAuthPairTimeout) {
    c.count(AuthVerdict::kMissing);
    drop(p, 0);
  }
}

std::unique_ptr<Authenticator> make_auth(const CanOptions& o) {
  if (o.key.empty()) return nullptr;
  return std::make_unique<Authenticator>(o.key, o.freshness_window);
}

void count_error(const canfd_frame& f, CanStats& s) {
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

}  // namespace

std::string CanStats::describe() const {
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "error frames %llu (controller %llu, protocol %llu, bus-off %llu, other %llu); frames rx %llu, tx %llu, "
                "tx failed %llu; rejects %llu, saturated %llu; cycles %llu, lost %llu, incomplete %llu, late frames %llu",
                static_cast<unsigned long long>(error_frames), static_cast<unsigned long long>(errors_controller),
                static_cast<unsigned long long>(errors_protocol), static_cast<unsigned long long>(errors_bus_off),
                static_cast<unsigned long long>(errors_other), static_cast<unsigned long long>(frames_rx),
                static_cast<unsigned long long>(frames_tx), static_cast<unsigned long long>(tx_failed),
                static_cast<unsigned long long>(rejects), static_cast<unsigned long long>(saturated),
                static_cast<unsigned long long>(cycles), static_cast<unsigned long long>(cycles_lost),
                static_cast<unsigned long long>(cycles_incomplete), static_cast<unsigned long long>(frames_late));
  std::string out = buf;
  if (!authentication) return out + "; authentication off (no key)";
  std::snprintf(buf, sizeof buf, "; authentication %s: %llu frames ok, refused %llu (bad MAC %llu, replay %llu, missing MAC %llu)",
                authentication, static_cast<unsigned long long>(auth.ok), static_cast<unsigned long long>(auth.refused()),
                static_cast<unsigned long long>(auth.bad_mac), static_cast<unsigned long long>(auth.replay),
                static_cast<unsigned long long>(auth.missing));
  return out + buf;
}

std::string CanStats::auth_json() const {
  char buf[240];
  std::snprintf(buf, sizeof buf,
                "\"auth\":\"%s\",\"auth_ok\":%llu,\"auth_refused\":%llu,\"auth_bad_mac\":%llu,\"auth_replay\":%llu,"
                "\"auth_missing\":%llu",
                authentication ? authentication : "off", static_cast<unsigned long long>(auth.ok),
                static_cast<unsigned long long>(auth.refused()), static_cast<unsigned long long>(auth.bad_mac),
                static_cast<unsigned long long>(auth.replay), static_cast<unsigned long long>(auth.missing));
  return buf;
}

BusLoad check_budget(const BusLayout& layout, const CanOptions& options, double rate_hz) {
  const BusLoad load = bus_load(layout, options.timing, rate_hz, options.ceiling);
  if (!load.fits()) throw BudgetError(load.describe(layout, options.timing), load);
  return load;
}

// ======================================================================== CanHand

CanHand::CanHand(const control::HandModel& hand, const control::SensorLayout& sensors, double rate_hz,
                 const CanOptions& options)
    : hand_(hand),
      sensors_(sensors),
      bus_(BusLayout::of(hand, sensors, options.socket.fd ? BusKind::kFd : BusKind::kClassic, !options.key.empty())),
      options_(options),
      load_(check_budget(bus_, options, rate_hz)),
      socket_(options.socket),
      rate_hz_(rate_hz),
      auth_(make_auth(options)) {
  if (auth_) stats_.authentication = auth_->algorithm();
  pending_heartbeat_.assign(static_cast<std::size_t>(bus_.node_count()), PendingAuth{});
  staging_.resize(sensors);
  ready_.resize(sensors);
  const auto n = static_cast<std::size_t>(bus_.node_count());
  int frames = 0;
  for (int i = 0; i < bus_.node_count(); ++i) frames += bus_.command_frames(i);
  tx_.resize(static_cast<std::size_t>(frames));
  node_seq_.assign(n, 0);
  node_parts_.assign(n, 0);
  node_done_seq_.assign(n, -1);
  node_echo_.assign(n, 0);
  node_state_.assign(n, NodeState::kInactive);
  node_heard_.assign(n, nanoseconds(-1));
}

void CanHand::set_fault(const char* what, int err) {
  if (fault_buf_[0] != '\0') return;
  if (err)
    std::snprintf(fault_buf_.data(), fault_buf_.size(), "%s %s (%s)", what, socket_.iface().c_str(), std::strerror(err));
  else
    std::snprintf(fault_buf_.data(), fault_buf_.size(), "%s %s", what, socket_.iface().c_str());
}

void CanHand::send(const canfd_frame& f) {
  if (socket_.write(f)) {
    ++stats_.frames_tx;
    return;
  }
  ++stats_.tx_failed;
  if (socket_.last_errno() == ENETDOWN || socket_.last_errno() == ENXIO || socket_.last_errno() == ENODEV)
    set_fault("CAN interface went down:", socket_.last_errno());
}

void CanHand::send_session(SessionMsg::Kind kind, std::uint8_t reason) {
  SessionMsg m;
  m.kind = kind;
  m.reason = reason;
  m.seq = session_seq_++;
  m.session_id = mine_ ? static_cast<std::uint32_t>(mine_->session_id) : 0u;
  canfd_frame f[2];
  encode_session(id::kSession, m, f[0]);
  if (!auth_) {
    send(f[0]);
    return;
  }
  // the frame and its AUTH companion in one write: nothing of ours comes between them
  auth_->protect_companion(f[0], id::kSessionAuth, f[1], freshness_clock_us());
  const int sent = socket_.write_many(f, 2);
  stats_.frames_tx += static_cast<std::uint64_t>(std::max(sent, 0));
  if (sent < 2) {
    stats_.tx_failed += static_cast<std::uint64_t>(2 - std::max(sent, 0));
    const int err = socket_.last_errno();
    if (err == ENETDOWN || err == ENXIO || err == ENODEV) set_fault("CAN interface went down:", err);
  }
}

void CanHand::periodic(nanoseconds now) {
  if (!mine_) return;
  if (now >= next_alive_) {
    send_session(SessionMsg::Kind::kAlive, 0);
    next_alive_ = now + kAlivePeriod;
  }
  if (now >= next_hello_) {
    for (const canfd_frame& f : hello_frames_) send(f);
    next_hello_ = now + kHelloPeriod;
  }
  if (now >= next_up_check_) {
    if (!socket_.interface_up()) set_fault("CAN interface is down:", 0);
    next_up_check_ = now + kUpCheckPeriod;
  }
}

void CanHand::on_error(const canfd_frame& f) {
  count_error(f, stats_);
  if (f.can_id & CAN_ERR_BUSOFF) set_fault("bus-off on CAN interface", 0);
}

void CanHand::on_state(const canfd_frame& f, nanoseconds now) {
  const FrameId fid = classify(f);
  if (fid.node < 0 || fid.node >= bus_.node_count() || f.len < 1) {
    ++codec_.rejects;
    return;
  }
  const auto n = static_cast<std::size_t>(fid.node);
  const std::uint8_t seq = f.data[0];
  // a frame of a cycle already delivered (or older) is late: it must not touch the staging frame
  if (delivered_any_ && seq_diff(seq, static_cast<std::uint8_t>(delivered_seq_)) <= 0) {
    ++stats_.frames_late;
    return;
  }
  if (node_parts_[n] != 0 && seq != node_seq_[n]) {
    ++stats_.cycles_incomplete;
    node_parts_[n] = 0;
  }
  StateMeta meta;
  const unsigned bit = decode_state(bus_, f, staging_, meta, codec_);
  if (bit == 0) return;
  node_seq_[n] = seq;
  node_parts_[n] |= bit;
  if (meta.has_state) node_state_[n] = meta.node_state;
  if (meta.has_echo) node_echo_[n] = meta.echo;
  if (node_parts_[n] != state_parts(bus_, fid.node)) return;
  node_parts_[n] = 0;
  node_done_seq_[n] = seq;
  for (int d : node_done_seq_)
    if (d != seq) return;
  // every node has delivered this cycle
  std::uint64_t seq64 = seq;
  if (delivered_any_) {
    const auto d = static_cast<std::uint64_t>(static_cast<std::uint8_t>(seq - static_cast<std::uint8_t>(delivered_seq_)));
    stats_.cycles_lost += d - 1;
    seq64 = delivered_seq_ + d;
  }
  delivered_seq_ = seq64;
  delivered_any_ = true;
  ready_ = staging_;
  ready_.sequence = seq64;
  if (bus_.kind == BusKind::kClassic) ready_.stamp = now;  // classic frames carry no stamp: the arrival time
  const auto last_low = static_cast<std::uint8_t>(last_cmd_seq_);
  echo_ = last_cmd_seq_ - static_cast<std::uint8_t>(last_low - node_echo_[0]);
  received_at_ = now;
  fresh_ = true;
  ++stats_.cycles;
}

void CanHand::handle(const canfd_frame& f, nanoseconds now) {
  ++stats_.frames_rx;
  const FrameId fid = classify(f);
  switch (fid.kind) {
    case FrameKind::kError: on_error(f); break;
    case FrameKind::kState: on_state(f, now); break;
    case FrameKind::kHeartbeat: {
      HeartbeatMsg hb;
      if (!decode_heartbeat(f, hb, codec_) || fid.node >= bus_.node_count()) break;
      if (auth_)
        pend(pending_heartbeat_[static_cast<std::size_t>(fid.node)], f, now, stats_.auth);
      else
        on_heartbeat(f, fid.node, now);
      break;
    }
    case FrameKind::kHello:
      if ((f.can_id & CAN_SFF_MASK) == id::kPlantHello) {
        HelloMsg m;
        // a complete Hello with a nonce not offered before is a new offer; answered at once
        if (plant_hellos_.feed(f, m, codec_) && !seen_offer(m.nonce)) {
          if (offers_n_ < static_cast<int>(offers_.size())) offers_[static_cast<std::size_t>(offers_n_++)] = m;
          next_hello_ = nanoseconds(0);
        }
      }
      break;
    case FrameKind::kSession:
      if ((f.can_id & CAN_SFF_MASK) == id::kPlantSession) {
        SessionMsg m;
        if (!decode_session(f, m, codec_)) break;
        if (auth_)
          pend(pending_reply_, f, now, stats_.auth);
        else
          on_plant_session(f);
      }
      break;
    case FrameKind::kAuth: {
      if (!auth_) break;  // an unauthenticated link ignores companions
      const std::uint32_t cid = f.can_id & CAN_SFF_MASK;
      canfd_frame parent;
      if (cid == id::kPlantSessionAuth) {
        if (match(pending_reply_, f, *auth_, stats_.auth, parent)) on_plant_session(parent);
      } else if (fid.node >= 0 && fid.node < bus_.node_count()) {
        if (match(pending_heartbeat_[static_cast<std::size_t>(fid.node)], f, *auth_, stats_.auth, parent))
          on_heartbeat(parent, fid.node, now);
      }
      break;
    }
    default: break;  // other traffic on the bus (or another controller's frames)
  }
}

void CanHand::on_heartbeat(const canfd_frame& f, int node, nanoseconds now) {
  HeartbeatMsg hb;
  if (!decode_heartbeat(f, hb, codec_)) return;
  node_heard_[static_cast<std::size_t>(node)] = now;
  node_state_[static_cast<std::size_t>(node)] = hb.state;
}

void CanHand::on_plant_session(const canfd_frame& f) {
  SessionMsg m;
  if (decode_session(f, m, codec_) && (m.kind == SessionMsg::Kind::kAccept || m.kind == SessionMsg::Kind::kRefuse))
    reply_ = m;
}

bool CanHand::seen_offer(std::uint64_t nonce) const {
  for (int i = 0; i < offers_n_; ++i)
    if (offers_[static_cast<std::size_t>(i)].nonce == nonce) return true;
  const int n = std::min(returned_n_, static_cast<int>(returned_.size()));
  for (int i = 0; i < n; ++i)
    if (returned_[static_cast<std::size_t>(i)] == nonce) return true;
  return false;
}

void CanHand::pump(nanoseconds now) {
  now_ = now;
  for (int round = 0; round < kMaxFramesPerPump / CanSocket::kBatch; ++round) {
    const int n = socket_.read_many(rx_.data(), CanSocket::kBatch);
    if (n < 0) {
      const int err = socket_.last_errno();
      if (err == ENETDOWN || err == ENXIO || err == ENODEV)
        set_fault("CAN interface went down:", err);
      else
        set_fault("CAN read failed on", err);
      break;
    }
    for (int i = 0; i < n; ++i) handle(rx_[static_cast<std::size_t>(i)], now);
    if (n < CanSocket::kBatch) break;
  }
  if (auth_) {
    expire(pending_reply_, now, stats_.auth);
    for (PendingAuth& p : pending_heartbeat_) expire(p, now, stats_.auth);
  }
  stats_.rejects = codec_.rejects;
  stats_.saturated = codec_.saturated;
}

control::HandState CanHand::state() const {
  if (fault_buf_[0] != '\0') return control::HandState::kFault;
  if (!active_) return control::HandState::kInactive;
  bool all_active = true;
  for (NodeState s : node_state_) {
    if (s == NodeState::kFault) return control::HandState::kFault;
    if (s == NodeState::kStopping) return control::HandState::kStopping;
    all_active = all_active && s == NodeState::kActive;
  }
  return all_active ? control::HandState::kActive : control::HandState::kInactive;
}

bool CanHand::peer_alive() const {
  for (nanoseconds heard : node_heard_)
    if (heard.count() < 0 || now_ - heard > options_.liveliness_timeout) return false;
  return true;
}

bool CanHand::read(control::SensorFrame& out) {
  const nanoseconds now = hil::monotonic_now();
  pump(now);
  periodic(now);
  if (!fresh_) return false;
  out = ready_;
  fresh_ = false;
  return true;
}

bool CanHand::write(const control::HandCommand& cmd) {
  if (state() != control::HandState::kActive) return false;
  if (cmd.tau_ff.size() != bus_.dof) return false;
  const auto seq = static_cast<std::uint8_t>(cmd.sequence);
  int count = 0;
  const std::uint64_t now_us = auth_ ? freshness_clock_us() : 0;
  for (int n = 0; n < bus_.node_count(); ++n) {
    const int k = encode_command(bus_, n, cmd, seq, tx_.data() + count, codec_);
    if (auth_ && bus_.kind == BusKind::kFd) auth_->protect_inline(tx_[static_cast<std::size_t>(count)], bus_.command_auth_at(n), now_us);
    count += k;
  }
  const int sent = socket_.write_many(tx_.data(), count);
  stats_.frames_tx += static_cast<std::uint64_t>(sent);
  if (sent < count) {
    stats_.tx_failed += static_cast<std::uint64_t>(count - sent);
    const int err = socket_.last_errno();
    if (err == ENETDOWN || err == ENXIO || err == ENODEV) set_fault("CAN interface went down:", err);
  }
  last_cmd_seq_ = cmd.sequence;
  stats_.saturated = codec_.saturated;
  periodic(now_);  // the time of this cycle's read: no second clock read
  return true;
}

void CanHand::offer_hello(const hil::Hello& mine) {
  mine_ = mine;
  // a session needs an id (the hand side refuses 0); the bus carries its low 32 bits
  if (static_cast<std::uint32_t>(mine_->session_id) == 0)
    mine_->session_id = ((static_cast<std::uint64_t>(::getpid()) << 32) ^
                         static_cast<std::uint64_t>(hil::monotonic_now().count())) | 1u;
  const HelloMsg m = hello_msg(*mine_, bus_.kind);
  encode_hello(id::kControllerHello, m, hello_frames_.data());
  next_hello_ = nanoseconds(0);
  periodic(hil::monotonic_now());
}

std::optional<hil::Hello> CanHand::wait_peer_hello(nanoseconds timeout) {
  const nanoseconds end = hil::monotonic_now() + timeout;
  for (;;) {
    const nanoseconds now = hil::monotonic_now();
    pump(now);
    periodic(now);
    if (offers_n_ > 0) {
      // the oldest offer not returned yet; its nonce is not returned again
      const HelloMsg m = offers_[0];
      for (int i = 1; i < offers_n_; ++i) offers_[static_cast<std::size_t>(i - 1)] = offers_[static_cast<std::size_t>(i)];
      --offers_n_;
      returned_[static_cast<std::size_t>(returned_n_ % static_cast<int>(returned_.size()))] = m.nonce;
      ++returned_n_;
      peer_hello_ = m;
      return hello_from(m, hil::Role::kPlant, socket_.iface(), mine_);
    }
    if (now >= end || fault_buf_[0] != '\0') return std::nullopt;
    socket_.wait_readable(milliseconds(10));
  }
}

void CanHand::refuse(const std::string& reason) {
  (void)reason;  // the reason stays on this side; the bus carries its code
  for (int i = 0; i < 3; ++i) send_session(SessionMsg::Kind::kRefuse, static_cast<std::uint8_t>(RefuseCode::kHandshake));
}

bool CanHand::activate(std::string* why) {
  auto fail = [&](const std::string& text) {
    if (why) *why = text;
    return false;
  };
  if (!mine_) return fail("no Hello offered on CAN " + socket_.iface());
  reply_.reset();
  const auto sid = static_cast<std::uint32_t>(mine_->session_id);
  const nanoseconds end = hil::monotonic_now() + options_.activate_timeout;
  nanoseconds next_send{0};
  bool accepted = false;
  for (;;) {
    const nanoseconds now = hil::monotonic_now();
    pump(now);
    periodic(now);
    if (fault_buf_[0] != '\0') return fail(fault_reason());
    if (!accepted && reply_ && reply_->session_id == sid) {
      if (reply_->kind == SessionMsg::Kind::kRefuse) {
        std::string text = "the hand side on CAN " + socket_.iface() + " refused the session";
        if (peer_hello_) {
          const std::string mismatch =
              hil::handshake_mismatch(*mine_, hello_from(*peer_hello_, hil::Role::kPlant, socket_.iface(), mine_));
          if (!mismatch.empty()) text += ": " + mismatch;
        }
        return fail(text);
      }
      accepted = true;
      active_ = true;
    }
    if (accepted) {
      // the nodes report active in their next state frames
      bool all = true;
      for (NodeState s : node_state_) all = all && s == NodeState::kActive;
      if (all && peer_alive()) return true;
    } else if (now >= next_send) {
      send_session(SessionMsg::Kind::kActivate, 0);
      next_send = now + milliseconds(50);
    }
    if (now >= end) {
      active_ = false;
      return fail(accepted ? "the hand side on CAN " + socket_.iface() + " accepted but its nodes did not report active"
                           : "no answer from the hand side on CAN " + socket_.iface() + " to the activation");
    }
    socket_.wait_readable(milliseconds(5));
  }
}

void CanHand::deactivate() {
  if (mine_)
    for (int i = 0; i < 3; ++i) send_session(SessionMsg::Kind::kStop, 0);
  active_ = false;
}

// ======================================================================== CanPlantLink

CanPlantLink::CanPlantLink(const control::HandModel& hand, const control::SensorLayout& sensors,
                           const CanOptions& options)
    : hand_(hand),
      sensors_(sensors),
      bus_(BusLayout::of(hand, sensors, options.socket.fd ? BusKind::kFd : BusKind::kClassic, !options.key.empty())),
      options_(options),
      socket_(options.socket),
      auth_(make_auth(options)) {
  if (auth_) stats_.authentication = auth_->algorithm();
  staging_.resize(hand.dof());
  ready_.resize(hand.dof());
  const auto n = static_cast<std::size_t>(bus_.node_count());
  int frames = 0;
  for (int i = 0; i < bus_.node_count(); ++i) frames += bus_.state_frames(i);
  tx_.resize(static_cast<std::size_t>(frames));
  node_seq_.assign(n, 0);
  node_parts_.assign(n, 0);
  node_done_seq_.assign(n, -1);
  silenced_.assign(n, 0);
}

void CanPlantLink::send_frame(const canfd_frame& f) {
  if (socket_.write(f))
    ++stats_.frames_tx;
  else
    ++stats_.tx_failed;
}

void CanPlantLink::send_secured(const canfd_frame& f) {
  if (!auth_) {
    send_frame(f);
    return;
  }
  canfd_frame both[2] = {f, {}};
  auth_->protect_companion(f, id::companion(f.can_id & CAN_SFF_MASK), both[1], freshness_clock_us());
  const int sent = std::max(socket_.write_many(both, 2), 0);
  stats_.frames_tx += static_cast<std::uint64_t>(sent);
  stats_.tx_failed += static_cast<std::uint64_t>(2 - sent);
}

void CanPlantLink::on_session(const canfd_frame& f, nanoseconds now) {
  SessionMsg m;
  if (!decode_session(f, m, codec_)) return;
  controller_heard_ = now;
  if (m.kind == SessionMsg::Kind::kActivate && accepted_ != 0 && m.session_id == static_cast<std::uint32_t>(accepted_)) {
    // a repeat of an activation already accepted: answer it here
    SessionMsg a;
    a.kind = SessionMsg::Kind::kAccept;
    a.session_id = m.session_id;
    canfd_frame out;
    encode_session(id::kPlantSession, a, out);
    send_secured(out);
  } else if (m.kind == SessionMsg::Kind::kStop) {
    if (m.session_id != stopped_) message_ = m;
    stopped_ = m.session_id;
    accepted_ = 0;
    // the next activation needs the next controller's Hello
    if (static_cast<std::uint32_t>(peer_hello_.session_id) == m.session_id) peer_hello_complete_ = false;
  } else if (m.kind == SessionMsg::Kind::kActivate) {
    // only once the Hello of that session is complete (the controller repeats it)
    if (peer_hello_complete_ && m.session_id == static_cast<std::uint32_t>(peer_hello_.session_id) && !peer_hello_new_)
      message_ = m;
  } else if (m.kind != SessionMsg::Kind::kAlive) {
    message_ = m;
  }
}

void CanPlantLink::on_command(const canfd_frame& f, nanoseconds now) {
  const FrameId fid = classify(f);
  if (fid.node >= bus_.node_count() || f.len < 1) {
    ++codec_.rejects;
    return;
  }
  if (auth_ && bus_.kind == BusKind::kFd) {
    // authenticated before anything else looks at it: a forged or replayed frame changes nothing
    const int at = bus_.command_auth_at(fid.node);
    const int plain = fd_len_for(at);
    AuthVerdict v;
    if (f.len == bus_.command_len(fid.node))
      v = auth_->check_inline(f, at, freshness_clock_us());
    else if (f.len == plain)
      v = AuthVerdict::kMissing;  // the unauthenticated layout
    else {
      ++codec_.rejects;
      return;
    }
    stats_.auth.count(v);
    if (v != AuthVerdict::kOk) {
      ++commands_refused_;
      return;
    }
  }
  controller_heard_ = now;
  const auto n = static_cast<std::size_t>(fid.node);
  const std::uint8_t seq = f.data[0];
  // the 8-bit sequence in serial-number arithmetic (control::sequence_newer, RFC 1982):
  // a frame not newer than the last command delivered is late or replayed
  if (cmd_any_ && !control::sequence_newer(seq, cmd_seq_, 8)) {
    ++stats_.frames_late;
    return;
  }
  if (node_parts_[n] != 0 && seq != node_seq_[n]) {
    ++stats_.cycles_incomplete;
    node_parts_[n] = 0;
  }
  std::uint8_t s = 0;
  const unsigned bit = decode_command(bus_, f, staging_, s, codec_);
  if (!bit) return;
  node_seq_[n] = seq;
  node_parts_[n] |= bit;
  if (node_parts_[n] != command_parts(bus_, fid.node)) return;
  node_parts_[n] = 0;
  node_done_seq_[n] = seq;
  bool all = true;
  for (int d : node_done_seq_) all = all && d == seq;
  if (!all) return;
  std::uint64_t seq64 = seq;
  if (cmd_any_) {
    const auto d = static_cast<std::uint64_t>(static_cast<std::uint8_t>(seq - static_cast<std::uint8_t>(cmd_seq_)));
    stats_.cycles_lost += d - 1;
    seq64 = cmd_seq_ + d;
  }
  cmd_seq_ = seq64;
  cmd_any_ = true;
  ready_.tau_ff = staging_.tau_ff;
  ready_.q_des = staging_.q_des;
  ready_.qd_des = staging_.qd_des;
  ready_.kp = staging_.kp;
  ready_.kd = staging_.kd;
  ready_.sequence = seq64;
  fresh_ = true;
  ++stats_.cycles;
}

void CanPlantLink::handle(const canfd_frame& f, nanoseconds now) {
  ++stats_.frames_rx;
  const FrameId fid = classify(f);
  switch (fid.kind) {
    case FrameKind::kError: count_error(f, stats_); break;
    case FrameKind::kHello:
      if ((f.can_id & CAN_SFF_MASK) == id::kControllerHello) {
        HelloMsg m;
        if (controller_hellos_.feed(f, m, codec_)) {
          peer_hello_ = m;
          peer_hello_complete_ = true;
          const std::array<std::uint64_t, 3> key = {m.session_id, m.nonce, m.peer_nonce};
          if (key != peer_hello_reported_) peer_hello_new_ = true;
        }
      }
      break;
    case FrameKind::kSession: {
      SessionMsg m;
      if ((f.can_id & CAN_SFF_MASK) != id::kSession || !decode_session(f, m, codec_)) break;
      if (auth_)
        pend(pending_session_, f, now, stats_.auth);
      else
        on_session(f, now);
      break;
    }
    case FrameKind::kAuth: {
      canfd_frame parent;
      if (auth_ && (f.can_id & CAN_SFF_MASK) == id::kSessionAuth &&
          match(pending_session_, f, *auth_, stats_.auth, parent))
        on_session(parent, now);
      break;
    }
    case FrameKind::kCommand: on_command(f, now); break;
    default: break;
  }
}

void CanPlantLink::pump(nanoseconds now) {
  now_ = now;
  pumped_ = true;
  for (int round = 0; round < kMaxFramesPerPump / CanSocket::kBatch; ++round) {
    const int n = socket_.read_many(rx_.data(), CanSocket::kBatch);
    if (n <= 0) break;
    for (int i = 0; i < n; ++i) handle(rx_[static_cast<std::size_t>(i)], now);
    if (n < CanSocket::kBatch) break;
  }
  if (auth_) expire(pending_session_, now, stats_.auth);
  stats_.rejects = codec_.rejects;
  // heartbeats and the hello
  if (now >= next_heartbeat_) {
    for (int n = 0; n < bus_.node_count(); ++n) {
      if (silenced_[static_cast<std::size_t>(n)]) continue;
      HeartbeatMsg hb;
      hb.state = last_state_;
      hb.seq = hb_seq_;
      hb.joints = static_cast<std::uint8_t>(bus_.nodes[static_cast<std::size_t>(n)].dofs.size());
      hb.hand_hash = bus_.hand_hash;
      canfd_frame out;
      encode_heartbeat(n, hb, out);
      send_secured(out);
    }
    ++hb_seq_;
    next_heartbeat_ = now + kAlivePeriod;
  }
  if (mine_ && now >= next_hello_) {
    for (const canfd_frame& h : hello_frames_) send_frame(h);
    next_hello_ = now + kHelloPeriod;
  }
}

void CanPlantLink::offer_hello(const hil::Hello& mine) {
  mine_ = mine;
  encode_hello(id::kPlantHello, hello_msg(mine, bus_.kind), hello_frames_.data());
  next_hello_ = nanoseconds(0);
  pump(hil::monotonic_now());
}

void CanPlantLink::send(const hil::SessionMessage& m) {
  SessionMsg s;
  s.session_id = static_cast<std::uint32_t>(m.session_id);
  switch (m.kind) {
    case hil::SessionMessage::Kind::kAccept:
      s.kind = SessionMsg::Kind::kAccept;
      accepted_ = m.session_id;
      // a new controller counts its commands from 1 again: forget the last session's
      // sequence, or its first 128 commands would look late
      cmd_any_ = false;
      fresh_ = false;
      std::fill(node_parts_.begin(), node_parts_.end(), 0u);
      std::fill(node_done_seq_.begin(), node_done_seq_.end(), -1);
      break;
    case hil::SessionMessage::Kind::kRefuse:
      s.kind = SessionMsg::Kind::kRefuse;
      s.reason = static_cast<std::uint8_t>(RefuseCode::kHandshake);
      break;
    default: return;  // kActivate and kStop go the other way
  }
  canfd_frame out;
  for (int i = 0; i < 2; ++i) {
    encode_session(id::kPlantSession, s, out);
    send_secured(out);
  }
}

void CanPlantLink::pump_once() {
  // one drain per cycle (publish_state ends a cycle); a caller that never publishes still
  // gets a fresh drain every few calls
  if (!pumped_ || ++pumps_skipped_ > 8) {
    pumps_skipped_ = 0;
    pump(hil::monotonic_now());
  }
}

std::optional<hil::Hello> CanPlantLink::poll_peer_hello() {
  pump_once();
  if (!peer_hello_new_) return std::nullopt;
  peer_hello_new_ = false;
  peer_hello_reported_ = {peer_hello_.session_id, peer_hello_.nonce, peer_hello_.peer_nonce};
  return hello_from(peer_hello_, hil::Role::kController, socket_.iface(), mine_);
}

std::optional<hil::SessionMessage> CanPlantLink::poll_message() {
  pump_once();
  if (!message_) return std::nullopt;
  hil::SessionMessage m;
  m.from = hil::Role::kController;
  switch (message_->kind) {
    case SessionMsg::Kind::kActivate: m.kind = hil::SessionMessage::Kind::kActivate; break;
    case SessionMsg::Kind::kStop: m.kind = hil::SessionMessage::Kind::kStop; break;
    default: m.kind = hil::SessionMessage::Kind::kRefuse; break;
  }
  // the bus carries the low 32 bits of the session id; the Hello carried all of it
  m.session_id = message_->session_id == static_cast<std::uint32_t>(peer_hello_.session_id) ? peer_hello_.session_id
                                                                                            : message_->session_id;
  message_.reset();
  return m;
}

bool CanPlantLink::take_command(control::HandCommand& out) {
  pump_once();
  if (!fresh_) return false;
  fresh_ = false;
  out.tau_ff = ready_.tau_ff;
  out.q_des = ready_.q_des;
  out.qd_des = ready_.qd_des;
  out.kp = ready_.kp;
  out.kd = ready_.kd;
  out.sequence = ready_.sequence;
  out.stamp = now_;
  return true;
}

void CanPlantLink::publish_state(const control::SensorFrame& frame, std::uint64_t echoed_command_sequence,
                                 control::HandState state) {
  const NodeState ns = node_state_of(state);
  last_state_ = ns;
  const auto echo = static_cast<std::uint8_t>(echoed_command_sequence);
  ++state_seq_;
  int count = 0;
  for (int n = 0; n < bus_.node_count(); ++n) {
    if (silenced_[static_cast<std::size_t>(n)]) continue;
    count += encode_state(bus_, n, frame, state_seq_, echo, ns, tx_.data() + count, codec_);
  }
  const int sent = socket_.write_many(tx_.data(), count);
  stats_.frames_tx += static_cast<std::uint64_t>(sent);
  stats_.tx_failed += static_cast<std::uint64_t>(count - sent);
  stats_.saturated = codec_.saturated;
  pumped_ = false;
}

bool CanPlantLink::peer_alive() const {
  return controller_heard_.count() >= 0 && now_ - controller_heard_ <= options_.liveliness_timeout;
}

}  // namespace dexphase::bridge::can
