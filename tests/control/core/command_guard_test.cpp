// The plant side's command check (control::CommandGuard), the simulated hand's refusal of
// the same values, the plant session's consecutive-refusal stop, and the controller side's
// fault on a non-finite sensor frame.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "dexphase/control/core/command_guard.hpp"
#include "dexphase/control/core/executive.hpp"
#include "dexphase/control/model/hand_model.hpp"
#include "dexphase/control/spec/scene_loader.hpp"
#include "dexphase/hil/controller_session.hpp"
#include "dexphase/hil/plant_session.hpp"
#include "dexphase/sim/sim_hand.hpp"
#include "dexphase/sim/world.hpp"
#include "support/alloc_counter.hpp"

namespace dexphase {
namespace {

using control::CommandGuard;
using control::CommandLimits;
using control::CommandRefusal;
using control::HandCommand;
using namespace std::chrono_literals;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

control::LoadedScene grasp_cube() {
  control::LoadedScene s = control::load_scene_file(DEXPHASE_SCENES_DIR "/grasp_cube.yaml");
  EXPECT_TRUE(s.ok());
  return s;
}

// a valid command for `hand`: small torques, setpoints at the middle of the range
HandCommand valid_command(const control::HandModel& hand, std::uint64_t seq) {
  HandCommand c;
  c.resize(hand.dof());
  c.sequence = seq;
  for (int i = 0; i < hand.dof(); ++i) {
    const control::Joint& j = hand.dof_joint(i);
    c.tau_ff[i] = 0.1 * j.effort_limit;
    c.q_des[i] = 0.5 * (j.lower + j.upper);
    c.qd_des[i] = 0.0;
    c.kp[i] = 2.0;
    c.kd[i] = 0.05;
  }
  return c;
}

TEST(SequenceNewer, SerialNumberArithmeticWrapsOnNarrowFields) {
  EXPECT_TRUE(control::sequence_newer(2, 1));
  EXPECT_FALSE(control::sequence_newer(1, 1));
  EXPECT_FALSE(control::sequence_newer(1, 2));
  // 8 bits, as CAN carries: 0 follows 255, 127 ahead is newer, 128 ahead is not
  EXPECT_TRUE(control::sequence_newer(0, 255, 8));
  EXPECT_TRUE(control::sequence_newer(5, 250, 8));
  EXPECT_FALSE(control::sequence_newer(250, 5, 8));
  EXPECT_TRUE(control::sequence_newer(127, 0, 8));
  EXPECT_FALSE(control::sequence_newer(128, 0, 8));
  EXPECT_FALSE(control::sequence_newer(0, 0, 8));
  // only the low bits count
  EXPECT_TRUE(control::sequence_newer(0x101, 0xff, 8));
  // 64 bits: wrap at the top of the range
  EXPECT_TRUE(control::sequence_newer(0, ~std::uint64_t{0}));
}

TEST(CommandLimits, FromTheUrdfOfTheScenesHand) {
  const control::LoadedScene s = grasp_cube();
  const control::HandModel& hand = *s.hand;
  const CommandLimits l = CommandLimits::of(hand);
  ASSERT_EQ(l.dof(), hand.dof());
  for (int i = 0; i < hand.dof(); ++i) {
    const control::Joint& j = hand.dof_joint(i);
    ASSERT_GT(j.effort_limit, 0.0) << j.name;
    EXPECT_EQ(l.effort[i], j.effort_limit) << j.name;
    EXPECT_EQ(l.lower[i], j.lower) << j.name;
    EXPECT_EQ(l.upper[i], j.upper) << j.name;
    if (j.velocity_limit > 0) {
      EXPECT_EQ(l.velocity[i], j.velocity_limit) << j.name;
    }
  }
}

TEST(CommandGuard, EachReasonIsRefusedCountedAndNamed) {
  const control::LoadedScene s = grasp_cube();
  const control::HandModel& hand = *s.hand;
  const std::vector<std::string> names = hand.dof_names();
  CommandGuard g(CommandLimits::of(hand));
  g.start_session(42);
  HandCommand c = valid_command(hand, 1);
  ASSERT_TRUE(g.admit(c, 42).ok()) << control::describe(g.admit(c, 42), names);
  EXPECT_EQ(g.applied(), 1u);

  // wrong session
  c.sequence = 2;
  auto v = g.admit(c, 43);
  EXPECT_EQ(v.reason, CommandRefusal::kWrongSession);
  EXPECT_EQ(control::describe(v, names), "wrong_session (session 43, current 42)");
  // stale: the same and an older sequence
  c.sequence = 1;
  EXPECT_EQ(g.admit(c, 42).reason, CommandRefusal::kStaleSequence);
  c.sequence = 0;
  v = g.admit(c, 42);
  EXPECT_EQ(v.reason, CommandRefusal::kStaleSequence);
  EXPECT_EQ(control::describe(v, names), "stale_sequence (sequence 0, last applied 1)");
  // size: the transport carried another joint count
  c.sequence = 2;
  EXPECT_EQ(g.admit(c, 42, hand.dof() + 1).reason, CommandRefusal::kSizeMismatch);
  HandCommand small;
  small.resize(hand.dof() - 1);
  small.sequence = 2;
  EXPECT_EQ(g.admit(small, 42).reason, CommandRefusal::kSizeMismatch);
  // non-finite, in every field
  for (int field = 0; field < 5; ++field) {
    HandCommand bad = valid_command(hand, 2);
    Eigen::VectorXd* f[] = {&bad.tau_ff, &bad.q_des, &bad.qd_des, &bad.kp, &bad.kd};
    (*f[field])[1] = field % 2 ? kInf : kNaN;
    EXPECT_EQ(g.admit(bad, 42).reason, CommandRefusal::kNonFinite) << field;
  }
  HandCommand nan_tau = valid_command(hand, 2);
  nan_tau.tau_ff[0] = kNaN;
  v = g.admit(nan_tau, 42);
  EXPECT_EQ(control::describe(v, names), "non_finite (joint " + names[0] + " tau_ff nan)");
  // out of range: effort, position, velocity, gains
  HandCommand huge = valid_command(hand, 2);
  huge.tau_ff[0] = 1e6;
  v = g.admit(huge, 42);
  EXPECT_EQ(v.reason, CommandRefusal::kOutOfRange);
  EXPECT_EQ(v.dof, 0);
  EXPECT_EQ(v.limit, hand.dof_joint(0).effort_limit);
  HandCommand past = valid_command(hand, 2);
  past.q_des[1] = hand.dof_joint(1).upper + 0.1;
  v = g.admit(past, 42);
  EXPECT_EQ(v.reason, CommandRefusal::kOutOfRange);
  EXPECT_STREQ(v.field, "q_des");
  past.kp[1] = 0.0;  // no gain acts on it: only finiteness matters
  EXPECT_TRUE(g.admit(past, 42).ok());
  HandCommand fast = valid_command(hand, 3);
  fast.qd_des[0] = 1e3;
  EXPECT_EQ(g.admit(fast, 42).reason, CommandRefusal::kOutOfRange);
  HandCommand neg = valid_command(hand, 3);
  neg.kp[0] = -1.0;
  EXPECT_EQ(g.admit(neg, 42).reason, CommandRefusal::kOutOfRange);
  HandCommand stiff = valid_command(hand, 3);
  stiff.kd[0] = 2 * CommandLimits::kDefaultKdMax;
  EXPECT_EQ(g.admit(stiff, 42).reason, CommandRefusal::kOutOfRange);

  EXPECT_EQ(g.applied(), 2u);
  EXPECT_EQ(g.refused(CommandRefusal::kWrongSession), 1u);
  EXPECT_EQ(g.refused(CommandRefusal::kStaleSequence), 2u);
  EXPECT_EQ(g.refused(CommandRefusal::kSizeMismatch), 2u);
  EXPECT_EQ(g.refused(CommandRefusal::kNonFinite), 6u);
  EXPECT_EQ(g.refused(CommandRefusal::kOutOfRange), 5u);
  EXPECT_EQ(g.refused(), 16u);
  EXPECT_EQ(g.consecutive(), 3u);  // since the last applied (sequence 2)
  EXPECT_EQ(g.counts_text(),
            "16 refused (wrong_session 1, stale_sequence 2, size_mismatch 2, non_finite 6, out_of_range 5)");
  // a new session: the sequence counts afresh, the old session's commands are refused
  g.start_session(7);
  EXPECT_EQ(g.consecutive(), 0u);
  HandCommand again = valid_command(hand, 1);
  EXPECT_EQ(g.admit(again, 42).reason, CommandRefusal::kWrongSession);
  EXPECT_TRUE(g.admit(again, 7).ok());
  // no session: nothing passes
  g.start_session(0);
  again.sequence = 2;
  EXPECT_EQ(g.admit(again, 0).reason, CommandRefusal::kWrongSession);
}

TEST(CommandGuard, EightBitSequencesAcrossTheWrap) {
  CommandGuard g(CommandLimits::unbounded(2), 8);
  g.start_session(1);
  HandCommand c;
  c.resize(2);
  int applied = 0;
  for (std::uint64_t s = 250; s < 250 + 20; ++s) {  // 250 .. 255, 0 .. 13
    c.sequence = s & 0xff;
    applied += g.admit(c, 1).ok();
  }
  EXPECT_EQ(applied, 20);
  c.sequence = 252;  // before the wrap: old
  EXPECT_EQ(g.admit(c, 1).reason, CommandRefusal::kStaleSequence);
}

TEST(CommandGuard, AdmitAllocatesNothing) {
  ASSERT_TRUE(testing::AllocCounter::available()) << "allocation counter unavailable (sanitizer build)";
  CommandGuard g(CommandLimits::unbounded(4));
  g.start_session(1);
  HandCommand c;
  c.resize(4);
  testing::AllocCounter::count = 0;
  testing::AllocCounter::armed = true;
  for (std::uint64_t s = 1; s < 100; ++s) {
    c.sequence = s;
    c.tau_ff[0] = s % 3 == 0 ? kNaN : 0.0;
    g.admit(c, s % 5 == 0 ? 2 : 1);
  }
  testing::AllocCounter::armed = false;
  EXPECT_EQ(testing::AllocCounter::count, 0u);
  EXPECT_GT(g.refused(), 0u);
}

TEST(CommandGuard, SaturatedCommandsAreAcceptedByTheCheck) {
  // the controller's side of the rule: whatever a law asks, the executive sends a command
  // the plant accepts
  const control::LoadedScene scene = grasp_cube();
  ASSERT_TRUE(scene.ok());
  const control::HandModel& hand = *scene.hand;
  const CommandLimits limits = CommandLimits::of(hand);
  HandCommand c = valid_command(hand, 1);
  EXPECT_FALSE(control::saturate_command(c, limits));  // a valid command is left as it is
  const control::Joint& j0 = hand.dof_joint(0);
  c.tau_ff[0] = 10.0 * j0.effort_limit;
  c.q_des[0] = j0.upper + 1.0;
  c.kp[0] = 1e9;
  c.kd[1] = -1.0;
  ASSERT_FALSE(control::check_command_values(c, limits).ok());
  EXPECT_TRUE(control::saturate_command(c, limits));
  EXPECT_TRUE(control::check_command_values(c, limits).ok());
  EXPECT_DOUBLE_EQ(c.tau_ff[0], j0.effort_limit);
  EXPECT_DOUBLE_EQ(c.q_des[0], j0.upper);
  EXPECT_DOUBLE_EQ(c.kp[0], CommandLimits::kDefaultKpMax);
  EXPECT_DOUBLE_EQ(c.kd[1], 0.0);
}

TEST(SimHand, RefusesNonFiniteAndOutOfRangeCommandsAndKeepsTheLastValid) {
  const control::LoadedScene s = grasp_cube();
  sim::World world(s.spec, *s.hand);
  sim::SimHand hand(world);
  std::string why;
  ASSERT_TRUE(hand.activate(&why));
  const HandCommand good = valid_command(*s.hand, 1);
  ASSERT_TRUE(hand.write(good));
  HandCommand bad = valid_command(*s.hand, 2);
  bad.tau_ff[0] = kNaN;
  EXPECT_FALSE(hand.write(bad));
  bad = valid_command(*s.hand, 3);
  bad.tau_ff[0] = 1e6;
  EXPECT_FALSE(hand.write(bad));
  EXPECT_EQ(hand.refused(CommandRefusal::kNonFinite), 1u);
  EXPECT_EQ(hand.refused(CommandRefusal::kOutOfRange), 1u);
  EXPECT_EQ(hand.command().sequence, 1u);
  EXPECT_EQ(hand.command().tau_ff, good.tau_ff);
  for (int i = 0; i < 50; ++i) world.step(hand.command());
  EXPECT_TRUE(world.frame().q.allFinite());
}

// --- the plant session against a scripted link: refused commands never reach the hand ---

class ScriptedPlantLink : public hil::PlantLink {
 public:
  ScriptedPlantLink(hil::Hello controller, std::vector<HandCommand> commands, std::vector<std::uint64_t> sessions)
      : controller_(std::move(controller)), commands_(std::move(commands)), sessions_(std::move(sessions)) {}
  // the plant's Hello: the controller's answers its nonce
  void offer_hello(const hil::Hello& mine) override { controller_.peer_nonce = mine.nonce; }
  void send(const hil::SessionMessage& m) override {
    if (m.kind == hil::SessionMessage::Kind::kAccept) accepted_ = true;
  }
  std::optional<hil::Hello> poll_peer_hello() override {
    if (hello_sent_) return std::nullopt;
    hello_sent_ = true;
    return controller_;
  }
  std::optional<hil::SessionMessage> poll_message() override {
    if (!hello_sent_ || activation_sent_) return std::nullopt;
    activation_sent_ = true;
    return hil::SessionMessage{hil::SessionMessage::Kind::kActivate, hil::Role::kController, controller_.session_id, ""};
  }
  bool take_command(HandCommand& out) override {
    if (!accepted_ || next_ >= commands_.size()) return false;
    const HandCommand& c = commands_[next_];
    out.sequence = c.sequence;
    out.tau_ff = c.tau_ff;
    out.q_des = c.q_des;
    out.qd_des = c.qd_des;
    out.kp = c.kp;
    out.kd = c.kd;
    origin_.session_id = sessions_[next_];
    ++next_;
    return true;
  }
  CommandOrigin command_origin() const override { return origin_; }
  void publish_state(const control::SensorFrame&, std::uint64_t echoed, control::HandState state) override {
    echoes_.push_back(echoed);
    last_state_ = state;
  }
  bool peer_alive() const override { return true; }
  std::size_t taken() const { return next_; }

 private:
  hil::Hello controller_;
  std::vector<HandCommand> commands_;
  std::vector<std::uint64_t> sessions_;
  std::size_t next_ = 0;
  bool hello_sent_ = false, activation_sent_ = false, accepted_ = false;
  CommandOrigin origin_;
  std::vector<std::uint64_t> echoes_;
  control::HandState last_state_ = control::HandState::kInactive;
};

// records what the plant applied
class RecordingHand : public control::HandBackend {
 public:
  explicit RecordingHand(control::SensorLayout l) : layout_(l) {}
  control::SensorLayout layout() const override { return layout_; }
  bool activate(std::string*) override {
    state_ = control::HandState::kActive;
    return true;
  }
  void deactivate() override { state_ = control::HandState::kInactive; }
  control::HandState state() const override { return state_; }
  bool read(control::SensorFrame& out) override {
    out.sequence = ++frames_;
    return true;
  }
  bool write(const HandCommand& cmd) override {
    written.push_back(cmd);
    return true;
  }
  std::vector<HandCommand> written;

 private:
  control::SensorLayout layout_;
  control::HandState state_ = control::HandState::kInactive;
  std::uint64_t frames_ = 0;
};

// The grasp_cube hand and both sides' Hellos at 1 kHz, for a plant session against a
// scripted link; the controller's session id as a transport would set it (DdsHand, CanHand).
struct SessionRig {
  explicit SessionRig(std::uint64_t session_id) : s(grasp_cube()), hand(*s.hand) {
    layout.dof = hand.dof();
    layout.fingers = static_cast<int>(hand.fingers().size());
    plant = hil::make_hello(hil::Role::kPlant, "plant (test)", hand, layout, 1000.0);
    controller = hil::make_hello(hil::Role::kController, "controller (test)", hand, layout, 1000.0);
    controller.session_id = session_id;
  }
  const control::LoadedScene s;
  const control::HandModel& hand;
  control::SensorLayout layout;
  hil::Hello plant, controller;
};

// A transport that repeats the activation until it is answered (CAN: the SESSION frame is
// sent again every few milliseconds) can deliver it again and again before the plant has
// the controller's Hello (HELLO is several frames). The repeats wait with the first for the
// Hello; the session is accepted once it came, never refused.
class RepeatedActivationLink : public hil::PlantLink {
 public:
  explicit RepeatedActivationLink(hil::Hello controller) : controller_(std::move(controller)) {}
  void offer_hello(const hil::Hello& mine) override { controller_.peer_nonce = mine.nonce; }
  void send(const hil::SessionMessage& m) override { sent.push_back(m); }
  std::optional<hil::Hello> poll_peer_hello() override {
    if (++hello_polls_ != 6) return std::nullopt;  // the Hello completes on the 6th cycle
    return controller_;
  }
  std::optional<hil::SessionMessage> poll_message() override {
    if (++message_polls_ > 4) return std::nullopt;  // the activation on the first 4 cycles
    return hil::SessionMessage{hil::SessionMessage::Kind::kActivate, hil::Role::kController, controller_.session_id, ""};
  }
  bool take_command(HandCommand&) override { return false; }
  CommandOrigin command_origin() const override { return {}; }
  void publish_state(const control::SensorFrame&, std::uint64_t, control::HandState) override {}
  bool peer_alive() const override { return true; }
  std::vector<hil::SessionMessage> sent;

 private:
  hil::Hello controller_;
  int hello_polls_ = 0, message_polls_ = 0;
};

TEST(PlantSession, RepeatedActivationsWaitForTheirHelloAndAreAcceptedOnce) {
  SessionRig rig(0x5e56);
  RepeatedActivationLink link(rig.controller);
  RecordingHand rec(rig.layout);
  hil::PlantOptions o;
  o.rate_hz = 1000.0;
  o.command_timeout = 10s;
  o.max_duration_s = 0.1;
  hil::PlantSession plant_session(link, rec, rig.plant, o, nullptr);
  const hil::PlantResult r = plant_session.run(nullptr);
  int accepts = 0, refusals = 0;
  std::string refused;
  for (const hil::SessionMessage& m : link.sent) {
    if (m.kind == hil::SessionMessage::Kind::kAccept && m.session_id == 0x5e56) ++accepts;
    if (m.kind == hil::SessionMessage::Kind::kRefuse) ++refusals, refused = m.reason;
  }
  EXPECT_EQ(refusals, 0) << refused;
  EXPECT_EQ(accepts, 1);
  EXPECT_EQ(r.sessions, 1u);
}

TEST(PlantSession, ConsecutiveRefusalsHoldTheHandAndEndTheSessionNamingTheRefusal) {
  const SessionRig rig(0x5e55);
  const control::HandModel& hand = rig.hand;
  const control::SensorLayout& layout = rig.layout;
  const hil::Hello& plant = rig.plant;
  const hil::Hello& controller = rig.controller;
  const std::uint64_t session = controller.session_id;
  std::vector<HandCommand> cmds;
  std::vector<std::uint64_t> sessions;
  // 3 valid, then one of each refusal, one valid, then NaN torques until the stop
  for (std::uint64_t q = 1; q <= 3; ++q) {
    cmds.push_back(valid_command(hand, q));
    sessions.push_back(session);
  }
  HandCommand c = valid_command(hand, 4);
  cmds.push_back(c), sessions.push_back(session + 1);  // wrong session
  c = valid_command(hand, 2);
  cmds.push_back(c), sessions.push_back(session);  // stale
  c = valid_command(hand, 4);
  c.tau_ff[1] = 1e9;
  cmds.push_back(c), sessions.push_back(session);  // huge
  cmds.push_back(valid_command(hand, 5)), sessions.push_back(session);
  for (std::uint64_t q = 6; q < 40; ++q) {
    c = valid_command(hand, q);
    c.tau_ff[0] = kNaN;
    cmds.push_back(c), sessions.push_back(session);
  }
  ScriptedPlantLink link(controller, cmds, sessions);
  RecordingHand rec(layout);
  hil::PlantOptions o;
  o.rate_hz = 1000.0;
  o.once = true;
  o.command_timeout = 10s;  // the refusals, not the watchdog, must end it
  o.fallback_hold_s = 0.01;
  o.max_duration_s = 5;
  o.command_limits = CommandLimits::of(hand);
  o.joint_names = hand.dof_names();
  o.max_refused = 10;
  const std::string path = ::testing::TempDir() + "/refused_session.jsonl";
  hil::SessionLog log;
  log.open(path);
  hil::PlantSession plant_session(link, rec, plant, o, &log);
  const hil::PlantResult r = plant_session.run(nullptr);
  log.close(r.reason);

  EXPECT_EQ(r.end, hil::PlantEnd::kRefused) << r.reason << "; sessions " << r.sessions << ", refused " << r.last_refusal;
  EXPECT_EQ(r.reason, "10 consecutive commands refused: non_finite (joint " + hand.dof_names()[0] +
                          " tau_ff nan); held position");
  EXPECT_EQ(r.commands.applied(), 4u);
  EXPECT_EQ(r.commands.refused(CommandRefusal::kWrongSession), 1u);
  EXPECT_EQ(r.commands.refused(CommandRefusal::kStaleSequence), 1u);
  EXPECT_EQ(r.commands.refused(CommandRefusal::kOutOfRange), 1u);
  EXPECT_EQ(r.commands.refused(CommandRefusal::kNonFinite), 10u);
  EXPECT_EQ(link.taken(), 3u + 3u + 1u + 10u) << "no command taken after the stop";
  // the hand got the valid commands and then the hold only: all finite, within the efforts
  std::vector<std::uint64_t> applied_seqs;
  for (const HandCommand& w : rec.written) {
    EXPECT_TRUE(w.tau_ff.allFinite() && w.kp.allFinite() && w.q_des.allFinite());
    EXPECT_LT(std::abs(w.tau_ff[1]), hand.dof_joint(1).effort_limit);
    if (w.sequence != 0) applied_seqs.push_back(w.sequence);
  }
  ASSERT_GE(applied_seqs.size(), 4u);
  EXPECT_EQ(std::vector<std::uint64_t>(applied_seqs.begin(), applied_seqs.begin() + 4),
            (std::vector<std::uint64_t>{1, 2, 3, 5}));
  // the log: one line for the first of each reason, the counts
  std::ifstream in(path);
  int first_lines = 0;
  bool counts = false, watchdog = false;
  std::string last;
  for (std::string l; std::getline(in, l);) {
    if (l.find("\"kind\":\"command_refused\"") != std::string::npos) ++first_lines;
    if (l.find("\"reason\":\"wrong_session\"") != std::string::npos) {
      EXPECT_NE(l.find("\"value\":" + std::to_string(0x5e55 + 1)), std::string::npos) << l;
    }
    if (l.find("\"reason\":\"non_finite\"") != std::string::npos) {
      EXPECT_NE(l.find("\"value\":\"nan\""), std::string::npos) << l;
    }
    if (l.find("\"kind\":\"commands_refused\"") != std::string::npos && l.find("\"non_finite\":10") != std::string::npos)
      counts = true;
    if (l.find("\"kind\":\"watchdog\"") != std::string::npos && l.find("consecutive commands refused") != std::string::npos)
      watchdog = true;
    last = l;
  }
  EXPECT_EQ(first_lines, 4) << "wrong_session, stale_sequence, out_of_range, non_finite: once each, in " << path;
  EXPECT_TRUE(counts) << "a commands_refused line with the totals in " << path;
  EXPECT_TRUE(watchdog) << "the fallback line names the refusal in " << path;
}

// --- the controller side: a non-finite frame is a hand fault and never reaches the executive ---

class NanFrameLink : public hil::ControllerLink {
 public:
  NanFrameLink(hil::Hello peer, int nan_at, const Eigen::VectorXd& q0) : peer_(std::move(peer)), nan_at_(nan_at), q0_(q0) {}
  control::SensorLayout layout() const override { return peer_.layout; }
  bool activate(std::string*) override { return active_ = true; }
  void deactivate() override { active_ = false; }
  control::HandState state() const override { return active_ ? control::HandState::kActive : control::HandState::kInactive; }
  bool read(control::SensorFrame& out) override {
    ++reads_;
    out.sequence = static_cast<std::uint64_t>(reads_);
    out.q = q0_;
    if (reads_ >= nan_at_) out.q[1] = kNaN;
    return true;
  }
  bool write(const HandCommand& cmd) override {
    if (!(cmd.tau_ff.allFinite() && cmd.q_des.allFinite() && cmd.kp.allFinite() && cmd.kd.allFinite())) ++non_finite_commands;
    ++commands;
    return active_;
  }
  void offer_hello(const hil::Hello&) override {}
  // one hand side: its Hello once
  std::optional<hil::Hello> wait_peer_hello(std::chrono::nanoseconds) override {
    if (hello_given_) return std::nullopt;
    hello_given_ = true;
    return peer_;
  }
  bool hello_given_ = false;
  void refuse(const std::string&) override {}
  bool peer_alive() const override { return true; }
  std::uint64_t echoed_command_sequence() const override { return 0; }
  int commands = 0, non_finite_commands = 0;

 private:
  hil::Hello peer_;
  int nan_at_;
  Eigen::VectorXd q0_;
  int reads_ = 0;
  bool active_ = false;
};

TEST(ControllerSession, ANonFiniteFrameIsAHandFaultNamingTheField) {
  const control::LoadedScene s = grasp_cube();
  control::SensorLayout layout;
  layout.dof = s.hand->dof();
  layout.fingers = static_cast<int>(s.hand->fingers().size());
  layout.skin_samples_per_tick = 4;
  control::Executive exec(s.spec.task, *s.hand, layout, control::Registry::builtin(), control::ExecutiveOptions{});
  const double rate = s.spec.task.control_rate_hz;
  const hil::Hello mine = hil::make_hello(hil::Role::kController, "controller (test)", *s.hand, layout, rate);
  const hil::Hello peer = hil::make_hello(hil::Role::kPlant, "hand (test)", *s.hand, layout, rate);
  Eigen::VectorXd q0 = Eigen::VectorXd::Zero(layout.dof);
  NanFrameLink link(peer, 30, q0);
  hil::ControllerOptions o;
  o.duration_s = 2.0;
  o.state_timeout = 1s;
  o.safe_hold_s = 0.05;
  hil::ControllerSession session(link, exec, mine, o, nullptr);
  const hil::ControllerResult r = session.run(nullptr);
  EXPECT_EQ(r.end, hil::SessionEnd::kHandFault);
  EXPECT_EQ(r.reason, "the hand sent a non-finite value: q[1] (" + s.hand->dof_names()[1] + ") = nan");
  EXPECT_EQ(exec.status(), control::Executive::Status::kSafe);
  EXPECT_NE(exec.outcome_name(), "success");
  EXPECT_GT(link.commands, 30);
  EXPECT_EQ(link.non_finite_commands, 0) << "a NaN reached the executive";
}

}  // namespace
}  // namespace dexphase
