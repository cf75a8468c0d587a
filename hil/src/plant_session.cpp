#include "dexphase/hil/plant_session.hpp"

#include <cmath>
#include <cstdio>
#include <utility>

namespace dexphase::hil {

namespace {

using std::chrono::nanoseconds;

double seconds(nanoseconds d) { return static_cast<double>(d.count()) * 1e-9; }

constexpr const char* kNoCommands = "watchdog: no command from the controller within the command timeout";
constexpr const char* kControllerLost = "watchdog: the controller's liveliness was lost";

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
      const std::string mismatch = handshake_mismatch(*h, mine_);
      if (!mismatch.empty()) {
        link_.send({SessionMessage::Kind::kRefuse, Role::kPlant, h->session_id, mismatch});
        ++res.refused;
        res.last_refusal = mismatch;
        std::fprintf(stderr, "dexphase plant: refused %s: %s\n", h->name.c_str(), mismatch.c_str());
        if (log_) log_->note("refused", t, mismatch);
      } else {
        matched = h->session_id;
        matched_name = h->name;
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
      if (m->kind == SessionMessage::Kind::kActivate) {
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
          state = control::HandState::kActive;
          if (options_.pause_until_first_command) world_running = false;
          fallback = false;
          cmd_wd.arm(woke);
          last_cmd_at = woke;
          ++res.sessions;
          link_.send({SessionMessage::Kind::kAccept, Role::kPlant, active, ""});
          if (log_) log_->session(t, "active", "the controller activated the hand");
          if (log_) log_->note("activated", t, "active for " + matched_name);
        }
      } else if (m->kind == SessionMessage::Kind::kStop && m->session_id == active && active != 0) {
        hand_.deactivate();
        state = control::HandState::kInactive;
        active = 0;
        fallback = false;
        if (log_) log_->session(t, "inactive", "the controller ended the session");
        if (options_.once) {
          res.end = PlantEnd::kStopped;
          res.reason = "the controller ended the session";
          end_now = true;
        }
      }
    }

    // commands, watchdog
    if (state == control::HandState::kActive) {
      if (link_.take_command(cmd)) {
        hand_.write(cmd);
        last_cmd_seq = cmd.sequence;
        cmd_wd.feed(woke);
        last_cmd_at = woke;
        world_running = true;
      } else if (cmd_wd.expired(woke) || !link_.peer_alive()) {
        const char* reason = cmd_wd.expired(woke) ? kNoCommands : kControllerLost;
        fallback = true;
        fallback_at = woke;
        res.watchdog_latency_s = seconds(woke - last_cmd_at);
        state = control::HandState::kStopping;
        if (options_.fallback == Fallback::kRelax) {
          hand_.deactivate();
        } else {
          hold.relax();
          if (have_frame) hold.q_des = frame.q;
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
    if (fallback && options_.fallback == Fallback::kHold) hand_.write(hold);
    if (fallback && options_.once && seconds(woke - fallback_at) >= options_.fallback_hold_s) {
      res.end = PlantEnd::kWatchdog;
      res.reason = options_.fallback == Fallback::kHold ? std::string(kNoCommands) + "; held position"
                                                        : std::string(kNoCommands) + "; relaxed";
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
  if (log_) log_->session(t, "ended", to_string(res.end));
  return res;
}

}  // namespace dexphase::hil
