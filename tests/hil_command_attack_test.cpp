// A rogue writer on the command topic: a plant (DdsPlantServer serving the grasp_cube
// Bullet world's SimHand) and a controller (DdsHand) in session on their own DDS domain,
// and a third participant with no part in the session writing the command topic with the
// IDL's own type, as any Cyclone program could: NaN and infinite values, huge torques, an
// old sequence number, another session's commands, the wrong joint count. The plant
// applies none of them (the hand keeps the controller's last command), counts each by
// reason, and a run of them puts the hand into its fallback with a reason naming the
// refusal.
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
#include "dexphase/control/command_guard.hpp"
#include "dexphase/control/scene_loader.hpp"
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
    hand->offer_hello(mine);
    EXPECT_TRUE(hand->wait_peer_hello(20s).has_value());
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
  bool controller_writes(std::uint64_t n) {
    for (std::uint64_t s = 1; s <= n; ++s)
      if (!hand->write(legit(s)) || !echoed(s)) return false;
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
    m.dof = static_cast<std::uint16_t>(layout.dof);
    for (int i = 0; i < layout.dof; ++i) {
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

TEST(DdsCommandAttack, RogueCommandsAreRefusedCountedAndNeverApplied) {
  Rig rig(57, 0);
  ASSERT_TRUE(rig.activated);
  // the controller's commands 1..5
  ASSERT_TRUE(rig.controller_writes(5)) << "the plant applied the controller's commands";

  RogueWriter rogue(rig.dds.domain, rig.dds.prefix);
  std::uint64_t seq = 100;
  for (int round = 0; round < 3; ++round) {
    control::HandCommand c = rig.legit(++seq);
    c.tau_ff.setConstant(kNaN);  // NaN torques
    ASSERT_TRUE(rig.rogue_write(rogue, rig.sample(c, rig.session)));
    c = rig.legit(++seq);
    c.kp[0] = kInf;  // an infinite gain
    ASSERT_TRUE(rig.rogue_write(rogue, rig.sample(c, rig.session)));
    c = rig.legit(++seq);
    c.tau_ff.setConstant(1e6);  // huge torques
    ASSERT_TRUE(rig.rogue_write(rogue, rig.sample(c, rig.session)));
    c = rig.legit(1);  // an old sequence: the hand would go back to the first command
    c.kp.setZero();
    c.tau_ff.setZero();
    ASSERT_TRUE(rig.rogue_write(rogue, rig.sample(c, rig.session)));
    c = rig.legit(++seq);  // another session
    c.q_des.setConstant(-1.49);
    ASSERT_TRUE(rig.rogue_write(rogue, rig.sample(c, rig.session + 1)));
    dexphase_msg_HandCommand wrong = rig.sample(rig.legit(++seq), rig.session);
    wrong.dof = static_cast<std::uint16_t>(rig.layout.dof - 1);  // the wrong joint count
    ASSERT_TRUE(rig.rogue_write(rogue, wrong));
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
  EXPECT_EQ(r.commands.refused(CommandRefusal::kNonFinite), 6u);
  EXPECT_EQ(r.commands.refused(CommandRefusal::kOutOfRange), 3u);
  EXPECT_EQ(r.commands.refused(CommandRefusal::kStaleSequence), 3u);
  EXPECT_EQ(r.commands.refused(CommandRefusal::kWrongSession), 3u);
  EXPECT_EQ(r.commands.refused(CommandRefusal::kSizeMismatch), 3u);
  std::printf("observed: %llu applied, %s\n", static_cast<unsigned long long>(r.commands.applied()),
              r.commands.counts_text().c_str());
}

TEST(DdsCommandAttack, AFloodOfNaNCommandsHoldsTheHandAndEndsTheSessionNamingTheRefusal) {
  Rig rig(58, 8);
  ASSERT_TRUE(rig.activated);
  ASSERT_TRUE(rig.controller_writes(3));
  RogueWriter rogue(rig.dds.domain, rig.dds.prefix);
  std::uint64_t seq = 1000;
  for (int k = 0; k < 8; ++k) {
    control::HandCommand c = rig.legit(++seq);
    c.tau_ff[0] = kNaN;
    ASSERT_TRUE(rig.rogue_write(rogue, rig.sample(c, rig.session)));
  }
  rig.plant.join();
  const hil::PlantResult& r = rig.result;
  EXPECT_EQ(r.end, hil::PlantEnd::kRefused);
  EXPECT_EQ(r.reason, "8 consecutive commands refused: non_finite (joint " + rig.scene.hand->dof_names()[0] +
                          " tau_ff nan); held position");
  EXPECT_EQ(r.commands.applied(), 3u);
  EXPECT_EQ(r.commands.refused(CommandRefusal::kNonFinite), 8u);
  // the controller's commands, then the plant's hold (sequence 0)
  EXPECT_EQ(rig.applied, (std::vector<std::uint64_t>{1, 2, 3, 0}));
  EXPECT_EQ(rig.non_finite_applied, 0);
  EXPECT_LE(rig.max_tau, rig.legit(1).tau_ff.cwiseAbs().maxCoeff());
  EXPECT_TRUE(rig.world->frame().q.allFinite());
  std::printf("observed: %llu applied, %s; %s\n", static_cast<unsigned long long>(r.commands.applied()),
              r.commands.counts_text().c_str(), r.reason.c_str());
}

}  // namespace
}  // namespace dexphase
