// The DDS codecs on their own: control structs <-> IDL samples, round trips, bounds,
// layout mismatches refused, and no allocation on the streaming types.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "dexphase/bridge/dds/codec.hpp"
#include "dexphase/control/action_phase.hpp"
#include "dexphase/control/executive.hpp"
#include "dexphase/control/scene_loader.hpp"
#include "support/alloc_counter.hpp"

namespace dexphase::bridge::dds {
namespace {

control::SensorLayout layout(int dof, int fingers, int skin) {
  control::SensorLayout l;
  l.dof = dof;
  l.fingers = fingers;
  l.skin_samples_per_tick = skin;
  return l;
}

control::SensorFrame frame(const control::SensorLayout& l, double seed) {
  control::SensorFrame f;
  f.resize(l);
  f.stamp = std::chrono::nanoseconds(123456789);
  f.sequence = 42;
  for (int i = 0; i < l.dof; ++i) {
    f.q[i] = seed + 0.1 * i;
    f.qd[i] = -seed - 0.2 * i;
    f.tau[i] = 1e-3 * i - seed;
  }
  for (int k = 0; k < l.fingers; ++k) {
    for (int a = 0; a < 3; ++a) f.tip_force(a, k) = seed * (k + 1) + a;
    for (int j = 0; j < l.skin_samples_per_tick; ++j) f.skin_accel(k, j) = 10.0 * k + j + seed;
    f.stress_rate[k] = -7.5 * k;
  }
  return f;
}

TEST(DdsCodec, StateRoundTripIsExact) {
  const auto l = layout(4, 2, 4);
  control::SensorFrame in = frame(l, 0.3);
  in.q[1] = std::numeric_limits<double>::infinity();
  in.tau[2] = std::nan("");
  dexphase_msg_HandState m{};
  StateMeta meta{17, 99, control::HandState::kStopping};
  ASSERT_TRUE(encode_state(in, meta, m));
  EXPECT_EQ(m.dof, 4);
  EXPECT_EQ(m.fingers, 2);
  EXPECT_EQ(m.skin_per_tick, 4);
  control::SensorFrame out;
  out.resize(l);
  StateMeta back;
  ASSERT_TRUE(decode_state(m, out, back));
  EXPECT_EQ(out.stamp, in.stamp);
  EXPECT_EQ(out.sequence, 42u);
  EXPECT_EQ(back.command_sequence, 17u);
  EXPECT_EQ(back.session_id, 99u);
  EXPECT_EQ(back.state, control::HandState::kStopping);
  EXPECT_EQ(out.q[0], in.q[0]);
  EXPECT_TRUE(std::isinf(out.q[1]));
  EXPECT_TRUE(std::isnan(out.tau[2]));
  EXPECT_EQ(out.qd, in.qd);
  EXPECT_EQ(out.tip_force, in.tip_force);
  EXPECT_EQ(out.skin_accel, in.skin_accel);
  EXPECT_EQ(out.stress_rate, in.stress_rate);
}

TEST(DdsCodec, StateOfAnotherLayoutIsRefused) {
  const control::SensorFrame in = frame(layout(4, 2, 4), 1.0);
  dexphase_msg_HandState m{};
  ASSERT_TRUE(encode_state(in, StateMeta{}, m));
  for (const auto& other : {layout(3, 2, 4), layout(4, 3, 4), layout(4, 2, 2)}) {
    control::SensorFrame out;
    out.resize(other);
    StateMeta meta;
    EXPECT_FALSE(decode_state(m, out, meta));
  }
  // beyond the IDL's bounds
  control::SensorFrame big = frame(layout(dexphase_msg_MAX_DOF + 1, 2, 1), 0.0);
  EXPECT_FALSE(encode_state(big, StateMeta{}, m));
  control::SensorFrame skin = frame(layout(4, 8, 9), 0.0);  // 72 skin samples > 64
  EXPECT_FALSE(encode_state(skin, StateMeta{}, m));
  // a corrupt sample claiming more than the bounds
  m.dof = dexphase_msg_MAX_DOF + 5;
  control::SensorFrame out;
  out.resize(layout(4, 2, 4));
  StateMeta meta;
  EXPECT_FALSE(decode_state(m, out, meta));
}

TEST(DdsCodec, CommandRoundTripIsExact) {
  control::HandCommand in;
  in.resize(5);
  in.stamp = std::chrono::nanoseconds(5000000);
  in.sequence = 1234;
  for (int i = 0; i < 5; ++i) {
    in.tau_ff[i] = 0.01 * i;
    in.q_des[i] = -0.5 + i;
    in.qd_des[i] = 0.25 * i;
    in.kp[i] = 2.0 + i;
    in.kd[i] = 0.05 * (i + 1);
  }
  dexphase_msg_HandCommand m{};
  ASSERT_TRUE(encode_command(in, 77, m));
  control::HandCommand out;
  out.resize(5);
  std::uint64_t session = 0;
  ASSERT_TRUE(decode_command(m, out, session));
  EXPECT_EQ(session, 77u);
  EXPECT_EQ(out.stamp, in.stamp);
  EXPECT_EQ(out.sequence, in.sequence);
  EXPECT_EQ(out.tau_ff, in.tau_ff);
  EXPECT_EQ(out.q_des, in.q_des);
  EXPECT_EQ(out.qd_des, in.qd_des);
  EXPECT_EQ(out.kp, in.kp);
  EXPECT_EQ(out.kd, in.kd);
  control::HandCommand wrong;
  wrong.resize(4);
  EXPECT_FALSE(decode_command(m, wrong, session));
}

TEST(DdsCodec, HelloAndSessionRoundTrip) {
  hil::Hello h;
  h.role = hil::Role::kPlant;
  h.name = "plant grasp_cube (pid 7)";
  h.protocol_version = 3;
  h.hand_name = "two_finger";
  h.hand_model_hash = "0123456789abcdef";
  h.joint_names = {"left_j1", "left_j2", "right_j1", "right_j2"};
  h.control_rate_hz = 1000.0;
  h.layout = layout(4, 2, 4);
  h.session_id = 0xfeedbeefcafeULL;
  dexphase_msg_Hello m{};
  ASSERT_TRUE(encode_hello(h, m));
  const hil::Hello b = decode_hello(m);
  EXPECT_EQ(b.role, h.role);
  EXPECT_EQ(b.name, h.name);
  EXPECT_EQ(b.protocol_version, 3u);
  EXPECT_EQ(b.hand_name, h.hand_name);
  EXPECT_EQ(b.hand_model_hash, h.hand_model_hash);
  EXPECT_EQ(b.joint_names, h.joint_names);
  EXPECT_EQ(b.control_rate_hz, 1000.0);
  EXPECT_EQ(b.layout.dof, 4);
  EXPECT_EQ(b.layout.fingers, 2);
  EXPECT_EQ(b.layout.skin_samples_per_tick, 4);
  EXPECT_EQ(b.session_id, h.session_id);
  EXPECT_TRUE(hil::handshake_mismatch(h, b).empty());

  hil::Hello too_long = h;
  too_long.joint_names[1] = std::string(80, 'j');
  EXPECT_FALSE(encode_hello(too_long, m));

  hil::SessionMessage s{hil::SessionMessage::Kind::kRefuse, hil::Role::kPlant, 5, "hand model hash differs: ..."};
  dexphase_msg_Session sm{};
  encode_session(s, sm);
  const hil::SessionMessage t = decode_session(sm);
  EXPECT_EQ(t.kind, s.kind);
  EXPECT_EQ(t.from, s.from);
  EXPECT_EQ(t.session_id, 5u);
  EXPECT_EQ(t.reason, s.reason);
  s.reason = std::string(5000, 'x');  // truncated to the bound, still a valid string
  encode_session(s, sm);
  EXPECT_EQ(decode_session(sm).reason.size(), 1023u);
}

// Event records keep their names (resolved through the task), the violated constraint, its
// kind and the safe phase's reason; a kind this build does not know is flagged.
TEST(DdsCodec, EventRoundTripCarriesNamesConstraintAndReason) {
  const control::LoadedScene scene = control::load_scene_file(DEXPHASE_SCENES_DIR "/suites/constraints.yaml");
  ASSERT_TRUE(scene.ok());
  control::SensorLayout l = layout(scene.hand->dof(), static_cast<int>(scene.hand->fingers().size()), 4);
  control::Executive exec(scene.spec.task, *scene.hand, l, control::Registry::builtin(), control::ExecutiveOptions{});
  const control::Task& task = exec.task();
  int move = -1, retreat = -1;
  for (std::size_t i = 0; i < task.phases().size(); ++i) {
    if (task.phases()[i]->name() == "Move") move = static_cast<int>(i);
    if (task.phases()[i]->name() == "Retreat") retreat = static_cast<int>(i);
  }
  ASSERT_GE(move, 0);
  ASSERT_GE(retreat, 0);
  const auto* a = dynamic_cast<const control::ActionPhase*>(task.phases()[static_cast<std::size_t>(move)].get());
  ASSERT_NE(a, nullptr);
  ASSERT_GE(a->constraints().size(), 1u);

  control::Record v;
  v.kind = control::RecordKind::kViolation;
  v.t = std::chrono::milliseconds(1234);
  v.phase = move;
  v.constraint = 0;
  v.value = 1.52;
  v.limit = 1.5;
  v.hard = true;
  dexphase_msg_Event m{};
  encode_event(v, &task, 77, m, "not a safe phase: ignored");
  EventSample e = decode_event(m);
  EXPECT_TRUE(e.kind_known);
  EXPECT_EQ(e.kind, control::RecordKind::kViolation);
  EXPECT_EQ(e.session_id, 77u);
  EXPECT_EQ(e.t, std::chrono::milliseconds(1234));
  EXPECT_EQ(e.phase, "Move");
  EXPECT_EQ(e.constraint, a->constraints()[0].name());
  EXPECT_TRUE(e.hard);
  EXPECT_DOUBLE_EQ(e.value, 1.52);
  EXPECT_DOUBLE_EQ(e.limit, 1.5);
  EXPECT_EQ(e.reason, "");

  control::Record c;
  c.kind = control::RecordKind::kCommit;
  c.phase = move;
  c.phase_to = retreat;
  c.event = 0;
  c.confidence = 0.9;
  encode_event(c, &task, 77, m);
  e = decode_event(m);
  EXPECT_EQ(e.phase, "Move");
  EXPECT_EQ(e.to, "Retreat");
  EXPECT_EQ(e.event, task.event_name(0));
  EXPECT_DOUBLE_EQ(e.confidence, 0.9);
  EXPECT_EQ(e.constraint, "");

  control::Record safe;
  safe.kind = control::RecordKind::kSafePhase;
  safe.phase = retreat;
  encode_event(safe, &task, 77, m, "state stale for 0.05 s");
  EXPECT_EQ(decode_event(m).reason, "state stale for 0.05 s");
  const std::string long_reason(600, 'r');  // truncated to the bound
  encode_event(safe, &task, 77, m, long_reason.c_str());
  EXPECT_EQ(decode_event(m).reason, std::string(255, 'r'));

  m.kind = 200;
  EXPECT_FALSE(decode_event(m).kind_known);
}

TEST(DdsCodec, StreamingCodecsDoNotAllocate) {
  ASSERT_TRUE(testing::AllocCounter::available()) << "allocation counter unavailable (sanitizer build)";
  const auto l = layout(4, 2, 4);
  const control::SensorFrame in = frame(l, 0.5);
  control::SensorFrame out;
  out.resize(l);
  control::HandCommand cmd, cmd_out;
  cmd.resize(4);
  cmd_out.resize(4);
  dexphase_msg_HandState sm{};
  dexphase_msg_HandCommand cm{};
  dexphase_msg_Event em{};
  control::Record r;
  StateMeta meta;
  std::uint64_t session = 0;
  testing::CountAllocations count;
  for (int i = 0; i < 100; ++i) {
    encode_state(in, StateMeta{1, 2, control::HandState::kActive}, sm);
    decode_state(sm, out, meta);
    encode_command(cmd, 3, cm);
    decode_command(cm, cmd_out, session);
    encode_event(r, nullptr, 3, em);
  }
  EXPECT_EQ(count.count(), 0u);
}

}  // namespace
}  // namespace dexphase::bridge::dds
