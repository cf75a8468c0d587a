// What both CAN links of a HIL session share (can_hand.hpp: CanHand, the controller side;
// can_plant_link.hpp: CanPlantLink, the hand side): their options (bus, bit timing, the
// key), counters, and the bus-load check at session start. docs/can-protocol.md.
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

}  // namespace dexphase::bridge::can
