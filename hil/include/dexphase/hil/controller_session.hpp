// ControllerSession: runs a task against a remote hand through a ControllerLink, paced by
// the wall clock.
//
//   handshake   offer our Hello (a fresh session id and nonce), wait for the hand side's,
//               listen `second_plant_window` for a second hand side (two answering: both
//               refused, naming both), check (handshake_mismatch; a mismatch is refused with
//               link.refuse and the session ends: refused), then offer our Hello again
//               naming the hand side's nonce (Hello::peer_nonce): only that plant answers
//               it, and only in this handshake
//   activate    link.activate(); wait for the first sensor frame
//   loop        at t = k / rate (session time, absolute deadlines):
//                 read the newest frame (feeds the state watchdog; round trip from the
//                 echoed command sequence)
//                 watchdogs: state older than `state_timeout`, the hand's liveliness lost,
//                 or the hand no longer active -> Executive::enter_safe_phase(reason)
//                 operator stop (flag, e.g. SIGINT) -> enter_safe_phase
//                 a frame with a non-finite value (NaN, infinity) -> a hand fault
//                 (kHandFault, the reason names the field); the executive never sees it:
//                 it keeps the last finite frame
//                 executive.tick(t, frame) -> link.write(command) -> timing -> tick hook
//   ending      the task ended, the duration ran out, or `safe_hold_s` after entering the
//               safe phase: link.deactivate() (kStop). Each ending records its reason.
//
// The executive's `t` is the session time at the cycle's deadline: a task's time-based
// events fire on the same tick as in simulation. The frame's own stamp is the hand's clock.
// Nothing in the loop allocates or blocks (the tick hook must keep that rule too).
//
// Lockstep (ControllerOptions::lockstep, against a plant that steps once per command:
// `dexphase plant --lockstep`): no wall clock. Tick k runs at t = k periods on the frame
// that answers the command of tick k-1 (the first fresh frame whose echoed command
// sequence is that command's; tick 0: the session's first frame, echoing none), so the
// executive sees, tick for tick, the frames a simulation run's executive sees. No deadline
// is missed or skipped (there are none: a cycle's timing runs from the answer's arrival,
// whatever its work took). The wait is
// bounded by `lockstep_timeout`: a frame that never comes (a lost sample, a stalled hand)
// is the state watchdog's ending (kStateStale) with a reason naming the command; the
// safe phase is then held on the wall clock. A fresh frame that answers an older command
// is counted (ControllerResult::lockstep_unanswered) and waited past: over DDS, which
// delivers a frame once, a plant not in lockstep; over CAN, which sends the frame every
// plant cycle, also the cycles the plant ran while the command was on its way. The wait polls the link (a short sleep between reads): it is the lockstep's
// pacing, not a lock.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <functional>
#include <string>

#include "dexphase/control/core/executive.hpp"
#include "dexphase/hil/link.hpp"
#include "dexphase/hil/rt_loop.hpp"
#include "dexphase/hil/session_log.hpp"
#include "dexphase/hil/timing.hpp"
#include "dexphase/hil/watchdog.hpp"

namespace dexphase::hil {

struct ControllerOptions {
  double duration_s = 10.0;                     // longest session time (s)
  std::chrono::nanoseconds state_timeout = std::chrono::milliseconds(50);  // stale state -> safe phase
  std::chrono::nanoseconds handshake_timeout = std::chrono::seconds(10);   // wait for the hand's Hello
  // after the first hand side's Hello, listen this long for a second one (refused: a
  // session has one hand side); longer than the slowest transport's Hello period (CAN 2 Hz)
  std::chrono::nanoseconds second_plant_window = std::chrono::milliseconds(700);
  double safe_hold_s = 0.25;                    // keep commanding the safe phase this long, then end
  // when no fresh frame is there at the deadline, poll for it this long (a fraction of a
  // period) before ticking with the previous one: the hand's clock runs at the same rate
  // with an arbitrary phase, and a frame that arrives just after the deadline would
  // otherwise be seen twice and skipped
  double frame_wait_periods = 0.5;
  bool lockstep = false;  // see above
  std::chrono::nanoseconds lockstep_timeout = std::chrono::seconds(5);  // lockstep: longest wait for the answer
  RtOptions rt;
};

enum class SessionEnd {
  kRunning,
  kTaskEnded,     // the task reached an outcome
  kDuration,      // duration_s passed first
  kStateStale,    // watchdog: no fresh state for state_timeout (safe phase)
  kPeerLost,      // watchdog: the hand's liveliness was lost (safe phase)
  kHandInactive,  // the hand side left the active state (its own watchdog or stop; safe phase)
  kHandFault,     // the link reports a fault with a reason of its own (CAN: interface down, bus-off; safe phase)
  kOperatorStop,  // SIGINT / SIGTERM (safe phase)
  kFault,         // a task part threw on the tick path (safe phase)
  kRefused,       // handshake mismatch or activation refused
  kNoPeer,        // no hand answered within handshake_timeout
};
const char* to_string(SessionEnd e);

struct ControllerResult {
  SessionEnd end = SessionEnd::kRunning;
  std::string reason;  // human-readable, names both sides for refusals
  std::uint64_t ticks = 0;
  double session_s = 0.0;  // session time run
  double wall_s = 0.0;
  double safe_phase_latency_s = -1.0;  // watchdog endings: from the last fresh state to entering the safe phase
  Hello peer;                          // the hand side's Hello (when one came)
  TimingSummary timing;
  std::uint64_t stale_cycles = 0;  // cycles without a fresh frame
  std::int64_t hand_commands_refused = -1;  // as the hand side reported it at the end (-1: not carried)
  bool lockstep = false;
  // lockstep: fresh frames that did not answer the command waited for (see above)
  std::uint64_t lockstep_unanswered = 0;
};

class ControllerSession {
 public:
  // Called after each cycle's write (realtime: must not allocate or block).
  using TickHook = std::function<void(std::chrono::nanoseconds t, const TimingStats& timing)>;

  // `link`, `exec` and `log` (may be null) must outlive the session.
  ControllerSession(ControllerLink& link, control::Executive& exec, Hello mine, const ControllerOptions& options,
                    SessionLog* log);

  void on_tick(TickHook hook) { hook_ = std::move(hook); }
  // Run the whole session (blocks). `stop` (may be null) is polled once per cycle.
  ControllerResult run(const std::atomic<bool>* stop);

  const TimingStats& timing() const { return timing_; }

 private:
  ControllerLink& link_;
  control::Executive& exec_;
  Hello mine_;
  ControllerOptions options_;
  SessionLog* log_;
  TickHook hook_;
  TimingStats timing_;
  std::array<char, 256> fault_reason_{};  // a link fault's reason, copied once: the executive points to it
  std::array<char, 256> lockstep_reason_{};  // a lockstep timeout's reason (names the command)
};

}  // namespace dexphase::hil
