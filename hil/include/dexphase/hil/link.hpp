// The transport seam of a HIL session. A transport (bridge/dds, bridge/can) implements
// ControllerLink on the controller side and PlantLink on the hand side; the session logic
// (controller_session.hpp, plant_session.hpp: lifecycle, handshake, watchdogs, real-time
// loop, timing, session log) is written against these interfaces only and never sees a
// middleware or bus type.
//
// Protocol, in physical terms (docs/hil.md):
//   1. the hand side offers its Hello and streams sensor frames at once (inactive: sensors
//      flow, commands refused);
//   2. the controller offers its Hello, waits for the hand side's, checks them
//      (handshake_mismatch); on a mismatch it refuses (refuse()) and ends;
//   3. the hand side checks the controller's Hello as well; ControllerLink::activate()
//      asks it to activate (SessionMessage::kActivate) and waits for kAccept / kRefuse;
//   4. active: commands flow at the control rate; each sensor frame echoes the sequence of
//      the last command the hand applied (round-trip timing);
//   5. ControllerLink::deactivate() sends kStop: the hand side goes inactive.
//   Liveliness of each side is watched by the other (peer_alive()).
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include "dexphase/control/hand_backend.hpp"
#include "dexphase/control/recorder.hpp"
#include "dexphase/hil/handshake.hpp"

namespace dexphase::hil {

// A message on the session channel (reliable, in order).
struct SessionMessage {
  enum class Kind {
    kActivate,  // controller -> hand: the handshake matched, activate for session_id
    kAccept,    // hand -> controller: active for session_id
    kRefuse,    // either way: the handshake (or activation) was refused; `reason` says why
    kStop,      // controller -> hand: the session ends; go inactive
  };
  Kind kind = Kind::kActivate;
  Role from = Role::kController;
  std::uint64_t session_id = 0;
  std::string reason;
};
const char* to_string(SessionMessage::Kind k);

// Controller side: the hand as the controller sees it, plus the session channel.
//
// HandBackend semantics for a remote hand:
//   activate(why)  sends kActivate for the session of the last offered Hello and waits
//                  (bounded) for kAccept; false with the hand side's reason on kRefuse or
//                  on timeout (not realtime)
//   deactivate()   sends kStop (not realtime)
//   state()        kActive only while locally active AND the hand side reports active
//   read(out)      the newest sensor frame received since the last read (never blocks)
//   write(cmd)     hands the command to the transport (never blocks); false when not active
class ControllerLink : public control::HandBackend {
 public:
  // --- not realtime ---
  // Publish our Hello (kept for a hand side that appears later).
  virtual void offer_hello(const Hello& mine) = 0;
  // The next hand side's Hello offer not returned before (a Hello with a nonce not seen
  // yet), waiting up to `timeout`; nullopt when none came. Two hand sides answering give
  // two offers: the session refuses them both, naming both (controller_session.hpp).
  virtual std::optional<Hello> wait_peer_hello(std::chrono::nanoseconds timeout) = 0;
  // Tell the hand side that the handshake was refused and why.
  virtual void refuse(const std::string& reason) = 0;

  // --- realtime ---
  // The hand side's liveliness as the transport sees it (DDS liveliness QoS, CAN
  // heartbeat frames). False once it was lost.
  virtual bool peer_alive() const = 0;
  // The sequence of the last command the hand had applied when it sampled the frame
  // returned by the last successful read() (0: none yet).
  virtual std::uint64_t echoed_command_sequence() const = 0;
  // Monotonic time (hil::monotonic_now) at which the frame returned by the last successful
  // read() arrived; negative when the transport does not know (the session then uses the
  // time it read the frame).
  virtual std::chrono::nanoseconds received_at() const { return std::chrono::nanoseconds(-1); }
  // Offer one of the executive's records to monitors on the bus (realtime: never blocks;
  // may drop). Names resolve through the task given to the transport, if any;
  // `safe_reason` (Executive::safe_reason(), static text or null) goes with a safe-phase
  // record.
  // The commands the hand side refused so far, as it reports them (DDS: in its
  // heartbeats); -1 when the transport does not carry it.
  virtual std::int64_t hand_commands_refused() const { return -1; }
  virtual void publish_record(const control::Record& record, const char* safe_reason) {
    (void)record;
    (void)safe_reason;
  }
};

// Hand side: serves a hand (any HandBackend) to a remote controller.
class PlantLink {
 public:
  virtual ~PlantLink() = default;

  // --- not realtime ---
  virtual void offer_hello(const Hello& mine) = 0;
  virtual void send(const SessionMessage& m) = 0;

  // --- cheap when nothing arrived (an atomic check); may allocate only when something
  //     did (session traffic is rare and never part of the steady active cycle) ---
  // A controller's Hello offer (a new session id or nonce) that arrived since the last
  // call; the session checks that it names this plant's nonce (Hello::peer_nonce).
  virtual std::optional<Hello> poll_peer_hello() = 0;
  // A session message from the controller that arrived since the last call.
  virtual std::optional<SessionMessage> poll_message() = 0;

  // --- realtime ---
  // The newest command received since the last call into `out` (presized for the hand's
  // dof), whatever its session or contents: the plant checks it before the hand applies it
  // (plant_session.hpp); false when none.
  virtual bool take_command(control::HandCommand& out) = 0;
  // What the transport carried with the command the last successful take_command()
  // returned: its session id (a transport without one per command, CAN, gives the session
  // it accepted) and its joint count (-1 when the transport sized it itself). The plant
  // checks both (control::CommandGuard).
  struct CommandOrigin {
    std::uint64_t session_id = 0;
    int dof = -1;
  };
  virtual CommandOrigin command_origin() const = 0;
  // Commands the transport refused before take_command() because they did not come from
  // the controller the session belongs to (a transport that knows the sender: DDS pins
  // the participant whose Hello matched); a running total. They never displace the
  // controller's own command. The plant counts them as wrong_sender.
  virtual std::uint64_t commands_from_others() const { return 0; }
  // The plant's count of refused commands (every reason), for a transport that tells the
  // controller (DDS: its heartbeats). Called when it changed (realtime: store it only).
  virtual void report_refused(std::uint64_t total) { (void)total; }
  // Publish a sensor frame, the sequence of the last command applied and the hand's
  // lifecycle state (never blocks).
  virtual void publish_state(const control::SensorFrame& frame, std::uint64_t echoed_command_sequence,
                             control::HandState state) = 0;
  // The controller's liveliness: true while a controller's writers are alive, false
  // before one appeared and once it was lost.
  virtual bool peer_alive() const = 0;
};

}  // namespace dexphase::hil
