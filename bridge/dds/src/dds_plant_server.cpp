#include "dexphase/bridge/dds/dds_plant_server.hpp"

#include <array>
#include <mutex>
#include <utility>

#include "dexphase/bridge/dds/codec.hpp"
#include "dexphase/hil/mailbox.hpp"
#include "dexphase/hil/rt_loop.hpp"
#include "participant.hpp"

namespace dexphase::bridge::dds {

struct DdsPlantLink::Impl {
  Impl(const DdsOptions& o, const control::SensorLayout& l) : layout(l), part(o) {}
  ~Impl() {
    sender.stop();
    part.close();
  }

  control::SensorLayout layout;
  detail::Participant part;
  dds_entity_t command_reader = 0, heartbeat_reader = 0;
  dds_entity_t state_writer = 0, hello_writer = 0, session_writer = 0, heartbeat_writer = 0;

  hil::Mailbox<dexphase_msg_HandCommand> rx;
  dexphase_msg_HandState tx{};  // the tick's state sample
  detail::Sender sender;
  detail::PeerHandshake handshake;  // the other side's Hellos and session messages
  detail::Signal command_signal;
  std::atomic<bool> alive{false};
  detail::PeerHeartbeat heartbeat;  // the other side's heartbeats
  std::atomic<std::uint64_t> accepted{0};
  std::atomic<std::uint64_t> bad{0};
  std::atomic<std::uint64_t> heartbeats{0};
  std::atomic<std::uint8_t> state{0};
  // one owner per session: the participant of the controller whose session was accepted
  // (0 before); command samples of any other writer are dropped and counted
  std::atomic<std::uint64_t> owner{0};
  std::atomic<std::uint64_t> from_others{0};
  std::atomic<std::uint64_t> refused{0};  // the session's count (report_refused), in heartbeats
  detail::SenderCache command_sender;  // the command listener's own
  hil::PlantLink::CommandOrigin origin;  // of the command take_command returned last
  void (*hook)(void*) = nullptr;
  void* hook_arg = nullptr;
};

namespace {

void on_command(dds_entity_t rd, void* arg) {
  DEXPHASE_LISTENER_SCOPE();
  auto* s = static_cast<DdsPlantLink::Impl*>(arg);
  for (;;) {
    void* buf[1] = {&s->rx.back()};
    dds_sample_info_t info;
    if (dds_take(rd, buf, &info, 1, 1) <= 0) break;
    if (!info.valid_data) continue;
    const std::uint64_t owner = s->owner.load(std::memory_order_acquire);
    if (owner != 0 && s->command_sender.of(rd, info.publication_handle) != owner) {
      // not the session's controller: never displaces its command (counted: wrong_sender)
      s->from_others.fetch_add(1, std::memory_order_relaxed);
      s->command_signal.bump();
      continue;
    }
    s->rx.publish();
    s->command_signal.bump();
    if (s->hook) s->hook(s->hook_arg);
  }
}

}  // namespace

DdsPlantLink::DdsPlantLink(const DdsOptions& options, const control::SensorLayout& layout)
    : impl_(std::make_unique<Impl>(options, layout)) {
  Impl& s = *impl_;
  const detail::Participant& p = s.part;
  s.rx.init(dexphase_msg_HandCommand{});

  dds_listener_t* l = dds_create_listener(&s);
  dds_lset_data_available(l, on_command);
  dds_lset_liveliness_changed(l, detail::on_writer_liveliness<DdsPlantLink::Impl>);
  s.command_reader = p.reader(p.topics().command, p.stream_qos(false), l);
  dds_delete_listener(l);
  s.heartbeat.peer_role = 0;
  s.heartbeat_reader = detail::heartbeat_reader(p, s.heartbeat);
  s.handshake.peer_role = 0;
  detail::handshake_readers(p, s.handshake);

  s.state_writer = p.writer(p.topics().state, p.stream_qos(true));
  s.hello_writer = p.writer(p.topics().hello, p.hello_qos());
  s.session_writer = p.writer(p.topics().session, p.session_qos(1));
  s.heartbeat_writer = p.writer(p.topics().heartbeat, p.heartbeat_qos(true));

  s.sender.start(
      {},
      [&s] {
        dexphase_msg_Heartbeat h{};
        h.role = 1;
        h.session_id = s.accepted.load();
        h.count = s.heartbeats.fetch_add(1);
        h.stamp_ns = hil::monotonic_now().count();
        h.state = s.state.load();
        h.commands_refused = s.refused.load(std::memory_order_relaxed);
        dds_write(s.heartbeat_writer, &h);
      },
      std::chrono::milliseconds(100), p.thread_priority());
}

DdsPlantLink::~DdsPlantLink() = default;

void DdsPlantLink::offer_hello(const hil::Hello& mine) {
  dexphase_msg_Hello m{};
  encode_hello(mine, m);
  dds_write(impl_->hello_writer, &m);
}

void DdsPlantLink::send(const hil::SessionMessage& m) {
  Impl& s = *impl_;
  if (m.kind == hil::SessionMessage::Kind::kAccept) {
    // the accepted session's controller owns the hand: its participant is the only sender
    s.owner.store(s.handshake.hello_senders.find(m.session_id), std::memory_order_release);
    s.accepted.store(m.session_id);
  }
  dexphase_msg_Session out{};
  encode_session(m, out);
  dds_write(s.session_writer, &out);
}

std::optional<hil::Hello> DdsPlantLink::poll_peer_hello() { return impl_->handshake.hellos.pop(); }
std::optional<hil::SessionMessage> DdsPlantLink::poll_message() { return impl_->handshake.messages.pop(); }

bool DdsPlantLink::take_command(control::HandCommand& out) {
  Impl& s = *impl_;
  if (!s.rx.fetch()) return false;
  const dexphase_msg_HandCommand& m = s.rx.front();
  // every sample goes to the plant's check (hil::PlantSession), which refuses and counts
  // a wrong session, an old sequence, a wrong size, non-finite or out-of-range values
  s.origin.session_id = m.session_id;
  s.origin.dof = m.dof;
  std::uint64_t session = 0;
  if (!decode_command(m, out, session)) {
    s.bad.fetch_add(1, std::memory_order_relaxed);
    out.sequence = m.sequence_number;
  }
  return true;
}

hil::PlantLink::CommandOrigin DdsPlantLink::command_origin() const { return impl_->origin; }
void DdsPlantLink::report_refused(std::uint64_t total) { impl_->refused.store(total, std::memory_order_relaxed); }
std::uint64_t DdsPlantLink::commands_from_others() const {
  return impl_->from_others.load(std::memory_order_relaxed);
}

void DdsPlantLink::publish_state(const control::SensorFrame& frame, std::uint64_t echoed_command_sequence,
                                 control::HandState state) {
  Impl& s = *impl_;
  StateMeta meta;
  meta.command_sequence = echoed_command_sequence;
  meta.state = state;
  meta.session_id = state == control::HandState::kInactive ? 0 : s.accepted.load(std::memory_order_relaxed);
  s.state.store(encode_hand_state(state), std::memory_order_relaxed);
  if (!encode_state(frame, meta, s.tx)) {
    s.bad.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  // on the calling thread: the stream's pooled serdata make this allocation-free
  dds_write(s.state_writer, &s.tx);
}

bool DdsPlantLink::peer_alive() const {
  return impl_->alive.load(std::memory_order_acquire) && impl_->heartbeat.ok();
}

std::uint64_t DdsPlantLink::commands_received() const { return impl_->command_signal.count(); }
bool DdsPlantLink::wait_for_command(std::uint64_t seen, std::chrono::nanoseconds timeout) {
  return impl_->command_signal.wait_past(seen, timeout);
}
void DdsPlantLink::accept_session(std::uint64_t session_id) { impl_->accepted.store(session_id); }
void DdsPlantLink::set_command_hook(void (*hook)(void*), void* arg) {
  impl_->hook_arg = arg;
  impl_->hook = hook;
}

DdsPlantServer::DdsPlantServer(control::HandBackend& hand, hil::Hello mine, const hil::PlantOptions& plant,
                               const DdsOptions& dds, hil::SessionLog* log, std::function<void()> advance)
    : link_(dds, mine.layout), session_(link_, hand, mine, plant, log, std::move(advance)) {}

hil::PlantResult DdsPlantServer::run(const std::atomic<bool>* stop) { return session_.run(stop); }

}  // namespace dexphase::bridge::dds
