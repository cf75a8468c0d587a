// Commands the hand must never apply: a plant (DdsPlantServer serving the grasp_cube
// Bullet world's SimHand) and a controller (DdsHand) in session, each test on a DDS domain
// of its own (ctest runs them in parallel: 57, 58, 59).
// A third participant with no part in the session writes the command topic with the IDL's
// own type, as any Cyclone program could (NaN and infinite values, huge torques, an old
// sequence number, a takeover with the session's id, another session's commands, the
// wrong joint count): the plant drops every one as not from the session's controller
// (wrong_sender) before any other check. The controller's own bad commands (a faulty
// controller) are refused by reason, and a run of them puts the hand into its fallback
// with a reason naming the refusal; another participant's flood never does.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <algorithm>
#include <cstdio>
#include <vector>
#include <limits>
#include <thread>

#include "dds/dds.h"
#include "dexphase/bridge/dds/dds_hand.hpp"
#include "dexphase/bridge/dds/dds_plant_server.hpp"
#include "dexphase/control/core/command_guard.hpp"
#include "dexphase/control/spec/scene_loader.hpp"
#include "dexphase/hil/handshake.hpp"
#include "dexphase/sim/sim_hand.hpp"
#include "dexphase/sim/world.hpp"
#include "dexphase_hand.h"

namespace dexphase {
namespace {

using control::CommandRefusal;
using namespace std::chrono_literals;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// A participant of its own on the domain writing the command topic (not the bridge's code).
class RogueWriter {
 public:
  RogueWriter(int domain, const std::string& prefix) {
    participant_ = dds_create_participant(domain, nullptr, nullptr);
    EXPECT_GT(participant_, 0) << dds_strretcode(participant_);
    topic_ = dds_create_topic(participant_, &dexphase_msg_HandCommand_desc, (prefix + "/hand_command").c_str(), nullptr,
                              nullptr);
    EXPECT_GT(topic_, 0) << dds_strretcode(topic_);
    dds_qos_t* q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
    writer_ = dds_create_writer(participant_, topic_, q, nullptr);
    dds_delete_qos(q);
    EXPECT_GT(writer_, 0) << dds_strretcode(writer_);
  }
  ~RogueWriter() {
    if (participant_ > 0) dds_delete(participant_);
  }
  bool write(const dexphase_msg_HandCommand& m) { return dds_write(writer_, &m) == DDS_RETCODE_OK; }

 private:
  dds_entity_t participant_ = 0, topic_ = 0, writer_ = 0;
};

struct Rig {
  explicit Rig(int domain, std::uint64_t max_refused) {
    applied.reserve(64);
    scene = control::load_scene_file(DEXPHASE_SCENES_DIR "/grasp_cube.yaml");
    EXPECT_TRUE(scene.ok());
    dds.domain = domain;
    dds.prefix = "dexphase_attack_test";
    rate = scene.spec.task.control_rate_hz;
    world = std::make_unique<sim::World>(scene.spec, *scene.hand);
    sim_hand = std::make_unique<sim::SimHand>(*world);
    layout = sim_hand->layout();
    hil::PlantOptions po;
    po.rate_hz = rate;
    po.once = true;
    po.pause_until_first_command = true;
    po.max_duration_s = 60;
    po.command_timeout = 30s;  // the refusals, not the watchdog, are under test
    po.fallback_hold_s = 0.05;
    po.command_limits = control::CommandLimits::of(*scene.hand);
    po.joint_names = scene.hand->dof_names();
    po.max_refused = max_refused;
    server = std::make_unique<bridge::dds::DdsPlantServer>(
        *sim_hand, hil::make_hello(hil::Role::kPlant, "plant (attack test)", *scene.hand, layout, rate), po, dds,
        nullptr, [this] { step(); });
    plant = std::thread([this] { result = server->run(&stop); });
    hand = std::make_unique<bridge::dds::DdsHand>(dds, layout);
    hil::Hello mine = hil::make_hello(hil::Role::kController, "controller (attack test)", *scene.hand, layout, rate);
    mine.session_id = session;
    mine.nonce = hil::make_nonce();
    // the handshake: the plant's Hello first, then ours answering its nonce
    const std::optional<hil::Hello> plant_hello = hand->wait_peer_hello(20s);
    EXPECT_TRUE(plant_hello.has_value());
    if (plant_hello) mine.peer_nonce = plant_hello->nonce;
    hand->offer_hello(mine);
    std::string why;
    activated = hand->activate(&why);
    EXPECT_TRUE(activated) << why;
    frame.resize(layout);
  }
  ~Rig() {
    stop = true;
    if (plant.joinable()) plant.join();
  }

  // the plant's step (its thread): what the hand applied, recorded
  void step() {
    const control::HandCommand& c = sim_hand->command();
    world->step(c);
    if (c.sequence != last_applied) {
      last_applied = c.sequence;
      if (applied.size() < applied.capacity()) applied.push_back(c.sequence);
    }
    if (!(c.tau_ff.allFinite() && c.q_des.allFinite() && c.qd_des.allFinite() && c.kp.allFinite() && c.kd.allFinite()))
      ++non_finite_applied;
    max_tau = std::max(max_tau, c.tau_ff.cwiseAbs().maxCoeff());
  }
  // the controller's commands 1..n, each applied before the next (the plant keeps only the newest)
  bool controller_writes(std::uint64_t n) { return controller_writes_from(1, n); }
  bool controller_writes_from(std::uint64_t first, std::uint64_t last) {
    for (std::uint64_t s = first; s <= last; ++s)
      if (!hand->write(legit(s)) || !echoed(s)) return false;
    return true;
  }
  // a command through the controller's own link (its participant and session), taken by
  // the plant before this returns
  bool own_write(const control::HandCommand& c) {
    const std::uint64_t before = server->link().commands_received();
    if (!hand->write(c)) return false;
    if (!server->link().wait_for_command(before, 5s)) return false;
    settle();
    return true;
  }
  // the controller's command: small torques, the mid-range setpoints
  control::HandCommand legit(std::uint64_t seq) const {
    control::HandCommand c;
    c.resize(layout.dof);
    c.sequence = seq;
    for (int i = 0; i < layout.dof; ++i) {
      const control::Joint& j = scene.hand->dof_joint(i);
      c.tau_ff[i] = 0.05 * j.effort_limit;
      c.q_des[i] = 0.5 * (j.lower + j.upper);
      c.kp[i] = 2.0;
      c.kd[i] = 0.05;
    }
    return c;
  }
  // the plant had a full cycle after the last command arrived: two states published since
  void settle() {
    for (int k = 0; k < 3; ++k) {
      const std::uint64_t seen = hand->states_received();
      hand->wait_for_state(seen, 5s);
      while (hand->read(frame)) {
        if (!frame.q.allFinite()) ++non_finite_frames;
      }
    }
  }
  // wait until the plant echoes `seq` as applied
  bool echoed(std::uint64_t seq) {
    for (int k = 0; k < 2000; ++k) {
      const std::uint64_t seen = hand->states_received();
      hand->wait_for_state(seen, 50ms);
      while (hand->read(frame)) {
      }
      if (hand->echoed_command_sequence() == seq) return true;
    }
    return false;
  }
  bool rogue_write(RogueWriter& rogue, const dexphase_msg_HandCommand& m) {
    const std::uint64_t before = server->link().commands_received();
    if (!rogue.write(m)) return false;
    if (!server->link().wait_for_command(before, 5s)) return false;
    settle();
    return true;
  }
  dexphase_msg_HandCommand sample(const control::HandCommand& c, std::uint64_t session_id) const {
    dexphase_msg_HandCommand m{};
    m.sequence_number = c.sequence;
    m.session_id = session_id;
    // the command's own joint count (a wrong-sized one says so on the wire)
    const int dof = static_cast<int>(c.tau_ff.size());
    m.dof = static_cast<std::uint16_t>(dof);
    for (int i = 0; i < dof; ++i) {
      m.tau_ff[i] = c.tau_ff[i];
      m.q_des[i] = c.q_des[i];
      m.qd_des[i] = c.qd_des[i];
      m.kp[i] = c.kp[i];
      m.kd[i] = c.kd[i];
    }
    return m;
  }

  const std::uint64_t session = 0x5e55'10aa'0001ULL;
  control::LoadedScene scene;
  bridge::dds::DdsOptions dds;
  double rate = 0;
  std::unique_ptr<sim::World> world;
  std::unique_ptr<sim::SimHand> sim_hand;
  control::SensorLayout layout;
  std::unique_ptr<bridge::dds::DdsPlantServer> server;
  std::atomic<bool> stop{false};
  hil::PlantResult result;
  std::thread plant;
  std::unique_ptr<bridge::dds::DdsHand> hand;
  control::SensorFrame frame;
  bool activated = false;
  int non_finite_frames = 0;
  // written by the plant's thread, read after it ended
  std::vector<std::uint64_t> applied = std::vector<std::uint64_t>();
  std::uint64_t last_applied = 0;
  int non_finite_applied = 0;
  double max_tau = 0.0;
};

// the bad commands of one round: NaN torques, an infinite gain, huge torques, an old
// sequence (the hand would go back to the first command), the wrong joint count
std::vector<control::HandCommand> bad_round(const Rig& rig, std::uint64_t& seq) {
  std::vector<control::HandCommand> out;
  control::HandCommand c = rig.legit(++seq);
  c.tau_ff.setConstant(kNaN);
  out.push_back(c);
  c = rig.legit(++seq);
  c.kp[0] = kInf;
  out.push_back(c);
  c = rig.legit(++seq);
  c.tau_ff.setConstant(1e6);
  out.push_back(c);
  c = rig.legit(1);
  c.kp.setZero();
  c.tau_ff.setZero();
  out.push_back(c);
  c = rig.legit(++seq);
  c.resize(rig.layout.dof - 1);
  out.push_back(c);
  return out;
}

TEST(DdsCommandAttack, AnotherParticipantsCommandsNeverReachTheHand) {
  Rig rig(57, 0);
  ASSERT_TRUE(rig.activated);
  // the controller's commands 1..5
  ASSERT_TRUE(rig.controller_writes(5)) << "the plant applied the controller's commands";

  RogueWriter rogue(rig.dds.domain, rig.dds.prefix);
  std::uint64_t seq = 100;
  int rogue_sent = 0;
  for (int round = 0; round < 3; ++round) {
    // a third participant: the bad commands, a takeover with the right session id and a
    // newer sequence (valid values), another session's command
    for (const control::HandCommand& c : bad_round(rig, seq)) {
      ASSERT_TRUE(rig.rogue_write(rogue, rig.sample(c, rig.session)));
      ++rogue_sent;
    }
    control::HandCommand takeover = rig.legit(++seq);
    takeover.q_des.setConstant(-1.49);
    ASSERT_TRUE(rig.rogue_write(rogue, rig.sample(takeover, rig.session)));
    ASSERT_TRUE(rig.rogue_write(rogue, rig.sample(takeover, rig.session + 1)));
    rogue_sent += 2;
  }
  // the hand still applies the controller's last command; its state stays finite
  EXPECT_EQ(rig.hand->echoed_command_sequence(), 5u);
  EXPECT_EQ(rig.non_finite_frames, 0);
  rig.hand->deactivate();  // the controller ends the session
  rig.plant.join();
  const hil::PlantResult& r = rig.result;
  EXPECT_EQ(r.end, hil::PlantEnd::kStopped) << r.reason;
  // what the hand applied: the controller's commands only
  EXPECT_EQ(rig.applied, (std::vector<std::uint64_t>{1, 2, 3, 4, 5}));
  EXPECT_EQ(rig.non_finite_applied, 0);
  EXPECT_LE(rig.max_tau, rig.legit(1).tau_ff.cwiseAbs().maxCoeff());
  EXPECT_TRUE(rig.world->frame().q.allFinite());
  EXPECT_EQ(r.commands.applied(), 5u);
  // every one of them refused as not the session's controller's, before any other check
  EXPECT_EQ(r.commands.refused(CommandRefusal::kWrongSender), static_cast<std::uint64_t>(rogue_sent));
  EXPECT_EQ(r.commands.refused(), static_cast<std::uint64_t>(rogue_sent));
  std::printf("observed: %llu applied, %s\n", static_cast<unsigned long long>(r.commands.applied()),
              r.commands.counts_text().c_str());
}

TEST(DdsCommandAttack, TheControllersOwnBadCommandsAreRefusedByReasonAndNeverApplied) {
  Rig rig(59, 0);
  ASSERT_TRUE(rig.activated);
  ASSERT_TRUE(rig.controller_writes(5));
  // a faulty controller (its own participant and session): each bad command is checked
  std::uint64_t seq = 100;
  for (int round = 0; round < 3; ++round)
    for (const control::HandCommand& c : bad_round(rig, seq)) ASSERT_TRUE(rig.own_write(c));
  EXPECT_EQ(rig.hand->echoed_command_sequence(), 5u);
  // the controller learns the plant's count from its heartbeats (10 Hz)
  for (int k = 0; k < 100 && rig.hand->hand_commands_refused() != 15; ++k) std::this_thread::sleep_for(50ms);
  EXPECT_EQ(rig.hand->hand_commands_refused(), 15);
  EXPECT_EQ(rig.non_finite_frames, 0);
  rig.hand->deactivate();
  rig.plant.join();
  const hil::PlantResult& r = rig.result;
  EXPECT_EQ(r.end, hil::PlantEnd::kStopped) << r.reason;
  EXPECT_EQ(rig.applied, (std::vector<std::uint64_t>{1, 2, 3, 4, 5}));
  EXPECT_EQ(rig.non_finite_applied, 0);
  EXPECT_LE(rig.max_tau, rig.legit(1).tau_ff.cwiseAbs().maxCoeff());
  EXPECT_EQ(r.commands.applied(), 5u);
  EXPECT_EQ(r.commands.refused(CommandRefusal::kNonFinite), 6u);
  EXPECT_EQ(r.commands.refused(CommandRefusal::kOutOfRange), 3u);
  EXPECT_EQ(r.commands.refused(CommandRefusal::kStaleSequence), 3u);
  EXPECT_EQ(r.commands.refused(CommandRefusal::kSizeMismatch), 3u);
  EXPECT_EQ(r.commands.refused(CommandRefusal::kWrongSession), 0u);
  EXPECT_EQ(r.commands.refused(CommandRefusal::kWrongSender), 0u);
  std::printf("observed: %llu applied, %s\n", static_cast<unsigned long long>(r.commands.applied()),
              r.commands.counts_text().c_str());
}

TEST(DdsCommandAttack, AFloodOfNaNCommandsHoldsTheHandAndEndsTheSessionNamingTheRefusal) {
  Rig rig(58, 8);
  ASSERT_TRUE(rig.activated);
  ASSERT_TRUE(rig.controller_writes(3));
  // another participant's flood does not end the owner's session (it is not the owner's run)
  RogueWriter rogue(rig.dds.domain, rig.dds.prefix);
  std::uint64_t seq = 1000;
  for (int k = 0; k < 20; ++k) {
    control::HandCommand c = rig.legit(++seq);
    c.tau_ff[0] = kNaN;
    ASSERT_TRUE(rig.rogue_write(rogue, rig.sample(c, rig.session)));
  }
  ASSERT_TRUE(rig.controller_writes_from(4, 4)) << "the session goes on after the rogue flood";
  // the controller's own run of 8 refused commands is a fallback
  for (int k = 0; k < 8; ++k) {
    control::HandCommand c = rig.legit(++seq);
    c.tau_ff[0] = kNaN;
    ASSERT_TRUE(rig.own_write(c));
  }
  rig.plant.join();
  const hil::PlantResult& r = rig.result;
  EXPECT_EQ(r.end, hil::PlantEnd::kRefused);
  EXPECT_EQ(r.reason, "8 consecutive commands refused: non_finite (joint " + rig.scene.hand->dof_names()[0] +
                          " tau_ff nan); held position");
  EXPECT_EQ(r.commands.applied(), 4u);
  EXPECT_EQ(r.commands.refused(CommandRefusal::kNonFinite), 8u);
  EXPECT_EQ(r.commands.refused(CommandRefusal::kWrongSender), 20u);
  // the controller's commands, then the plant's hold (sequence 0)
  EXPECT_EQ(rig.applied, (std::vector<std::uint64_t>{1, 2, 3, 4, 0}));
  EXPECT_EQ(rig.non_finite_applied, 0);
  EXPECT_LE(rig.max_tau, rig.legit(1).tau_ff.cwiseAbs().maxCoeff());
  EXPECT_TRUE(rig.world->frame().q.allFinite());
  std::printf("observed: %llu applied, %s; %s\n", static_cast<unsigned long long>(r.commands.applied()),
              r.commands.counts_text().c_str(), r.reason.c_str());
}

}  // namespace
}  // namespace dexphase
