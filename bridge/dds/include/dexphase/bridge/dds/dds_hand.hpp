// DdsHand: the controller's side of the DDS bridge, a control::HandBackend (through
// hil::ControllerLink) for whatever hand answers on the bus: a plant process, or a hand's
// own driver speaking the protocol of docs/hil.md.
//
// Off the tick path: a Cyclone listener takes each state sample into a lock-free mailbox
// (the newest wins) and watches the hand's liveliness and deadline; a sender thread writes
// heartbeats and event records. On the tick path read() decodes the newest sample from
// the mailbox and write() encodes the command and calls dds_write on the calling thread:
// the command stream's pooled sertype (stream_type.hpp) makes that allocation-free (no
// heap, no thread hand-off; Cyclone's writer lock, short and taken by its own threads
// only, and one UDP send, which does not wait for the receiver).
#pragma once

#include <memory>

#include "dexphase/bridge/dds/dds_options.hpp"
#include "dexphase/hil/link.hpp"

namespace dexphase::control {
class Task;
}

namespace dexphase::bridge::dds {

class DdsHand : public hil::ControllerLink {
 public:
  // Joins the domain and creates the endpoints (not realtime). Throws std::runtime_error
  // with Cyclone's message when DDS cannot start.
  DdsHand(const DdsOptions& options, const control::SensorLayout& layout);
  ~DdsHand() override;
  DdsHand(const DdsHand&) = delete;
  DdsHand& operator=(const DdsHand&) = delete;

  // names for the event records published on <prefix>/events (may be null)
  void set_task(const control::Task* task);

  // HandBackend
  control::SensorLayout layout() const override;
  bool activate(std::string* why) override;
  void deactivate() override;
  control::HandState state() const override;
  bool read(control::SensorFrame& out) override;
  bool write(const control::HandCommand& cmd) override;

  // ControllerLink
  void offer_hello(const hil::Hello& mine) override;
  std::optional<hil::Hello> wait_peer_hello(std::chrono::nanoseconds timeout) override;
  void refuse(const std::string& reason) override;
  bool peer_alive() const override;
  std::uint64_t echoed_command_sequence() const override;
  std::chrono::nanoseconds received_at() const override;
  void publish_record(const control::Record& record, const char* safe_reason) override;

  // Active for `session_id` without the session handshake (benchmarks only: the hand side
  // must accept the same id, DdsPlantLink::accept_session).
  void activate_without_handshake(std::uint64_t session_id);

  // State samples received so far, and a wait until more than `seen` arrived or `timeout`
  // passed (not realtime; benchmarks and set-up).
  std::uint64_t states_received() const;
  bool wait_for_state(std::uint64_t seen, std::chrono::nanoseconds timeout);
  // Deadlines of the hand side's heartbeats missed (docs/hil.md), samples refused by the codec
  // (wrong layout).
  std::uint64_t deadline_misses() const;
  // state samples dropped because another participant than the answered plant wrote them
  std::uint64_t foreign_states() const;
  std::int64_t hand_commands_refused() const override;
  std::uint64_t bad_samples() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace dexphase::bridge::dds
