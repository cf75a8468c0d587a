#include "dexphase/bridge/can/can_plant_link.hpp"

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
  // a node with no joint of its own (its finger's joints are on an earlier node) takes no command
  if (fid.node >= bus_.node_count() || bus_.command_frames(fid.node) == 0 || f.len < 1) {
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
  // the command is whole when every node that takes commands has this cycle's
  bool all = true;
  for (int i = 0; i < bus_.node_count(); ++i)
    all = all && (bus_.command_frames(i) == 0 || node_done_seq_[static_cast<std::size_t>(i)] == seq);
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
  ready_.marks = staging_.marks;  // the world marks (CAN FD; classic: 0)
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
      hb.commands_refused = refused_;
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
  encode_hello(id::kPlantHello, hello_msg(mine, bus_), hello_frames_.data());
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
  return hello_from(peer_hello_, hil::Role::kController, socket_.iface(), mine_, bus_);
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
  out.marks = ready_.marks;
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
