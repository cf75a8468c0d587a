// The CAN links of a HIL session (hil/link.hpp): CanHand, the hand as the controller sees
// it over SocketCAN, and CanPlantLink, the hand side serving any HandBackend. The session
// logic (handshake check, lifecycle, watchdogs, real-time loop, timing, log) is
// hil::ControllerSession / hil::PlantSession; these classes only move frames.
//
// On the bus (docs/can-protocol.md): both sides repeat their HELLO at 2 Hz; kActivate,
// kAccept, kRefuse and kStop travel in SESSION frames, repeated until answered (CAN has no
// delivery guarantee); the controller sends a SESSION kAlive at 20 Hz, each node a
// HEARTBEAT at 20 Hz (liveliness both ways); commands and state frames flow at the
// control rate, each carrying an 8-bit sequence (state frames also echo the last
// command sequence applied).
//
// With a key (CanOptions::key, auth.hpp): SESSION and HEARTBEAT frames are each followed by
// an AUTH companion and CAN FD commands carry freshness and MAC; a secured frame counts
// only once authenticated (a forged, replayed or unauthenticated one changes nothing and is
// counted in CanStats::auth). HELLO frames carry both nonces; wait_peer_hello returns each
// hand-side nonce once, poll_peer_hello each new controller Hello (session id, nonces).
//
// Bus faults on the controller side: an error frame is counted (by class); bus-off, or the
// interface going down (ENETDOWN on read or write, or IFF_UP cleared), puts the hand in
// kFault with the reason in fault_reason(); the session then goes to the task's safe
// phase. A node that falls silent stops completing cycles: read() returns false and the
// session's state watchdog fires (the node's heartbeat timeout also clears peer_alive()).
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "dexphase/bridge/can/can_link.hpp"

namespace dexphase::bridge::can {

class CanHand : public hil::ControllerLink {
 public:
  // Lays the hand out on the bus (one node per finger), checks the bus load at `rate_hz`
  // (BudgetError) and opens the socket (std::runtime_error).
  CanHand(const control::HandModel& hand, const control::SensorLayout& sensors, double rate_hz,
          const CanOptions& options);

  // --- HandBackend ---
  control::SensorLayout layout() const override { return sensors_; }
  bool activate(std::string* why) override;
  void deactivate() override;
  std::string fault_reason() const override { return fault_buf_.data(); }
  control::HandState state() const override;
  bool read(control::SensorFrame& out) override;
  bool write(const control::HandCommand& cmd) override;

  // --- ControllerLink ---
  void offer_hello(const hil::Hello& mine) override;
  std::optional<hil::Hello> wait_peer_hello(std::chrono::nanoseconds timeout) override;
  void refuse(const std::string& reason) override;
  bool peer_alive() const override;
  // the hand side's count of refused commands, from its heartbeats (-1 before one came)
  std::int64_t hand_commands_refused() const override;
  std::uint64_t echoed_command_sequence() const override { return echo_; }
  std::chrono::nanoseconds received_at() const override { return received_at_; }

  // --- CAN ---
  const BusLayout& bus() const { return bus_; }
  const BusLoad& load() const { return load_; }
  const CanStats& stats() const { return stats_; }

 private:
  void pump(std::chrono::nanoseconds now);
  void handle(const canfd_frame& f, std::chrono::nanoseconds now);
  void on_state(const canfd_frame& f, std::chrono::nanoseconds now);
  void on_error(const canfd_frame& f);
  void set_fault(const char* what, int err);
  void send(const canfd_frame& f);
  void periodic(std::chrono::nanoseconds now);
  void send_session(SessionMsg::Kind kind, std::uint8_t reason);
  void on_heartbeat(const canfd_frame& f, int node, std::chrono::nanoseconds now);
  void on_plant_session(const canfd_frame& f);
  bool seen_offer(std::uint64_t nonce) const;

  control::HandModel hand_;
  control::SensorLayout sensors_;
  BusLayout bus_;
  CanOptions options_;
  BusLoad load_;
  CanSocket socket_;
  double rate_hz_;

  std::optional<hil::Hello> mine_;
  std::array<canfd_frame, kHelloFrames> hello_frames_{};
  HelloAssembler plant_hellos_;
  // hand-side Hello offers: complete ones not returned yet (queue), the nonces returned
  std::array<HelloMsg, 4> offers_{};
  int offers_n_ = 0;
  std::array<std::uint64_t, 16> returned_{};
  int returned_n_ = 0;
  std::optional<HelloMsg> peer_hello_;  // the offer wait_peer_hello returned last
  std::optional<SessionMsg> reply_;  // the last kAccept / kRefuse from the hand side
  std::unique_ptr<Authenticator> auth_;
  PendingAuth pending_reply_;
  std::vector<PendingAuth> pending_heartbeat_;

  bool active_ = false;
  std::array<char, 256> fault_buf_{};

  // receive side: per node the cycle being assembled
  control::SensorFrame staging_, ready_;
  bool fresh_ = false;
  std::vector<std::uint8_t> node_seq_;
  std::vector<unsigned> node_parts_;
  std::vector<int> node_done_seq_;  // the seq of the node's last complete cycle, -1 none
  std::vector<std::uint8_t> node_echo_;
  std::vector<NodeState> node_state_;
  std::int64_t hand_refused_ = -1;
  std::vector<std::chrono::nanoseconds> node_heard_;  // last heartbeat
  std::uint64_t delivered_seq_ = 0;
  bool delivered_any_ = false;
  std::uint64_t echo_ = 0;
  std::chrono::nanoseconds received_at_{-1};
  std::chrono::nanoseconds now_{0};

  // send side
  std::uint64_t last_cmd_seq_ = 0;
  std::uint8_t session_seq_ = 0;
  std::chrono::nanoseconds next_alive_{0}, next_hello_{0}, next_up_check_{0};
  std::vector<canfd_frame> tx_;  // one cycle's frames, sent in one batch
  std::array<canfd_frame, CanSocket::kBatch> rx_{};
  CodecCounters codec_;
  CanStats stats_;
};

}  // namespace dexphase::bridge::can

namespace dexphase::bridge {
using CanHand = can::CanHand;
}  // namespace dexphase::bridge
