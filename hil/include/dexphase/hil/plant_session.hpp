// PlantSession: serves a hand (any control::HandBackend: the Bullet world's SimHand, or a
// hand's own driver) to a remote controller through a PlantLink, paced by the wall clock.
//
// Every cycle: session traffic (a controller's Hello is checked, kActivate activates the
// hand when it matched, kStop deactivates it), the newest command into the hand (feeds
// the command watchdog), `advance` (the plant's own step, e.g. World::step; may be empty
// for real hardware), then the hand's newest frame is published with the sequence of the
// last command applied and the hand's state.
//
// Watchdog: while active, no command for `command_timeout` or the controller's liveliness
// lost -> the fallback: kHold (hold the last measured position with hold_kp / hold_kd) or
// kRelax (deactivate: zero torque). The hand is then `stopping`; it stays in the fallback
// until a new controller activates it. With `once`, the session ends `fallback_hold_s`
// after the fallback started, or when the controller stops the session.
//
// Commands: every command taken from the link is checked (control::CommandGuard: the
// session, a newer sequence, sizes, finite values, the hand's limits) before the hand gets
// it. A refused command is never applied (the hand keeps the last valid one), is counted
// by reason, and the first of each reason and a count line per second go to the session
// log. `max_refused` consecutive refusals are a fallback as the watchdog's, with a reason
// naming the refusal; with `once` the session then ends (PlantEnd::kRefused).
//
// A simulated plant (pause_until_first_command) does not advance its world until the first
// command of the first session arrived: the session starts from the scene's initial state,
// as a simulation run does.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <functional>
#include <string>
#include <vector>

#include "dexphase/control/core/command_guard.hpp"
#include "dexphase/control/core/hand_backend.hpp"
#include "dexphase/hil/link.hpp"
#include "dexphase/hil/rt_loop.hpp"
#include "dexphase/hil/session_log.hpp"
#include "dexphase/hil/timing.hpp"
#include "dexphase/hil/watchdog.hpp"

namespace dexphase::hil {

enum class Fallback { kHold, kRelax };
const char* to_string(Fallback f);  // "hold", "relax"

struct PlantOptions {
  double rate_hz = 1000.0;
  std::chrono::nanoseconds command_timeout = std::chrono::milliseconds(50);
  Fallback fallback = Fallback::kHold;
  double hold_kp = 2.0;   // N m/rad
  double hold_kd = 0.05;  // N m s/rad
  bool once = false;      // end after the first session
  double fallback_hold_s = 0.5;
  bool pause_until_first_command = false;
  // the limits commands are checked against (CommandLimits::of(hand model)); empty: no
  // range limits, finiteness, sizes, session and sequence only
  control::CommandLimits command_limits;
  std::vector<std::string> joint_names;  // for refusal reasons (the Hello's when empty)
  std::uint64_t max_refused = 50;        // consecutive refusals that are a fallback; 0: never
  double max_duration_s = 0.0;  // > 0: end after this much wall time in any case
  RtOptions rt;
  // Called on each activation that matched, before the hand is activated (not realtime):
  // a simulated plant restarts its world from the scene's initial state here, so that every
  // session starts where a simulation run does. With pause_until_first_command the world
  // then waits for the new session's first command again.
  std::function<void()> on_activate;
};

enum class PlantEnd {
  kRunning,
  kStopped,         // the controller ended the session (kStop)
  kWatchdog,        // commands stopped or the controller's liveliness was lost (once)
  kOperatorStop,    // SIGINT / SIGTERM
  kDuration,        // max_duration_s
  kRefused,         // max_refused consecutive commands refused (once)
};
const char* to_string(PlantEnd e);

struct PlantResult {
  PlantEnd end = PlantEnd::kRunning;
  std::string reason;
  std::uint64_t cycles = 0;
  std::uint64_t sessions = 0;  // activations
  std::uint64_t refused = 0;   // controllers refused at the handshake
  std::string last_refusal;
  double watchdog_latency_s = -1.0;  // from the last command to the fallback
  control::CommandGuard commands;    // the commands' check: applied and refused counts by reason
  TimingSummary timing;
};

class PlantSession {
 public:
  // `advance` runs once per cycle after the command went to the hand (realtime for
  // real-time use; the Bullet world's step allocates nothing once running).
  PlantSession(PlantLink& link, control::HandBackend& hand, Hello mine, const PlantOptions& options,
               SessionLog* log, std::function<void()> advance = {});

  PlantResult run(const std::atomic<bool>* stop);
  const TimingStats& timing() const { return timing_; }

 private:
  PlantLink& link_;
  control::HandBackend& hand_;
  Hello mine_;
  PlantOptions options_;
  SessionLog* log_;
  std::function<void()> advance_;
  TimingStats timing_;
  // a fallback's reason when it names refused commands, copied once on that path: the
  // session log's writer formats it later, so it outlives run()
  std::array<char, 320> fallback_text_{};
};

}  // namespace dexphase::hil
