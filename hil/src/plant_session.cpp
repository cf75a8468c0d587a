#include "dexphase/hil/plant_session.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <utility>

namespace dexphase::hil {

namespace {

using std::chrono::nanoseconds;

double seconds(nanoseconds d) { return static_cast<double>(d.count()) * 1e-9; }

constexpr const char* kNoCommands = "watchdog: no command from the controller within the command timeout";
constexpr const char* kControllerLost = "watchdog: the controller's liveliness was lost";

// the first refused command of its reason
void log_refusal(SessionLog* log, nanoseconds t, const control::CommandVerdict& v, std::uint64_t count) {
  if (!log) return;
  LogEntry e;
  e.kind = LogEntry::Kind::kCommandRefused;
  e.t = t;
  e.text = control::to_string(v.reason);
  e.reason = v.field;
  e.a = v.dof;
  e.b = v.value;
  e.has_n = v.reason == control::CommandRefusal::kWrongSession || v.reason == control::CommandRefusal::kStaleSequence;
  e.n = v.got;
  e.c = v.reason == control::CommandRefusal::kOutOfRange ? v.limit : std::nan("");
  e.d = static_cast<double>(count);
  log->push(e);
}

void log_refusal_counts(SessionLog* log, nanoseconds t, const control::CommandGuard& g) {
  if (!log) return;
  LogEntry e;
  e.kind = LogEntry::Kind::kCommandsRefused;
  e.t = t;
  e.a = static_cast<double>(g.refused(control::CommandRefusal::kWrongSession));
  e.b = static_cast<double>(g.refused(control::CommandRefusal::kStaleSequence));
  e.c = static_cast<double>(g.refused(control::CommandRefusal::kSizeMismatch));
  e.d = static_cast<double>(g.refused(control::CommandRefusal::kNonFinite));
  e.e = static_cast<double>(g.refused(control::CommandRefusal::kOutOfRange));
  e.n = g.refused(control::CommandRefusal::kWrongSender);
  log->push(e);
}

std::string seconds_text(nanoseconds t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f s", seconds(t));
  return buf;
}

// how long a matched Hello holds the hand for its controller's activation
constexpr nanoseconds kMatchHold = std::chrono::seconds(3);

}  // namespace

PlantSession::PlantSession(PlantLink& link, control::HandBackend& hand, Hello mine, const PlantOptions& options,
                           SessionLog* log, std::function<void()> advance)
    : link_(link),
      hand_(hand),
      mine_(std::move(mine)),
      options_(options),
      log_(log),
      advance_(std::move(advance)),
      timing_(nanoseconds(std::llround(1e9 / options.rate_hz)),
              static_cast<std::size_t>((options.max_duration_s > 0 ? options.max_duration_s : 120.0) * options.rate_hz) +
                  1024) {}

PlantResult PlantSession::run(const std::atomic<bool>* stop) {
  PlantResult res;
  const nanoseconds period(std::llround(1e9 / options_.rate_hz));
  const control::SensorLayout layout = hand_.layout();
  control::SensorFrame frame;
  frame.resize(layout);
  control::HandCommand cmd, hold;
  cmd.resize(layout.dof);
  hold.resize(layout.dof);
  bool have_frame = false;
  control::CommandGuard guard(options_.command_limits.dof() == layout.dof ? options_.command_limits
                                                                          : control::CommandLimits::unbounded(layout.dof));
  const std::vector<std::string>& joint_names = options_.joint_names.empty() ? mine_.joint_names : options_.joint_names;
  std::array<bool, control::kCommandRefusalKinds> refusal_logged{};
  std::uint64_t refused_logged = 0;  // the total at the last count line
  std::uint64_t refused_reported = 0;  // the total last told to the link
  nanoseconds next_refusal_count{0};
  std::string fallback_reason;  // a fallback's reason when it names refused commands (set on that path only)
  PlantEnd fallback_end = PlantEnd::kWatchdog;

  // a fresh nonce: a controller's Hello must name it (a restarted plant never resumes a session)
  mine_.nonce = make_nonce();
  mine_.peer_nonce = 0;
  link_.offer_hello(mine_);
  const std::string warning = apply_realtime(options_.rt);
  if (!warning.empty()) {
    std::fprintf(stderr, "dexphase: warning: %s\n", warning.c_str());
    if (log_) log_->note("warning", nanoseconds(0), warning);
  }

  PeriodicClock clock(period);
  clock.start(monotonic_now());
  Watchdog cmd_wd(options_.command_timeout);
  std::uint64_t matched = 0;  // session id of the last controller Hello that matched
  std::uint64_t active = 0;   // the active session
  std::string matched_name;
  nanoseconds matched_at{0}, active_since{0};
  // sessions refused because the hand was in use (their activations are ignored)
  std::array<std::uint64_t, 8> turned_away{};
  std::size_t turned_away_next = 0;
  std::uint64_t ignored_logged = 0;  // the last session whose stale Hello was noted
  std::uint64_t others_seen = 0;     // link_.commands_from_others() at the last cycle
  std::uint64_t fallback_session = 0;  // the session a fallback ended (its controller may still stop it)
  std::optional<SessionMessage> pending;  // an activation waiting for its Hello
  std::uint64_t pending_id = 0;
  nanoseconds pending_since{0};
  control::HandState state = control::HandState::kInactive;
  bool fallback = false;
  nanoseconds fallback_at{0}, last_cmd_at{0};
  std::uint64_t last_cmd_seq = 0;
  bool world_running = !options_.pause_until_first_command;
  std::uint64_t skipped_seen = 0;
  nanoseconds t{0};

  // the session is over: a new nonce, so that only a fresh handshake starts the next one
  auto new_handshake = [&] {
    mine_.nonce = make_nonce();
    link_.offer_hello(mine_);
    matched = 0;
    matched_name.clear();
  };
  auto was_turned_away = [&](std::uint64_t id) {
    for (std::uint64_t x : turned_away)
      if (x != 0 && x == id) return true;
    return false;
  };

  // an activation restarts a simulated plant's world first (PlantOptions::on_activate)
  auto restart_and_activate = [&](std::string* why) {
    if (options_.on_activate) options_.on_activate();
    return hand_.activate(why);
  };

  for (;;) {
    const nanoseconds deadline = clock.wait();
    const nanoseconds woke = clock.woke();
    t = deadline - clock.start_time();
    if (clock.skipped() != skipped_seen) {
      timing_.add_skipped(clock.skipped() - skipped_seen);
      skipped_seen = clock.skipped();
    }
    if (stop && stop->load(std::memory_order_relaxed)) {
      res.end = PlantEnd::kOperatorStop;
      res.reason = "operator stop";
      break;
    }
    if (options_.max_duration_s > 0 && seconds(t) >= options_.max_duration_s) {
      res.end = PlantEnd::kDuration;
      res.reason = "max duration reached";
      break;
    }

    // session traffic (rare: may allocate when something arrived)
    if (std::optional<Hello> h = link_.poll_peer_hello()) {
      // the hand's owner: the active session's controller, or the one whose Hello matched
      // a moment ago and is activating
      const std::uint64_t owner = active != 0 ? active : (matched != 0 && woke - matched_at < kMatchHold ? matched : 0);
      const std::string mismatch = handshake_mismatch(*h, mine_);
      if (h->peer_nonce != mine_.nonce) {
        // a controller's announcement (peer_nonce 0), or a Hello of another handshake: an
        // earlier session of this plant, another plant, a stored (transient-local) sample
        if (h->peer_nonce != 0 && h->session_id != ignored_logged && log_) {
          ignored_logged = h->session_id;
          log_->note("ignored", t, "the Hello of " + h->name + " (session " + hex_id(h->session_id) +
                                       ") answers another handshake (not this plant's current nonce)");
        }
      } else if (owner != 0 && h->session_id != owner) {
        const std::string why = "the hand is in use: it serves " + matched_name + ", session " + hex_id(owner) +
                                (active != 0 ? ", active since " + seconds_text(active_since) : std::string(", activating")) +
                                "; refused " + h->name + ", session " + hex_id(h->session_id);
        link_.send({SessionMessage::Kind::kRefuse, Role::kPlant, h->session_id, why});
        turned_away[turned_away_next++ % turned_away.size()] = h->session_id;
        ++res.refused;
        res.last_refusal = why;
        std::fprintf(stderr, "dexphase plant: %s\n", why.c_str());
        if (log_) log_->note("refused", t, why);
      } else if (!mismatch.empty()) {
        link_.send({SessionMessage::Kind::kRefuse, Role::kPlant, h->session_id, mismatch});
        ++res.refused;
        res.last_refusal = mismatch;
        std::fprintf(stderr, "dexphase plant: refused %s: %s\n", h->name.c_str(), mismatch.c_str());
        if (log_) log_->note("refused", t, mismatch);
      } else {
        matched = h->session_id;
        matched_name = h->name;
        matched_at = woke;
        if (log_) log_->note("hello", t, "matched " + h->name);
      }
    }
    bool end_now = false;
    std::optional<SessionMessage> m = link_.poll_message();
    // an activation may overtake its Hello (they travel on two topics): it waits for the
    // Hello up to a second, then is refused
    if (!m && pending && (pending->session_id == matched || woke - pending_since > std::chrono::seconds(1)))
      m = std::exchange(pending, std::nullopt);
    if (m) {
      if (m->kind == SessionMessage::Kind::kActivate && (was_turned_away(m->session_id) ||
                                                          (active != 0 && m->session_id == active))) {
        // a controller told the hand is in use, or a repeated activation: nothing changes
      } else if (m->kind == SessionMessage::Kind::kActivate && pending && m->session_id == pending->session_id) {
        // the activation again while it waits for its Hello (a transport that repeats it
        // until answered, CAN): it keeps waiting, it is not refused
      } else if (m->kind == SessionMessage::Kind::kActivate) {
        std::string why;
        if (m->session_id != 0 && m->session_id != matched && !pending && pending_id != m->session_id) {
          pending = *m;
          pending_id = m->session_id;
          pending_since = woke;
        } else if (m->session_id == 0 || m->session_id != matched) {
          link_.send({SessionMessage::Kind::kRefuse, Role::kPlant, m->session_id,
                      "no matching Hello for this session (the handshake was refused or never offered)"});
        } else if (!restart_and_activate(&why)) {
          link_.send({SessionMessage::Kind::kRefuse, Role::kPlant, m->session_id, "the hand refused: " + why});
        } else {
          active = m->session_id;
          active_since = t;
          guard.start_session(active);
          state = control::HandState::kActive;
          if (options_.pause_until_first_command) world_running = false;
          fallback = false;
          // the session's frames echo its own commands: none yet (a controller in lockstep
          // takes the first frame echoing 0 as the session's initial frame)
          last_cmd_seq = 0;
          // from now: a simulated plant's world rebuild (on_activate) may have taken longer
          // than the command timeout
          const nanoseconds activated_at = monotonic_now();
          cmd_wd.arm(activated_at);
          last_cmd_at = activated_at;
          ++res.sessions;
          link_.send({SessionMessage::Kind::kAccept, Role::kPlant, active, ""});
          if (log_) log_->session(t, "active", "the controller activated the hand");
          if (log_) log_->note("activated", t, "active for " + matched_name);
        }
      } else if (m->kind == SessionMessage::Kind::kStop && m->session_id != 0 &&
                 (m->session_id == active || (fallback && m->session_id == fallback_session))) {
        // the controller's last command travels just ahead of its stop: when it is here,
        // the hand applies it before it stops (a lockstep world takes its last step, as the
        // simulation's does)
        // Only a command the transport still ties to this session: CAN forgets the session
        // with its stop frame, and a command it no longer ties to one is left unapplied and
        // uncounted, as every command after a stop is (not a refusal of this session's).
        if (state == control::HandState::kActive && !fallback && link_.take_command(cmd) &&
            link_.command_origin().session_id == active) {
          const PlantLink::CommandOrigin origin = link_.command_origin();
          if (guard.admit(cmd, origin.session_id, origin.dof).ok()) {
            hand_.write(cmd);
            last_cmd_seq = cmd.sequence;
            if (advance_) advance_();
          }
        }
        hand_.deactivate();
        state = control::HandState::kInactive;
        active = 0;
        guard.start_session(0);
        fallback = false;
        new_handshake();
        if (log_) log_->session(t, "inactive", "the controller ended the session");
        if (options_.once) {
          res.end = PlantEnd::kStopped;
          res.reason = "the controller ended the session";
          end_now = true;
        }
      }
    }

    // commands another participant sent (the transport kept them from the hand)
    if (const std::uint64_t others = link_.commands_from_others(); others != others_seen) {
      guard.count_wrong_sender(others - others_seen);
      others_seen = others;
      if (bool& logged = refusal_logged[static_cast<std::size_t>(control::CommandRefusal::kWrongSender)]; !logged) {
        logged = true;
        control::CommandVerdict v;
        v.reason = control::CommandRefusal::kWrongSender;
        v.field = "sender";
        log_refusal(log_, t, v, guard.refused(v.reason));
      }
    }

    // commands (checked before the hand gets them), watchdog
    if (state == control::HandState::kActive) {
      bool applied = false;
      const char* reason = nullptr;
      if (link_.take_command(cmd)) {
        const PlantLink::CommandOrigin origin = link_.command_origin();
        const control::CommandVerdict v = guard.admit(cmd, origin.session_id, origin.dof);
        if (v.ok()) {
          hand_.write(cmd);
          last_cmd_seq = cmd.sequence;
          cmd_wd.feed(woke);
          last_cmd_at = woke;
          world_running = true;
          applied = true;
        } else {
          bool& logged = refusal_logged[static_cast<std::size_t>(v.reason)];
          if (!logged) {
            logged = true;
            log_refusal(log_, t, v, guard.refused(v.reason));
          }
          if (options_.max_refused > 0 && guard.consecutive() >= options_.max_refused) {
            // the fault path: the reason is formatted once
            fallback_reason = std::to_string(guard.consecutive()) + " consecutive commands refused: " +
                              control::describe(v, joint_names);
            fallback_end = PlantEnd::kRefused;
            std::snprintf(fallback_text_.data(), fallback_text_.size(), "%s", fallback_reason.c_str());
            reason = fallback_text_.data();
          }
        }
      }
      if (!applied && !reason && (cmd_wd.expired(woke) || !link_.peer_alive())) {
        reason = cmd_wd.expired(woke) ? kNoCommands : kControllerLost;
        fallback_end = PlantEnd::kWatchdog;
        fallback_reason.clear();
        if (guard.consecutive() > 0) {
          // commands came, but none was valid: name the last refusal
          fallback_reason = std::string(reason) + " (" + std::to_string(guard.consecutive()) +
                            " consecutive commands refused: " + control::describe(guard.last_refusal(), joint_names) +
                            ")";
          std::snprintf(fallback_text_.data(), fallback_text_.size(), "%s", fallback_reason.c_str());
          reason = fallback_text_.data();
        }
      }
      if (reason) {
        fallback = true;
        fallback_at = woke;
        res.watchdog_latency_s = seconds(woke - last_cmd_at);
        state = control::HandState::kStopping;
        // the session is over for its controller; only a new handshake ends the fallback
        fallback_session = active;
        active = 0;
        guard.start_session(0);
        new_handshake();
        if (options_.fallback == Fallback::kRelax) {
          hand_.deactivate();
        } else {
          hold.relax();
          // where the hand is, inside its limits (a measured position may lie just past one)
          if (have_frame) hold.q_des = frame.q.cwiseMax(guard.limits().lower).cwiseMin(guard.limits().upper);
          hold.kp.setConstant(options_.hold_kp);
          hold.kd.setConstant(options_.hold_kd);
        }
        if (log_) {
          log_->watchdog(t, reason, seconds(woke - last_cmd_at));
          log_->session(t, "stopping", options_.fallback == Fallback::kHold ? "holding position" : "relaxed");
        }
        std::fprintf(stderr, "dexphase plant: %s; %s\n", reason,
                     options_.fallback == Fallback::kHold ? "holding position" : "relaxing the hand");
      }
    }
    if (guard.refused() != refused_reported) {
      refused_reported = guard.refused();
      link_.report_refused(refused_reported);
    }
    if (guard.refused() != refused_logged && woke >= next_refusal_count) {
      log_refusal_counts(log_, t, guard);
      refused_logged = guard.refused();
      next_refusal_count = woke + std::chrono::seconds(1);
    }
    if (fallback && options_.fallback == Fallback::kHold) hand_.write(hold);
    if (fallback && options_.once && seconds(woke - fallback_at) >= options_.fallback_hold_s) {
      const std::string why = fallback_reason.empty() ? std::string(kNoCommands) : fallback_reason;
      res.end = fallback_end;
      res.reason = why + (options_.fallback == Fallback::kHold ? "; held position" : "; relaxed");
      end_now = true;
    }

    if (world_running && advance_) advance_();
    if (hand_.read(frame)) have_frame = true;
    if (have_frame) link_.publish_state(frame, last_cmd_seq, state);
    CycleTiming ct;
    ct.deadline = deadline;
    ct.woke = woke;
    ct.done = monotonic_now();
    timing_.record(ct);
    ++res.cycles;
    if (end_now) break;
  }
  if (hand_.state() != control::HandState::kInactive) hand_.deactivate();
  // one last frame: inactive
  if (have_frame) link_.publish_state(frame, last_cmd_seq, control::HandState::kInactive);
  res.timing = timing_.summary();
  if (guard.refused() != refused_logged) log_refusal_counts(log_, t, guard);
  res.commands = guard;
  if (log_) log_->session(t, "ended", to_string(res.end));
  return res;
}

}  // namespace dexphase::hil
