// CanPlantLink: the hand side of a HIL session over SocketCAN (hil/link.hpp), serving any
// HandBackend through hil::PlantSession; it only moves frames: node state and sensor
// frames out, commands in (authenticated on CAN FD with a key), HELLO and SESSION traffic
// both ways. The controller side is can_hand.hpp; docs/can-protocol.md has the bus.
#pragma once

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dexphase/bridge/can/can_link.hpp"

namespace dexphase::bridge::can {

// Hand side. `silence_node(n)` stops node n's frames (a node that fell silent; for tests
// of the controller's watchdog).
class CanPlantLink : public hil::PlantLink {
 public:
  CanPlantLink(const control::HandModel& hand, const control::SensorLayout& sensors, const CanOptions& options);

  void offer_hello(const hil::Hello& mine) override;
  void send(const hil::SessionMessage& m) override;
  std::optional<hil::Hello> poll_peer_hello() override;
  std::optional<hil::SessionMessage> poll_message() override;
  bool take_command(control::HandCommand& out) override;
  // CAN command frames carry no session id: the commands are the accepted session's
  CommandOrigin command_origin() const override { return {accepted_, -1}; }
  // With a key on CAN FD: the command frames refused by authentication (bad MAC, replay,
  // missing MAC): not the session's controller's commands (the plant counts them as
  // wrong_sender). 0 on classic CAN (no MAC there) and without a key.
  std::uint64_t commands_from_others() const override { return commands_refused_; }
  // the plant's count of refused commands, sent in every HEARTBEAT (saturating at 2^32 - 1)
  void report_refused(std::uint64_t total) override {
    refused_ = static_cast<std::uint32_t>(std::min<std::uint64_t>(total, 0xffffffffu));
  }
  void publish_state(const control::SensorFrame& frame, std::uint64_t echoed_command_sequence,
                     control::HandState state) override;
  bool peer_alive() const override;

  void silence_node(int node) { silenced_.at(static_cast<std::size_t>(node)) = 1; }
  const BusLayout& bus() const { return bus_; }
  const CanStats& stats() const { return stats_; }

 private:
  void pump(std::chrono::nanoseconds now);
  void pump_once();
  void handle(const canfd_frame& f, std::chrono::nanoseconds now);
  void on_session(const canfd_frame& f, std::chrono::nanoseconds now);
  void on_command(const canfd_frame& f, std::chrono::nanoseconds now);
  void send_frame(const canfd_frame& f);
  // a SESSION or HEARTBEAT frame, followed by its AUTH companion on a secured bus
  void send_secured(const canfd_frame& f);

  control::HandModel hand_;
  control::SensorLayout sensors_;
  BusLayout bus_;
  CanOptions options_;
  CanSocket socket_;

  std::optional<hil::Hello> mine_;
  std::array<canfd_frame, kHelloFrames> hello_frames_{};
  HelloAssembler controller_hellos_;
  HelloMsg peer_hello_;  // the controller's Hello completed last
  bool peer_hello_complete_ = false;
  // session id, nonce and peer nonce of the last Hello handed out
  std::array<std::uint64_t, 3> peer_hello_reported_{};
  bool peer_hello_new_ = false;
  std::unique_ptr<Authenticator> auth_;
  PendingAuth pending_session_;
  std::uint64_t commands_refused_ = 0;  // command frames refused by authentication
  std::uint32_t refused_ = 0;           // report_refused(): in the heartbeats
  std::optional<SessionMsg> message_;  // the newest session message not handed out
  std::uint64_t accepted_ = 0;         // session id (low 32 bits) accepted last, to answer repeats
  std::uint64_t stopped_ = 0;

  control::HandCommand staging_, ready_;
  bool fresh_ = false;
  std::vector<std::uint8_t> node_seq_;
  std::vector<unsigned> node_parts_;
  std::vector<int> node_done_seq_;
  std::uint64_t cmd_seq_ = 0;
  bool cmd_any_ = false;
  std::chrono::nanoseconds controller_heard_{-1};
  std::chrono::nanoseconds now_{0};

  std::vector<std::uint8_t> silenced_;
  std::uint8_t state_seq_ = 0, hb_seq_ = 0;
  NodeState last_state_ = NodeState::kInactive;
  std::chrono::nanoseconds next_heartbeat_{0}, next_hello_{0};
  std::vector<canfd_frame> tx_;
  std::array<canfd_frame, CanSocket::kBatch> rx_{};
  bool pumped_ = false;  // the socket was drained this cycle (publish_state ends a cycle)
  int pumps_skipped_ = 0;
  CodecCounters codec_;
  CanStats stats_;
};

}  // namespace dexphase::bridge::can

namespace dexphase::bridge {
using CanPlantLink = can::CanPlantLink;
}  // namespace dexphase::bridge
