#include "dexphase/bridge/dds/dds_hand.hpp"

#include <unistd.h>

#include <array>
#include <random>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "dexphase/bridge/dds/codec.hpp"
#include "dexphase/hil/mailbox.hpp"
#include "dexphase/hil/rt_loop.hpp"
#include "participant.hpp"

namespace dexphase::bridge::dds {

struct DdsHand::Impl {
  struct Rx {
    dexphase_msg_HandState msg{};
    std::chrono::nanoseconds received{0};
  };

  Impl(const DdsOptions& o, const control::SensorLayout& l) : layout(l), part(o) {}
  ~Impl() {
    sender.stop();
    part.close();  // waits for listeners: nothing below is touched afterwards
  }

  control::SensorLayout layout;
  detail::Participant part;
  dds_entity_t state_reader = 0, heartbeat_reader = 0;
  dds_entity_t command_writer = 0, hello_writer = 0, session_writer = 0, event_writer = 0, heartbeat_writer = 0;

  hil::Mailbox<Rx> rx;
  dexphase_msg_HandCommand tx{};  // the tick's command sample
  // event records: single producer (tick), single consumer (sender)
  struct Published {
    control::Record record;
    const char* safe_reason = nullptr;
  };
  std::array<Published, 1024> events{};
  std::atomic<std::uint64_t> ev_head{0}, ev_tail{0};
  const control::Task* task = nullptr;

  detail::Sender sender;
  detail::PeerHandshake handshake;  // the other side's Hellos and session messages
  detail::Signal state_signal;
  std::atomic<std::uint64_t> rx_session{0};
  std::atomic<bool> alive{false};
  detail::PeerHeartbeat heartbeat;  // the other side's heartbeats
  std::atomic<std::uint64_t> bad{0};
  std::atomic<std::uint64_t> heartbeats{0};
  // one hand side per session: the participant of the plant whose Hello we answered
  // (set by offer_hello, 0 before); state samples of any other writer are dropped
  std::atomic<std::uint64_t> plant_participant{0};
  std::atomic<std::uint64_t> foreign_states{0};
  detail::SenderCache state_sender;  // the state listener's own
  std::vector<std::uint64_t> returned_nonces;  // wait_peer_hello's (the caller's thread)

  // tick side
  std::atomic<bool> local_active{false};
  // set by offer_hello / activate_without_handshake, read by the tick and by the sender
  // thread (heartbeats, events): atomic
  std::atomic<std::uint64_t> session_id{0};
  StateMeta last_meta;
  std::uint64_t last_frame_seq = ~std::uint64_t{0};
  std::chrono::nanoseconds received_at{-1};

  void send(const hil::SessionMessage& m) {
    dexphase_msg_Session s{};
    encode_session(m, s);
    dds_write(session_writer, &s);
  }
};

namespace {

void on_state(dds_entity_t rd, void* arg) {
  DEXPHASE_LISTENER_SCOPE();
  auto* s = static_cast<DdsHand::Impl*>(arg);
  for (;;) {
    DdsHand::Impl::Rx& b = s->rx.back();
    void* buf[1] = {&b.msg};
    dds_sample_info_t info;
    if (dds_take(rd, buf, &info, 1, 1) <= 0) break;
    if (!info.valid_data) continue;
    const std::uint64_t plant = s->plant_participant.load(std::memory_order_acquire);
    if (plant != 0 && s->state_sender.of(rd, info.publication_handle) != plant) {
      s->foreign_states.fetch_add(1, std::memory_order_relaxed);  // another hand side's frame
      continue;
    }
    b.received = hil::monotonic_now();
    s->rx_session.store(b.msg.session_id, std::memory_order_release);
    s->rx.publish();
    s->state_signal.bump();
  }
}

}  // namespace

DdsHand::DdsHand(const DdsOptions& options, const control::SensorLayout& layout)
    : impl_(std::make_unique<Impl>(options, layout)) {
  Impl& s = *impl_;
  const detail::Participant& p = s.part;
  s.rx.init(Impl::Rx{});

  dds_listener_t* l = dds_create_listener(&s);
  dds_lset_data_available(l, on_state);
  dds_lset_liveliness_changed(l, detail::on_writer_liveliness<DdsHand::Impl>);
  s.state_reader = p.reader(p.topics().state, p.stream_qos(false), l);
  dds_delete_listener(l);
  s.heartbeat.peer_role = 1;
  s.heartbeat_reader = detail::heartbeat_reader(p, s.heartbeat);
  s.handshake.peer_role = 1;
  detail::handshake_readers(p, s.handshake);

  s.command_writer = p.writer(p.topics().command, p.stream_qos(true));
  s.hello_writer = p.writer(p.topics().hello, p.hello_qos());
  s.session_writer = p.writer(p.topics().session, p.session_qos());
  s.event_writer = p.writer(p.topics().events, p.events_qos(true));
  s.heartbeat_writer = p.writer(p.topics().heartbeat, p.heartbeat_qos(true));

  s.sender.start(
      [&s] {
        const std::uint64_t head = s.ev_head.load(std::memory_order_acquire);
        std::uint64_t tail = s.ev_tail.load(std::memory_order_relaxed);
        for (; tail < head; ++tail) {
          dexphase_msg_Event e{};
          const Impl::Published& pub = s.events[tail % s.events.size()];
          encode_event(pub.record, s.task, s.session_id, e, pub.safe_reason);
          dds_write(s.event_writer, &e);
        }
        s.ev_tail.store(tail, std::memory_order_release);
      },
      [&s] {
        dexphase_msg_Heartbeat h{};
        h.role = 0;
        h.session_id = s.session_id;
        h.count = s.heartbeats.fetch_add(1);
        h.stamp_ns = hil::monotonic_now().count();
        h.state = encode_hand_state(s.local_active.load() ? control::HandState::kActive : control::HandState::kInactive);
        dds_write(s.heartbeat_writer, &h);
      },
      std::chrono::milliseconds(100), p.thread_priority());
}

DdsHand::~DdsHand() {
  try {
    deactivate();
  } catch (...) {
  }
}

void DdsHand::set_task(const control::Task* task) { impl_->task = task; }

control::SensorLayout DdsHand::layout() const { return impl_->layout; }

void DdsHand::offer_hello(const hil::Hello& mine) {
  Impl& s = *impl_;
  std::uint64_t id = mine.session_id;
  if (id == 0) {
    std::random_device rd;
    id = (static_cast<std::uint64_t>(rd()) << 32) ^ rd() ^ static_cast<std::uint64_t>(getpid());
  }
  s.session_id.store(id);
  // from now on, only the answered plant's state samples count
  if (mine.peer_nonce != 0)
    if (const std::uint64_t who = s.handshake.hello_senders.find(mine.peer_nonce); who != 0)
      s.plant_participant.store(who, std::memory_order_release);
  hil::Hello h = mine;
  h.session_id = id;
  dexphase_msg_Hello m{};
  encode_hello(h, m);
  dds_write(s.hello_writer, &m);
}

std::optional<hil::Hello> DdsHand::wait_peer_hello(std::chrono::nanoseconds timeout) {
  Impl& s = *impl_;
  std::optional<hil::Hello> h = s.handshake.hellos.wait(timeout, [&s](const hil::Hello& x) {
    if (x.role != hil::Role::kPlant) return false;
    for (std::uint64_t n : s.returned_nonces)
      if (n == x.nonce) return false;
    return true;
  });
  if (h) s.returned_nonces.push_back(h->nonce);
  return h;
}

void DdsHand::refuse(const std::string& reason) {
  impl_->send({hil::SessionMessage::Kind::kRefuse, hil::Role::kController, impl_->session_id, reason});
}

bool DdsHand::activate(std::string* why) {
  Impl& s = *impl_;
  const std::uint64_t id = s.session_id;
  const auto timeout = s.part.options().activation_timeout;
  s.send({hil::SessionMessage::Kind::kActivate, hil::Role::kController, id, ""});
  const std::optional<hil::SessionMessage> m = s.handshake.messages.wait(timeout, [id](const hil::SessionMessage& x) {
    return x.session_id == id &&
           (x.kind == hil::SessionMessage::Kind::kAccept || x.kind == hil::SessionMessage::Kind::kRefuse);
  });
  if (!m) {
    if (why) *why = "the hand side did not answer the activation within " +
                    std::to_string(std::chrono::duration<double>(timeout).count()) + " s";
    return false;
  }
  if (m->kind == hil::SessionMessage::Kind::kRefuse) {
    if (why) *why = m->reason;
    return false;
  }
  // the first frame of this session
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (s.rx_session.load(std::memory_order_acquire) != id) {
    if (std::chrono::steady_clock::now() > until) {
      if (why) *why = "the hand side accepted but sent no sensor frame of the session";
      return false;
    }
    s.state_signal.wait_past(s.state_signal.count(), std::chrono::milliseconds(20));
  }
  s.last_meta = StateMeta{0, id, control::HandState::kActive};
  s.local_active.store(true);
  return true;
}

void DdsHand::activate_without_handshake(std::uint64_t session_id) {
  Impl& s = *impl_;
  s.session_id = session_id;
  s.last_meta = StateMeta{0, session_id, control::HandState::kActive};
  s.local_active.store(true);
}

void DdsHand::deactivate() {
  Impl& s = *impl_;
  // the sender thread encodes the published records with the task's names (set_task): let
  // it send every one before the session ends, so that the task may go away after this
  // (its store of ev_tail orders those reads before the load here; at most 2 s)
  for (int i = 0; i < 2000 && s.ev_tail.load(std::memory_order_acquire) < s.ev_head.load(std::memory_order_relaxed); ++i) {
    s.sender.wake();
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  if (!s.local_active.exchange(false)) return;
  // the stop travels on another topic than the records, and DDS orders only each writer's
  // own samples: wait until every matched reader (a monitor) acknowledged the records
  // before the stop can overtake them (at most 1 s: a stalled reader does not hold the
  // end of a session)
  dds_wait_for_acks(s.event_writer, DDS_SECS(1));
  s.send({hil::SessionMessage::Kind::kStop, hil::Role::kController, s.session_id, "the controller ended the session"});
}

control::HandState DdsHand::state() const {
  const Impl& s = *impl_;
  if (!s.local_active.load(std::memory_order_relaxed)) return control::HandState::kInactive;
  if (s.last_meta.session_id != s.session_id) return control::HandState::kInactive;
  return s.last_meta.state;
}

bool DdsHand::read(control::SensorFrame& out) {
  Impl& s = *impl_;
  if (!s.rx.fetch()) return false;
  const Impl::Rx& r = s.rx.front();
  StateMeta meta;
  if (!decode_state(r.msg, out, meta)) {
    s.bad.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  s.last_meta = meta;
  if (r.msg.frame_seq == s.last_frame_seq) return false;
  s.last_frame_seq = r.msg.frame_seq;
  s.received_at = r.received;
  return true;
}

bool DdsHand::write(const control::HandCommand& cmd) {
  Impl& s = *impl_;
  if (!s.local_active.load(std::memory_order_relaxed)) return false;
  if (!encode_command(cmd, s.session_id, s.tx)) return false;
  // on the calling thread: the stream's pooled serdata make this allocation-free
  return dds_write(s.command_writer, &s.tx) == DDS_RETCODE_OK;
}

bool DdsHand::peer_alive() const {
  return impl_->alive.load(std::memory_order_acquire) && impl_->heartbeat.ok();
}
std::uint64_t DdsHand::echoed_command_sequence() const { return impl_->last_meta.command_sequence; }
std::chrono::nanoseconds DdsHand::received_at() const { return impl_->received_at; }

void DdsHand::publish_record(const control::Record& record, const char* safe_reason) {
  Impl& s = *impl_;
  const std::uint64_t head = s.ev_head.load(std::memory_order_relaxed);
  if (head - s.ev_tail.load(std::memory_order_acquire) >= s.events.size()) return;  // full: dropped
  s.events[head % s.events.size()] = Impl::Published{record, safe_reason};
  s.ev_head.store(head + 1, std::memory_order_release);
  s.sender.wake();
}

std::uint64_t DdsHand::states_received() const { return impl_->state_signal.count(); }
bool DdsHand::wait_for_state(std::uint64_t seen, std::chrono::nanoseconds timeout) {
  return impl_->state_signal.wait_past(seen, timeout);
}

std::uint64_t DdsHand::deadline_misses() const { return impl_->heartbeat.deadline_misses.load(); }
std::uint64_t DdsHand::bad_samples() const { return impl_->bad.load(); }
std::uint64_t DdsHand::foreign_states() const { return impl_->foreign_states.load(); }
std::int64_t DdsHand::hand_commands_refused() const {
  return static_cast<std::int64_t>(impl_->heartbeat.commands_refused.load(std::memory_order_relaxed));
}

}  // namespace dexphase::bridge::dds
