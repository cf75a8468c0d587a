// The hand side of the DDS bridge. DdsPlantLink is the hil::PlantLink over DDS: state out
// (dds_write on the caller's thread, allocation-free), commands in (a listener into a
// lock-free mailbox), the session
// channel and the controller's liveliness. DdsPlantServer serves any control::HandBackend
// (the Bullet world's SimHand, a hand's own driver) over it with hil::PlantSession:
// handshake, lifecycle, command watchdog, real-time loop, timing.
#pragma once

#include <functional>
#include <memory>

#include "dexphase/bridge/dds/dds_options.hpp"
#include "dexphase/hil/link.hpp"
#include "dexphase/hil/plant_session.hpp"

namespace dexphase::bridge::dds {

class DdsPlantLink : public hil::PlantLink {
 public:
  DdsPlantLink(const DdsOptions& options, const control::SensorLayout& layout);
  ~DdsPlantLink() override;
  DdsPlantLink(const DdsPlantLink&) = delete;
  DdsPlantLink& operator=(const DdsPlantLink&) = delete;

  void offer_hello(const hil::Hello& mine) override;
  void send(const hil::SessionMessage& m) override;
  std::optional<hil::Hello> poll_peer_hello() override;
  std::optional<hil::SessionMessage> poll_message() override;
  bool take_command(control::HandCommand& out) override;
  CommandOrigin command_origin() const override;
  std::uint64_t commands_from_others() const override;
  void report_refused(std::uint64_t total) override;
  void publish_state(const control::SensorFrame& frame, std::uint64_t echoed_command_sequence,
                     control::HandState state) override;
  bool peer_alive() const override;

  // Commands received so far, and a wait until more than `seen` arrived or `timeout`
  // passed (not realtime; benchmarks).
  std::uint64_t commands_received() const;
  bool wait_for_command(std::uint64_t seen, std::chrono::nanoseconds timeout);
  // Accept commands of `session_id` without the session handshake (benchmarks only).
  void accept_session(std::uint64_t session_id);
  // Called on Cyclone's receive thread right after each command reached the mailbox, for
  // a driver that answers each command as it arrives (event-driven, like ddsperf's pong)
  // instead of on its own clock: it may take_command() and publish_state() there. Set
  // before commands flow (not synchronised with the listener); null: none.
  void set_command_hook(void (*hook)(void*), void* arg);

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

class DdsPlantServer {
 public:
  // `hand` (and whatever `advance` steps) must outlive the server.
  DdsPlantServer(control::HandBackend& hand, hil::Hello mine, const hil::PlantOptions& plant,
                 const DdsOptions& dds, hil::SessionLog* log, std::function<void()> advance = {});
  hil::PlantResult run(const std::atomic<bool>* stop);
  DdsPlantLink& link() { return link_; }

 private:
  DdsPlantLink link_;
  hil::PlantSession session_;
};

}  // namespace dexphase::bridge::dds
