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
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "dexphase/bridge/can/auth.hpp"
#include "dexphase/bridge/can/bus_load.hpp"
#include "dexphase/bridge/can/codec.hpp"
#include "dexphase/bridge/can/socket.hpp"
#include "dexphase/hil/link.hpp"

namespace dexphase::bridge::can {

// Counters of one link (read them after the session, or from the same thread).
struct CanStats {
  std::uint64_t frames_rx = 0, frames_tx = 0, tx_failed = 0;
  std::uint64_t rejects = 0, saturated = 0;  // the codecs' counters
  std::uint64_t cycles = 0;                  // complete cycles received (all nodes, one sequence)
  std::uint64_t cycles_lost = 0;             // sequence gaps between complete cycles
  std::uint64_t frames_late = 0;             // frames of a cycle older than the one delivered
  std::uint64_t cycles_incomplete = 0;       // a node's cycle abandoned before all its frames arrived
  std::uint64_t error_frames = 0;            // every error frame received
  std::uint64_t errors_controller = 0, errors_protocol = 0, errors_bus_off = 0, errors_other = 0;
  // with a key: secured frames authenticated and refused, by reason (auth.hpp)
  const char* authentication = nullptr;  // "CMAC-AES-128", "CMAC-AES-256"; null: the bus is unauthenticated
  AuthCounters auth;
  // "error frames 3 (controller 2, protocol 1, bus-off 0, other 0), rejects 0, cycles lost 0, ...;
  //  authentication CMAC-AES-128: 812 frames ok, refused 2 (bad MAC 1, replay 0, missing MAC 1)"
  std::string describe() const;
  // the authentication counters as JSON members: "\"auth\":\"CMAC-AES-128\",\"auth_ok\":812,..."
  std::string auth_json() const;
};

// Secured 8-byte frames of one identifier waiting for their AUTH companion.
struct PendingAuth {
  std::array<canfd_frame, 2> frame{};
  std::array<std::chrono::nanoseconds, 2> at{};
  int count = 0;
};

// A layout refused by the bus-load budget.
class BudgetError : public std::runtime_error {
 public:
  BudgetError(const std::string& what, BusLoad load) : std::runtime_error(what), load_(load) {}
  const BusLoad& load() const { return load_; }

 private:
  BusLoad load_;
};

struct CanOptions {
  SocketOptions socket;  // interface; socket.fd selects CAN FD frames
  BitTiming timing;
  double ceiling = 0.7;  // bus-load ceiling
  std::chrono::nanoseconds liveliness_timeout = std::chrono::milliseconds(150);  // 3 heartbeats
  std::chrono::nanoseconds activate_timeout = std::chrono::seconds(3);
  // The hand's pre-shared key (auth.hpp; empty: the bus is unauthenticated). Both sides
  // need the same key: SESSION and HEARTBEAT frames get AUTH companions, CAN FD commands
  // freshness and MAC, and a secured frame that fails is refused and counted.
  CanKey key;
  std::chrono::nanoseconds freshness_window = std::chrono::seconds(5);  // |freshness - receiver clock|
};

// The bus-load check of a session (throws BudgetError with BusLoad::describe()).
BusLoad check_budget(const BusLayout& layout, const CanOptions& options, double rate_hz);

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
using CanHand = can::CanHand;
using CanPlantLink = can::CanPlantLink;
}  // namespace dexphase::bridge
