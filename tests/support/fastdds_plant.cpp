// The hand side of a session written with Fast DDS (fastdds_peer.hpp) instead of the
// bridge: the scene's Bullet world (sim::SimHand) served through hil::PlantSession (the
// handshake, lifecycle, command checks and watchdog, which know no middleware) over a
// hil::PlantLink of its own on Fast DDS. Every byte on the bus is written and read by Fast
// DDS, so a dexphase controller (Cyclone) carried through handshake, activation, a task
// and the stop by it shows that the two implementations interoperate on the protocol of
// docs/hil.md.
//
// Usage: fastdds_plant SCENE [--domain D] [--naming dexphase|ros2] [--prefix P]
//                      [--namespace NS] [--lockstep 0|1] [--command-timeout S]
//                      [--max-duration S]
// Serves one session (the first controller whose handshake matches) and ends with it.
// Prints "serving hand ..." once its endpoints exist and "plant ended: END (REASON)" and
// the command counts at the end. Exit 0 when the controller ended the session, 1 on a
// watchdog or refusal end, 2 on a bad argument or scene, 3 on a Fast DDS error.
//
// A test peer, not the product: the command mailbox takes a mutex (the bridge's plant,
// bridge/dds, keeps its tick path lock-free).
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <unistd.h>

#include "dexphase/control/core/command_guard.hpp"
#include "dexphase/control/spec/scene_loader.hpp"
#include "dexphase/hil/handshake.hpp"
#include "dexphase/hil/link.hpp"
#include "dexphase/hil/operator_stop.hpp"
#include "dexphase/hil/plant_session.hpp"
#include "dexphase/sim/sim_hand.hpp"
#include "dexphase/sim/world.hpp"
#include "fastdds_peer.hpp"

namespace {

using namespace dexphase;
using namespace dexphase::fastdds_peer;
using Clock = std::chrono::steady_clock;

// The participant of a sample's writer: its GUID prefix, hashed (never 0)
std::uint64_t participant_of(const fdds::SampleInfo& info) {
  std::uint64_t h = 1469598103934665603ull;
  for (auto b : info.sample_identity.writer_guid().guidPrefix.value) {
    h ^= static_cast<unsigned char>(b);
    h *= 1099511628211ull;
  }
  return h == 0 ? 1 : h;
}

template <class T>
class FastDdsPlantLink final : public hil::PlantLink {
 public:
  FastDdsPlantLink(const Where& where, const control::SensorLayout& layout)
      : layout_(layout), part_(Participant::make<T>(where, "fastdds_plant")), commands_(*this), hellos_(*this),
        sessions_(*this), heartbeats_(*this) {
    command_reader_ = part_.reader(part_.command, stream_reader_qos<T>(), &commands_);
    hello_reader_ = part_.reader(part_.hello, latched_reader_qos(16), &hellos_);
    session_reader_ = part_.reader(part_.session, latched_reader_qos(16), &sessions_);
    heartbeat_reader_ = part_.reader(part_.heartbeat, heartbeat_reader_qos(), &heartbeats_);
    state_writer_ = part_.writer(part_.state, stream_writer_qos<T>());
    hello_writer_ = part_.writer(part_.hello, latched_writer_qos(1));
    session_writer_ = part_.writer(part_.session, latched_writer_qos(16));
    heartbeat_writer_ = part_.writer(part_.heartbeat, heartbeat_writer_qos());
    beating_ = std::thread([this] {
      std::uint64_t count = 0;
      while (!stop_.load()) {
        typename T::Heartbeat h;
        h.role(1);
        h.session_id(accepted_.load());
        h.count(count++);
        h.stamp_ns(std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count());
        h.state(state_.load());
        h.commands_refused(refused_.load());
        heartbeat_writer_->write(&h);
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
    });
  }
  ~FastDdsPlantLink() override {
    stop_ = true;
    if (beating_.joinable()) beating_.join();
  }

  void offer_hello(const hil::Hello& mine) override {
    typename T::Hello m;
    m.role(mine.role == hil::Role::kController ? 0 : 1);
    m.session_id(mine.session_id);
    m.nonce(mine.nonce);
    m.peer_nonce(mine.peer_nonce);
    m.protocol_version(mine.protocol_version);
    m.name() = mine.name;
    m.hand_name() = mine.hand_name;
    m.hand_model_hash() = mine.hand_model_hash;
    const std::size_t n = std::min(mine.joint_names.size(), m.joint_names().size());
    m.joint_count(static_cast<std::uint16_t>(n));
    for (std::size_t i = 0; i < n; ++i) m.joint_names()[i].value() = mine.joint_names[i];
    m.control_rate_hz(mine.control_rate_hz);
    m.dof(static_cast<std::uint16_t>(mine.layout.dof));
    m.fingers(static_cast<std::uint16_t>(mine.layout.fingers));
    m.skin_per_tick(static_cast<std::uint16_t>(mine.layout.skin_samples_per_tick));
    hello_writer_->write(&m);
  }

  void send(const hil::SessionMessage& s) override {
    if (s.kind == hil::SessionMessage::Kind::kAccept) {
      // the accepted session's controller owns the hand: its participant is the only sender
      std::lock_guard<std::mutex> lock(mutex_);
      const auto it = hello_senders_.find(s.session_id);
      owner_.store(it == hello_senders_.end() ? 0 : it->second);
      accepted_.store(s.session_id);
    }
    typename T::Session m;
    m.kind(static_cast<std::uint8_t>(s.kind));
    T::set_from(m, s.from == hil::Role::kController ? 0 : 1);
    m.session_id(s.session_id);
    m.reason() = s.reason.substr(0, 1023);
    session_writer_->write(&m);
  }

  std::optional<hil::Hello> poll_peer_hello() override { return pop(peer_hellos_); }
  std::optional<hil::SessionMessage> poll_message() override { return pop(messages_); }

  bool take_command(control::HandCommand& out) override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!fresh_) return false;
    fresh_ = false;
    const typename T::HandCommand& m = command_;
    origin_.session_id = m.session_id();
    origin_.dof = m.dof();
    out.sequence = m.sequence_number();
    const int dof = m.dof();
    // a wrong joint count goes to the plant's check as it came (CommandGuard: size_mismatch)
    if (dof != out.tau_ff.size() || dof > static_cast<int>(m.tau_ff().size())) return true;
    out.stamp = std::chrono::nanoseconds(m.stamp_ns());
    out.marks = m.marks();
    for (int i = 0; i < dof; ++i) {
      out.tau_ff[i] = m.tau_ff()[i];
      out.q_des[i] = m.q_des()[i];
      out.qd_des[i] = m.qd_des()[i];
      out.kp[i] = m.kp()[i];
      out.kd[i] = m.kd()[i];
    }
    return true;
  }
  CommandOrigin command_origin() const override { return origin_; }
  std::uint64_t commands_from_others() const override { return from_others_.load(); }
  void report_refused(std::uint64_t total) override { refused_.store(total); }

  void publish_state(const control::SensorFrame& f, std::uint64_t echoed, control::HandState state) override {
    typename T::HandState m;
    const int dof = static_cast<int>(f.q.size()), fingers = static_cast<int>(f.tip_force.cols()),
              skin = static_cast<int>(f.skin_accel.cols());
    if (dof > static_cast<int>(m.q().size()) || fingers > static_cast<int>(m.stress_rate().size()) ||
        fingers * skin > static_cast<int>(m.skin_accel().size()))
      return;
    const std::uint8_t s = state == control::HandState::kInactive ? 0
                           : state == control::HandState::kActive ? 1
                           : state == control::HandState::kStopping ? 2
                                                                      : 3;
    state_.store(s);
    m.stamp_ns(f.stamp.count());
    m.frame_seq(f.sequence);
    m.command_seq(echoed);
    m.session_id(s == 0 ? 0 : accepted_.load());
    m.state(s);
    m.dof(static_cast<std::uint16_t>(dof));
    m.fingers(static_cast<std::uint16_t>(fingers));
    m.skin_per_tick(static_cast<std::uint16_t>(skin));
    for (int i = 0; i < dof; ++i) {
      m.q()[i] = f.q[i];
      m.qd()[i] = f.qd[i];
      m.tau()[i] = f.tau[i];
    }
    for (int k = 0; k < fingers; ++k) {
      for (int a = 0; a < 3; ++a) m.tip_force()[3 * k + a] = f.tip_force(a, k);
      for (int j = 0; j < skin; ++j) m.skin_accel()[k * skin + j] = f.skin_accel(k, j);
      m.stress_rate()[k] = f.stress_rate[k];
    }
    state_writer_->write(&m);
  }

  // the controller's heartbeats came within the bridge's 250 ms deadline
  bool peer_alive() const override {
    const std::int64_t last = last_heartbeat_ns_.load();
    return last != 0 && std::chrono::nanoseconds(now_ns() - last) < std::chrono::milliseconds(250);
  }

 private:
  static std::int64_t now_ns() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
  }
  template <class V>
  std::optional<V> pop(std::deque<V>& q) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (q.empty()) return std::nullopt;
    V v = std::move(q.front());
    q.pop_front();
    return v;
  }

  struct Commands : fdds::DataReaderListener {
    explicit Commands(FastDdsPlantLink& l) : link(l) {}
    void on_data_available(fdds::DataReader* r) override {
      typename T::HandCommand m;
      fdds::SampleInfo info;
      while (r->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        const std::uint64_t owner = link.owner_.load();
        if (owner != 0 && participant_of(info) != owner) {
          link.from_others_.fetch_add(1);  // never displaces the owner's command
          continue;
        }
        std::lock_guard<std::mutex> lock(link.mutex_);
        link.command_ = m;
        link.fresh_ = true;
      }
    }
    FastDdsPlantLink& link;
  };
  struct Hellos : fdds::DataReaderListener {
    explicit Hellos(FastDdsPlantLink& l) : link(l) {}
    void on_data_available(fdds::DataReader* r) override {
      typename T::Hello m;
      fdds::SampleInfo info;
      while (r->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data || m.role() != 0) continue;
        hil::Hello h;
        h.role = hil::Role::kController;
        h.session_id = m.session_id();
        h.nonce = m.nonce();
        h.peer_nonce = m.peer_nonce();
        h.protocol_version = m.protocol_version();
        h.name = m.name().to_string();
        h.hand_name = m.hand_name().to_string();
        h.hand_model_hash = m.hand_model_hash().to_string();
        for (unsigned i = 0; i < m.joint_count() && i < m.joint_names().size(); ++i)
          h.joint_names.push_back(m.joint_names()[i].value().to_string());
        h.control_rate_hz = m.control_rate_hz();
        h.layout.dof = m.dof();
        h.layout.fingers = m.fingers();
        h.layout.skin_samples_per_tick = m.skin_per_tick();
        std::lock_guard<std::mutex> lock(link.mutex_);
        link.hello_senders_[h.session_id] = participant_of(info);
        link.peer_hellos_.push_back(std::move(h));
      }
    }
    FastDdsPlantLink& link;
  };
  struct Sessions : fdds::DataReaderListener {
    explicit Sessions(FastDdsPlantLink& l) : link(l) {}
    void on_data_available(fdds::DataReader* r) override {
      typename T::Session m;
      fdds::SampleInfo info;
      while (r->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data || T::from(m) != 0) continue;
        hil::SessionMessage s;
        s.kind = m.kind() <= 3 ? static_cast<hil::SessionMessage::Kind>(m.kind()) : hil::SessionMessage::Kind::kRefuse;
        s.from = hil::Role::kController;
        s.session_id = m.session_id();
        s.reason = m.reason().to_string();
        std::lock_guard<std::mutex> lock(link.mutex_);
        link.messages_.push_back(std::move(s));
      }
    }
    FastDdsPlantLink& link;
  };
  struct Heartbeats : fdds::DataReaderListener {
    explicit Heartbeats(FastDdsPlantLink& l) : link(l) {}
    void on_data_available(fdds::DataReader* r) override {
      typename T::Heartbeat m;
      fdds::SampleInfo info;
      while (r->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
        if (info.valid_data && m.role() == 0) link.last_heartbeat_ns_.store(now_ns());
    }
    FastDdsPlantLink& link;
  };

  control::SensorLayout layout_;
  std::mutex mutex_;  // the listeners' data below
  typename T::HandCommand command_;
  bool fresh_ = false;
  std::deque<hil::Hello> peer_hellos_;
  std::deque<hil::SessionMessage> messages_;
  std::map<std::uint64_t, std::uint64_t> hello_senders_;  // session id -> participant
  CommandOrigin origin_;
  std::atomic<std::uint64_t> owner_{0}, accepted_{0}, from_others_{0}, refused_{0};
  std::atomic<std::uint8_t> state_{0};
  std::atomic<std::int64_t> last_heartbeat_ns_{0};
  std::atomic<bool> stop_{false};
  Participant part_;
  Commands commands_;
  Hellos hellos_;
  Sessions sessions_;
  Heartbeats heartbeats_;
  fdds::DataReader *command_reader_ = nullptr, *hello_reader_ = nullptr, *session_reader_ = nullptr,
                   *heartbeat_reader_ = nullptr;
  fdds::DataWriter *state_writer_ = nullptr, *hello_writer_ = nullptr, *session_writer_ = nullptr,
                   *heartbeat_writer_ = nullptr;
  std::thread beating_;
};

// The scene's world and its SimHand; with lockstep one period per controller command
// (the controller's clock paces the world, as `dexphase plant --lockstep` does), at most
// 8 when a cycle came late and only the newest command was kept.
class ScenePlant final : public control::HandBackend {
 public:
  ScenePlant(const control::SceneSpec& spec, const control::HandModel& model, bool lockstep)
      : spec_(spec), model_(model), lockstep_(lockstep) {
    build();
  }
  void restart() { build(); }
  void advance() {
    int steps = 1;
    if (lockstep_ && hand_->state() == control::HandState::kActive) {
      if (received_ == stepped_) return;
      if (stepped_ != 0 && received_ > stepped_) steps = static_cast<int>(std::min<std::uint64_t>(received_ - stepped_, 8));
      stepped_ = received_;
    }
    for (int i = 0; i < steps; ++i) world_->step(hand_->command());
  }
  control::SensorLayout layout() const override { return hand_->layout(); }
  bool activate(std::string* why) override { return hand_->activate(why); }
  void deactivate() override { hand_->deactivate(); }
  std::string fault_reason() const override { return hand_->fault_reason(); }
  control::HandState state() const override { return hand_->state(); }
  bool read(control::SensorFrame& out) override { return hand_->read(out); }
  bool write(const control::HandCommand& cmd) override {
    if (!hand_->write(cmd)) return false;
    received_ = cmd.sequence;
    return true;
  }

 private:
  void build() {
    world_ = std::make_unique<sim::World>(spec_, model_);
    hand_ = std::make_unique<sim::SimHand>(*world_);
    stepped_ = received_ = 0;
  }
  const control::SceneSpec& spec_;
  const control::HandModel& model_;
  bool lockstep_;
  std::unique_ptr<sim::World> world_;
  std::unique_ptr<sim::SimHand> hand_;
  std::uint64_t stepped_ = 0, received_ = 0;
};

bool number(const std::string& v, double lo, double hi, double& out) {
  char* end = nullptr;
  out = std::strtod(v.c_str(), &end);
  return !v.empty() && !*end && std::isfinite(out) && out >= lo && out <= hi;
}

template <class T>
int serve(const Where& where, control::LoadedScene& scene, bool lockstep, double command_timeout_s,
          double max_duration_s) {
  ScenePlant plant(scene.spec, *scene.hand, lockstep);
  const double rate = scene.spec.task.control_rate_hz;
  const control::SensorLayout layout = plant.layout();
  hil::Hello hello = hil::make_hello(
      hil::Role::kPlant, "fastdds_plant " + scene.spec.name + " (pid " + std::to_string(getpid()) + ")", *scene.hand,
      layout, rate);
  hil::PlantOptions options;
  options.rate_hz = rate;
  options.once = true;
  options.pause_until_first_command = true;
  options.command_timeout = std::chrono::nanoseconds(std::llround(command_timeout_s * 1e9));
  options.max_duration_s = max_duration_s;
  options.command_limits = control::CommandLimits::of(*scene.hand);
  options.joint_names = scene.hand->dof_names();
  options.on_activate = [&] { plant.restart(); };
  FastDdsPlantLink<T> link(where, layout);
  std::cout << "serving hand " << scene.hand->name() << " on Fast DDS, domain " << where.domain << ", topics "
            << where.topic("*") << (lockstep ? " (lockstep)" : "") << std::endl;
  const std::atomic<bool>& stop = hil::install_operator_stop();
  hil::PlantSession session(link, plant, hello, options, nullptr, [&] { plant.advance(); });
  const hil::PlantResult r = session.run(&stop);
  std::cout << "plant ended: " << hil::to_string(r.end) << " (" << r.reason << "), " << r.sessions << " session(s)\n"
            << "commands: " << r.commands.applied() << " applied, " << r.commands.counts_text() << "\n"
            << r.timing.table() << std::flush;
  return r.end == hil::PlantEnd::kWatchdog || r.end == hil::PlantEnd::kRefused ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  const char* usage =
      "usage: fastdds_plant SCENE [--domain D] [--naming dexphase|ros2] [--prefix P] [--namespace NS]\n"
      "                     [--lockstep 0|1] [--command-timeout S] [--max-duration S]\n";
  if (argc < 2) {
    std::fputs(usage, stderr);
    return 2;
  }
  Where where;
  bool lockstep = false;
  double command_timeout_s = 0.5, max_duration_s = 300;
  for (int i = 2; i < argc; i += 2) {
    if (i + 1 >= argc) {
      std::fprintf(stderr, "fastdds_plant: error: %s: expected a value\n%s", argv[i], usage);
      return 2;
    }
    const std::string k = argv[i], v = argv[i + 1];
    std::string bad;
    const int r = where_arg(k, v, where, &bad);
    double x = 0;
    if (r < 0) {
    } else if (r == 1) {
      continue;
    } else if (k == "--lockstep" && (v == "0" || v == "1")) {
      lockstep = v == "1";
      continue;
    } else if (k == "--command-timeout" && number(v, 0.001, 600, x)) {
      command_timeout_s = x;
      continue;
    } else if (k == "--max-duration" && number(v, 1, 3600, x)) {
      max_duration_s = x;
      continue;
    } else {
      bad = k + ": not an option, or `" + v + "` is not a value of it";
    }
    std::fprintf(stderr, "fastdds_plant: error: %s\n%s", bad.c_str(), usage);
    return 2;
  }
  control::LoadedScene scene = control::load_scene_file(argv[1]);
  if (!scene.ok() || !scene.hand) {
    std::fprintf(stderr, "fastdds_plant: error: %s: the scene did not load%s\n", argv[1],
                 scene.ok() ? " (it has no hand model)" : "");
    std::fputs(scene.diagnostics.str().c_str(), stderr);
    return 2;
  }
  try {
    return where.ros2() ? serve<Ros2Types>(where, scene, lockstep, command_timeout_s, max_duration_s)
                        : serve<DexphaseTypes>(where, scene, lockstep, command_timeout_s, max_duration_s);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fastdds_plant: error: %s\n", e.what());
    return 3;
  }
}
