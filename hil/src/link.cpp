#include "dexphase/hil/link.hpp"

#include "dexphase/hil/controller_session.hpp"
#include "dexphase/hil/plant_session.hpp"

namespace dexphase::hil {

const char* to_string(SessionMessage::Kind k) {
  switch (k) {
    case SessionMessage::Kind::kActivate: return "activate";
    case SessionMessage::Kind::kAccept: return "accept";
    case SessionMessage::Kind::kRefuse: return "refuse";
    case SessionMessage::Kind::kStop: return "stop";
  }
  return "?";
}

const char* to_string(SessionEnd e) {
  switch (e) {
    case SessionEnd::kRunning: return "running";
    case SessionEnd::kTaskEnded: return "task_ended";
    case SessionEnd::kDuration: return "duration";
    case SessionEnd::kStateStale: return "state_stale";
    case SessionEnd::kPeerLost: return "peer_lost";
    case SessionEnd::kHandInactive: return "hand_inactive";
    case SessionEnd::kHandFault: return "hand_fault";
    case SessionEnd::kOperatorStop: return "operator_stop";
    case SessionEnd::kFault: return "fault";
    case SessionEnd::kRefused: return "refused";
    case SessionEnd::kNoPeer: return "no_peer";
  }
  return "?";
}

const char* to_string(Fallback f) { return f == Fallback::kHold ? "hold" : "relax"; }

const char* to_string(PlantEnd e) {
  switch (e) {
    case PlantEnd::kRunning: return "running";
    case PlantEnd::kStopped: return "stopped";
    case PlantEnd::kWatchdog: return "watchdog";
    case PlantEnd::kOperatorStop: return "operator_stop";
    case PlantEnd::kDuration: return "duration";
    case PlantEnd::kRefused: return "refused_commands";
  }
  return "?";
}

}  // namespace dexphase::hil
