#include "dexphase/hil/controller_session.hpp"

#include <array>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>

#include "dexphase/control/core/command_guard.hpp"
#include "dexphase/hil/operator_stop.hpp"

namespace dexphase::hil {

namespace {

using std::chrono::nanoseconds;

double seconds(nanoseconds d) { return static_cast<double>(d.count()) * 1e-9; }

nanoseconds period_of(double rate_hz) { return nanoseconds(std::llround(1e9 / rate_hz)); }

std::size_t capacity_for(const ControllerOptions& o, double rate_hz) {
  return static_cast<std::size_t>(std::max(0.0, o.duration_s + o.safe_hold_s + 1.0) * rate_hz) + 1024;
}

constexpr const char* kStaleReason = "watchdog: no fresh sensor frame from the hand within the state timeout";
constexpr const char* kPeerLostReason = "watchdog: the hand's liveliness was lost";
constexpr const char* kInactiveReason = "the hand left the active state (its own watchdog or stop)";
constexpr const char* kSigintReason = "operator stop (SIGINT)";
constexpr const char* kSigtermReason = "operator stop (SIGTERM)";
constexpr const char* kStopReason = "operator stop";

}  // namespace

ControllerSession::ControllerSession(ControllerLink& link, control::Executive& exec, Hello mine,
                                     const ControllerOptions& options, SessionLog* log)
    : link_(link),
      exec_(exec),
      mine_(std::move(mine)),
      options_(options),
      log_(log),
      timing_(period_of(mine_.control_rate_hz), capacity_for(options, mine_.control_rate_hz)) {}

ControllerResult ControllerSession::run(const std::atomic<bool>* stop) {
  ControllerResult res;
  const nanoseconds period = period_of(mine_.control_rate_hz);
  const nanoseconds wall0 = monotonic_now();
  auto note = [&](const std::string& kind, const std::string& text) {
    if (log_) log_->note(kind, nanoseconds(0), text);
  };

  // handshake: announce ourselves (peer_nonce 0: no plant answers that), take the hand
  // side's Hello, listen a while for a second one, then answer the one plant by its nonce
  if (mine_.session_id == 0) mine_.session_id = make_nonce();
  if (mine_.nonce == 0) mine_.nonce = make_nonce();
  mine_.peer_nonce = 0;
  link_.offer_hello(mine_);
  note("hello", "offered: " + mine_.name + ", hand " + mine_.hand_name + " " + mine_.hand_model_hash);
  std::optional<Hello> peer = link_.wait_peer_hello(options_.handshake_timeout);
  if (!peer) {
    res.end = SessionEnd::kNoPeer;
    res.reason = "no hand answered within " + std::to_string(seconds(options_.handshake_timeout)) + " s";
    note("refused", res.reason);
    return res;
  }
  res.peer = *peer;
  note("hello", "hand side: " + peer->name + ", hand " + peer->hand_name + " " + peer->hand_model_hash);
  // the link returns each offer once: any Hello in the window is a second hand side
  if (const std::optional<Hello> other = link_.wait_peer_hello(options_.second_plant_window)) {
    res.end = SessionEnd::kRefused;
    res.reason = "two hand sides answered: " + std::string(to_string(peer->role)) + " \"" + peer->name + "\" and " +
                 to_string(other->role) + " \"" + other->name +
                 "\"; a session has one hand side: refusing both (give each its own DDS domain, topic prefix or bus)";
    link_.refuse(res.reason);
    note("refused", res.reason);
    return res;
  }
  const std::string mismatch = handshake_mismatch(mine_, *peer);
  if (!mismatch.empty()) {
    link_.refuse(mismatch);
    res.end = SessionEnd::kRefused;
    res.reason = "handshake refused: " + mismatch;
    note("refused", res.reason);
    return res;
  }
  mine_.peer_nonce = peer->nonce;
  link_.offer_hello(mine_);
  std::string why;
  if (!link_.activate(&why)) {
    res.end = SessionEnd::kRefused;
    res.reason = "activation refused by " + peer->name + ": " + why;
    note("refused", res.reason);
    return res;
  }
  const std::string warning = apply_realtime(options_.rt);
  if (!warning.empty()) {
    std::fprintf(stderr, "dexphase: warning: %s\n", warning.c_str());
    note("warning", warning);
  }

  // the loop
  control::SensorFrame frame, good;  // good: the last frame with finite values only
  frame.resize(link_.layout());
  good.resize(link_.layout());
  bool non_finite = false;  // a frame with a non-finite value arrived: a hand fault
  struct Sent {
    std::uint64_t seq = 0;
    nanoseconds at{0};
  };
  std::array<Sent, 512> sent{};
  std::uint64_t last_echo = 0;
  Watchdog state_wd(options_.state_timeout);
  PeriodicClock clock(period);
  clock.start(monotonic_now());
  if (log_) log_->session(nanoseconds(0), "active", "handshake matched; the hand accepted the session");
  state_wd.arm(clock.start_time());
  nanoseconds last_fresh = clock.start_time();
  bool safe = false;
  nanoseconds safe_at{0};
  const auto max_ticks = static_cast<std::uint64_t>(std::llround(options_.duration_s * mine_.control_rate_hz));
  const auto hold_ticks = static_cast<std::uint64_t>(std::llround(options_.safe_hold_s * mine_.control_rate_hz));
  std::uint64_t safe_ticks = 0;
  std::uint64_t skipped_seen = 0;
  std::size_t records_seen = 0;
  nanoseconds next_timing_line = clock.start_time() + std::chrono::seconds(1);
  double win_wake = 0, win_compute = 0, win_rtt = 0;
  nanoseconds t{0};

  const bool lockstep = options_.lockstep;
  res.lockstep = lockstep;
  if (lockstep) timing_.without_deadlines();
  control::SensorFrame incoming;  // lockstep: a frame read while waiting for the answer
  incoming.resize(link_.layout());
  std::uint64_t last_written = 0;  // the sequence of the last command the link took (0: none)
  bool lockstep_timed_out = false;  // this tick's answer did not come within lockstep_timeout
  bool lockstep_lost = false;       // since a tick without its answer: the safe phase held on the wall clock

  for (;;) {
    nanoseconds deadline{0}, woke{0};
    nanoseconds rtt{-1};
    bool fresh = false;
    if (lockstep) {
      // tick k at k periods, on the frame answering the command of tick k-1
      t = nanoseconds(period.count() * static_cast<std::int64_t>(res.ticks));
      const timespec pause{0, 20000};  // 20 us
      if (lockstep_lost) {
        const timespec one_period{static_cast<time_t>(period.count() / 1000000000),
                                  static_cast<long>(period.count() % 1000000000)};
        nanosleep(&one_period, nullptr);
        fresh = link_.read(frame);
      } else {
        const nanoseconds give_up = monotonic_now() + options_.lockstep_timeout;
        for (;;) {
          if (link_.read(incoming)) {
            if (link_.echoed_command_sequence() == last_written) {
              frame = incoming;  // same sizes: copies without allocating
              fresh = true;
              break;
            }
            ++res.lockstep_unanswered;
          }
          // what the watchdogs below name: no waiting past them
          if ((stop && stop->load(std::memory_order_relaxed)) || link_.state() != control::HandState::kActive ||
              !link_.peer_alive())
            break;
          if (monotonic_now() >= give_up) {
            lockstep_timed_out = true;
            break;
          }
          nanosleep(&pause, nullptr);
        }
      }
      // no answer (the hand stopped answering, an operator stop): from now on the safe
      // phase is held on the wall clock, not in a loop that would spin
      if (!fresh) lockstep_lost = true;
      woke = deadline = monotonic_now();
    } else {
      deadline = clock.wait();
      woke = clock.woke();
      t = deadline - clock.start_time();
      if (clock.skipped() != skipped_seen) {
        timing_.add_skipped(clock.skipped() - skipped_seen);
        skipped_seen = clock.skipped();
      }

      // the newest frame
      fresh = link_.read(frame);
      const nanoseconds wait_until = deadline + nanoseconds(std::llround(options_.frame_wait_periods * static_cast<double>(period.count())));
      while (!fresh && monotonic_now() < wait_until) {
        const timespec pause{0, 20000};  // 20 us
        nanosleep(&pause, nullptr);
        fresh = link_.read(frame);
      }
    }
    if (fresh && !non_finite) {
      const char* field = "";
      int index = -1;
      double value = 0.0;
      if (control::frame_finite(frame, &field, &index, &value)) {
        good = frame;  // same sizes: copies without allocating
      } else {
        // never passed on: the executive keeps the last finite frame and goes to its safe phase
        non_finite = true;
        const bool per_joint = std::strcmp(field, "q") == 0 || std::strcmp(field, "qd") == 0 || std::strcmp(field, "tau") == 0;
        const bool joint = per_joint && index >= 0 && index < static_cast<int>(mine_.joint_names.size());
        std::snprintf(fault_reason_.data(), fault_reason_.size(),
                      "the hand sent a non-finite value: %s[%d]%s%s%s = %s", field, index, joint ? " (" : "",
                      joint ? mine_.joint_names[static_cast<std::size_t>(index)].c_str() : "", joint ? ")" : "",
                      std::isnan(value) ? "nan" : value > 0 ? "inf" : "-inf");
      }
    }
    if (non_finite) frame = good;
    if (fresh) {
      const nanoseconds rx = link_.received_at().count() >= 0 ? link_.received_at() : woke;
      state_wd.feed(woke);
      last_fresh = rx;
      const std::uint64_t echo = link_.echoed_command_sequence();
      if (echo != last_echo && echo != 0) {
        const Sent& s = sent[echo % sent.size()];
        if (s.seq == echo) rtt = rx - s.at;
        last_echo = echo;
      }
    } else {
      ++res.stale_cycles;
    }

    // watchdogs and the operator stop
    if (!safe) {
      const char* reason = nullptr;
      SessionEnd end = SessionEnd::kRunning;
      // a link fault with its own reason (CAN: interface down, bus-off) is named as such, before
      // the staleness and liveliness it causes; its text is copied once, on this fault path
      auto link_fault = [&] {
        if (link_.state() != control::HandState::kFault) return false;
        const std::string text = link_.fault_reason();
        if (text.empty()) return false;
        std::snprintf(fault_reason_.data(), fault_reason_.size(), "%s", text.c_str());
        return true;
      };
      if (non_finite) {
        reason = fault_reason_.data();
        end = SessionEnd::kHandFault;
      } else if (stop && stop->load(std::memory_order_relaxed)) {
        const int sig = operator_stop_signal();
        reason = sig == SIGINT ? kSigintReason : sig == SIGTERM ? kSigtermReason : kStopReason;
        end = SessionEnd::kOperatorStop;
      } else if (link_fault()) {
        reason = fault_reason_.data();
        end = SessionEnd::kHandFault;
      } else if (lockstep_timed_out) {
        // the fault path: the reason is formatted once
        std::snprintf(lockstep_reason_.data(), lockstep_reason_.size(),
                      "lockstep: no sensor frame answering command %llu within the lockstep timeout (%.3f s): a "
                      "lost sample or a stalled hand",
                      static_cast<unsigned long long>(last_written), seconds(options_.lockstep_timeout));
        reason = lockstep_reason_.data();
        end = SessionEnd::kStateStale;
        lockstep_lost = true;
      } else if (!lockstep && state_wd.expired(woke)) {
        reason = kStaleReason;
        end = SessionEnd::kStateStale;
      } else if (!link_.peer_alive()) {
        reason = kPeerLostReason;
        end = SessionEnd::kPeerLost;
      } else if (link_.state() != control::HandState::kActive) {
        reason = kInactiveReason;
        end = SessionEnd::kHandInactive;
      }
      if (reason) {
        exec_.enter_safe_phase(t, reason);
        safe = true;
        safe_at = t;
        res.end = end;
        if (end == SessionEnd::kHandFault) {
          if (log_) log_->session(t, "fault", reason);
        } else if (end != SessionEnd::kOperatorStop) {
          res.safe_phase_latency_s = seconds(woke - last_fresh);
          if (log_) log_->watchdog(t, reason, seconds(woke - last_fresh));
        }
        if (log_) log_->session(t, "stopping", reason);
      }
    }

    const control::HandCommand& cmd = exec_.tick(t, frame);
    if (!safe && exec_.status() == control::Executive::Status::kSafe) {
      // a task part threw: the executive went to its safe phase by itself
      safe = true;
      safe_at = t;
      res.end = SessionEnd::kFault;
      if (log_) log_->session(t, "stopping", exec_.safe_reason());
    }
    if (link_.write(cmd)) {
      last_written = cmd.sequence;
      Sent& s = sent[cmd.sequence % sent.size()];
      s.seq = cmd.sequence;
      s.at = monotonic_now();
    }
    CycleTiming ct;
    ct.deadline = deadline;
    ct.woke = woke;
    ct.done = monotonic_now();
    ct.round_trip = rtt;
    timing_.record(ct);
    ++res.ticks;

    // the session log: new records, a timing line per second
    const auto& records = exec_.recorder().records();
    for (; records_seen < records.size(); ++records_seen) {
      if (log_) log_->record(records[records_seen]);
      link_.publish_record(records[records_seen], exec_.safe_reason());
    }
    if (log_) {
      win_wake = std::max(win_wake, timing_.last_wake_latency_us());
      win_compute = std::max(win_compute, timing_.last_compute_us());
      if (rtt.count() >= 0) win_rtt = std::max(win_rtt, timing_.last_round_trip_us());
      if (woke >= next_timing_line) {
        LogEntry e;
        e.kind = LogEntry::Kind::kTiming;
        e.t = t;
        e.a = static_cast<double>(timing_.cycles());
        e.b = static_cast<double>(timing_.missed());
        e.c = win_wake;
        e.d = win_compute;
        e.e = win_rtt;
        log_->push(e);
        win_wake = win_compute = win_rtt = 0;
        next_timing_line = woke + std::chrono::seconds(1);
      }
    }
    if (hook_) hook_(t, timing_);

    // endings
    if (exec_.status() == control::Executive::Status::kFinished) {
      res.end = SessionEnd::kTaskEnded;
      break;
    }
    if (safe && ++safe_ticks > hold_ticks) break;
    if (!safe && res.ticks >= max_ticks) {
      res.end = SessionEnd::kDuration;
      break;
    }
  }
  (void)safe_at;

  res.hand_commands_refused = link_.hand_commands_refused();
  link_.deactivate();
  res.session_s = seconds(t + period);
  res.wall_s = seconds(monotonic_now() - wall0);
  res.timing = timing_.summary();
  switch (res.end) {
    case SessionEnd::kTaskEnded: res.reason = "the task ended: " + exec_.outcome_name(); break;
    case SessionEnd::kDuration:
      res.reason = "duration_s (" + std::to_string(options_.duration_s) + " s) reached before the task ended";
      break;
    default: res.reason = exec_.safe_reason() ? exec_.safe_reason() : to_string(res.end); break;
  }
  if (log_) log_->session(t, "inactive", to_string(res.end));
  return res;
}

}  // namespace dexphase::hil
