#include "dexphase/bridge/can/can_hand.hpp"

#include <linux/can/error.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "dexphase/control/core/command_guard.hpp"
#include "dexphase/hil/rt_loop.hpp"

#include "link_common.hpp"

namespace dexphase::bridge::can {

using namespace detail;  // the links' shared helpers
using std::chrono::milliseconds;
using std::chrono::nanoseconds;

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
  hand_refused_ = std::max<std::int64_t>(hand_refused_, hb.commands_refused);
}

std::int64_t CanHand::hand_commands_refused() const { return hand_refused_; }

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
    if (k > 0 && auth_ && bus_.kind == BusKind::kFd) auth_->protect_inline(tx_[static_cast<std::size_t>(count)], bus_.command_auth_at(n), now_us);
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
  const HelloMsg m = hello_msg(*mine_, bus_);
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
      return hello_from(m, hil::Role::kPlant, socket_.iface(), mine_, bus_);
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
              hil::handshake_mismatch(*mine_, hello_from(*peer_hello_, hil::Role::kPlant, socket_.iface(), mine_, bus_));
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

}  // namespace dexphase::bridge::can
