// The DDS codecs on their own: control structs <-> IDL samples, round trips, bounds,
// layout mismatches refused, and no allocation on the streaming types. The streams' own
// wire codec (stream_type.hpp): XCDR1 little-endian bytes at the IDL's offsets, XCDR2 and
// big-endian payloads read, and real Cyclone (domain 70) reading our
// samples through idlc's type and writing samples we read, in XCDR1 and XCDR2 (a peer
// process with idlc's types only).
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <thread>
#include <vector>

#include "dexphase/bridge/dds/codec.hpp"
#include "dexphase/bridge/dds/stream_type.hpp"
#include "dexphase/control/core/action_phase.hpp"
#include "dexphase/control/core/command_guard.hpp"
#include "dexphase/control/model/hand_model.hpp"
#include "dexphase/control/core/executive.hpp"
#include "dexphase/control/spec/scene_loader.hpp"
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
  in.marks = 0x9ull;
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
  EXPECT_EQ(out.marks, in.marks);
  EXPECT_EQ(out.tau_ff, in.tau_ff);
  EXPECT_EQ(out.q_des, in.q_des);
  EXPECT_EQ(out.qd_des, in.qd_des);
  EXPECT_EQ(out.kp, in.kp);
  EXPECT_EQ(out.kd, in.kd);
  control::HandCommand wrong;
  wrong.resize(4);
  EXPECT_FALSE(decode_command(m, wrong, session));
}

// What decode_command delivers is what any writer on the topic sent: the plant's check
// (control::CommandGuard) refuses every attack a decoded sample can carry.
TEST(DdsCodec, DecodedAttacksAreRefusedByThePlantsCheck) {
  const control::HandModel hand =
      control::HandModel::from_urdf_file(std::string(DEXPHASE_SCENES_DIR) + "/hands/two_finger.urdf");
  const int dof = hand.dof();
  control::CommandGuard guard(control::CommandLimits::of(hand));
  guard.start_session(77);
  control::HandCommand c;
  c.resize(dof);
  auto send = [&](const control::HandCommand& cmd, std::uint64_t session_id, int carried_dof = -1) {
    dexphase_msg_HandCommand m{};
    EXPECT_TRUE(encode_command(cmd, session_id, m));
    if (carried_dof >= 0) m.dof = static_cast<std::uint16_t>(carried_dof);
    control::HandCommand out;
    out.resize(dof);
    std::uint64_t session = 0;
    decode_command(m, out, session);  // false for the wrong size: the check refuses that sample
    out.sequence = m.sequence_number;
    return guard.admit(out, m.session_id, m.dof).reason;
  };
  c.sequence = 10;
  EXPECT_EQ(send(c, 77), control::CommandRefusal::kNone);
  c.sequence = 11;
  c.tau_ff[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(send(c, 77), control::CommandRefusal::kNonFinite);
  c.tau_ff[0] = 1e6;
  EXPECT_EQ(send(c, 77), control::CommandRefusal::kOutOfRange);
  c.tau_ff[0] = 0.0;
  c.sequence = 1;
  EXPECT_EQ(send(c, 77), control::CommandRefusal::kStaleSequence);
  c.sequence = 12;
  EXPECT_EQ(send(c, 78), control::CommandRefusal::kWrongSession);
  EXPECT_EQ(send(c, 77, dof + 1), control::CommandRefusal::kSizeMismatch);
  EXPECT_EQ(send(c, 77), control::CommandRefusal::kNone);
  EXPECT_EQ(guard.applied(), 2u);
  EXPECT_EQ(guard.refused(), 5u);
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
  control::PhaseIndex move, retreat;
  for (std::size_t i = 0; i < task.phases().size(); ++i) {
    if (task.phases()[i]->name() == "Move") move = control::PhaseIndex(static_cast<int>(i));
    if (task.phases()[i]->name() == "Retreat") retreat = control::PhaseIndex(static_cast<int>(i));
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
  c.event = control::EventIndex(0);
  c.confidence = 0.9;
  encode_event(c, &task, 77, m);
  e = decode_event(m);
  EXPECT_EQ(e.phase, "Move");
  EXPECT_EQ(e.to, "Retreat");
  EXPECT_EQ(e.event, task.event_name(control::EventIndex(0)));
  EXPECT_DOUBLE_EQ(e.confidence, 0.9);
  EXPECT_EQ(e.constraint, "");
  // into an outcome: as events.jsonl writes it; the task's end carries the outcome's name
  const control::OutcomeIndex success = task.success_outcome();
  ASSERT_EQ(task.outcome_name(success), "success");
  c.phase_to = control::PhaseIndex();
  c.outcome = success;
  encode_event(c, &task, 77, m);
  EXPECT_EQ(decode_event(m).to, "outcome:success");
  control::Record end;
  end.kind = control::RecordKind::kTaskEnd;
  end.phase = move;
  end.outcome = success;
  encode_event(end, &task, 77, m);
  EXPECT_EQ(decode_event(m).to, "success");

  control::Record safe;
  safe.kind = control::RecordKind::kSafePhase;
  safe.phase = retreat;
  encode_event(safe, &task, 77, m, "state stale for 0.05 s");
  EXPECT_EQ(decode_event(m).reason, "state stale for 0.05 s");
  const std::string long_reason(600, 'r');  // truncated to the bound
  encode_event(safe, &task, 77, m, long_reason.c_str());
  EXPECT_EQ(decode_event(m).reason, std::string(255, 'r'));

  // a cancelled alert reaches the monitor as one
  control::Record cancel;
  cancel.kind = control::RecordKind::kAlertCancel;
  cancel.phase = move;
  cancel.event = control::EventIndex(0);
  cancel.confidence = 0.2;
  encode_event(cancel, &task, 77, m);
  e = decode_event(m);
  EXPECT_TRUE(e.kind_known);
  EXPECT_EQ(e.kind, control::RecordKind::kAlertCancel);
  EXPECT_EQ(e.phase, "Move");
  EXPECT_EQ(e.event, task.event_name(control::EventIndex(0)));

  m.kind = static_cast<std::uint8_t>(control::RecordKind::kAlertCancel) + 1;  // from a newer peer
  EXPECT_FALSE(decode_event(m).kind_known);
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

// --- the streams' wire codec

dexphase_msg_HandCommand some_command() {
  dexphase_msg_HandCommand c;
  std::memset(&c, 0xAB, sizeof c);  // padding with garbage: the codec must zero it
  c.stamp_ns = -123456789012345;
  c.sequence_number = 0x0102030405060708ull;
  c.marks = 0x8000000000000005ull;
  c.session_id = 77;
  c.dof = 4;
  for (int i = 0; i < dexphase_msg_MAX_DOF; ++i) {
    c.tau_ff[i] = 0.5 * i - 3;
    c.q_des[i] = -0.25 * i;
    c.qd_des[i] = 1e-3 * i;
    c.kp[i] = 10.0 + i;
    c.kd[i] = 0.1 * i;
  }
  return c;
}

dexphase_msg_HandState some_state() {
  dexphase_msg_HandState m;
  std::memset(&m, 0xCD, sizeof m);
  m.stamp_ns = 987654321;
  m.frame_seq = 11;
  m.command_seq = 10;
  m.session_id = 77;
  m.state = 1;
  m.dof = 4;
  m.fingers = 2;
  m.skin_per_tick = 4;
  for (int i = 0; i < dexphase_msg_MAX_DOF; ++i) {
    m.q[i] = 0.01 * i;
    m.qd[i] = -0.02 * i;
    m.tau[i] = 0.003 * i;
  }
  for (int i = 0; i < dexphase_msg_MAX_TIP_FORCE; ++i) m.tip_force[i] = 0.1 * i - 1;
  for (int i = 0; i < dexphase_msg_MAX_SKIN; ++i) m.skin_accel[i] = 2.0 * i;
  for (int i = 0; i < dexphase_msg_MAX_FINGERS; ++i) m.stress_rate[i] = -1.5 * i;
  return m;
}

bool same_command(const dexphase_msg_HandCommand& a, const dexphase_msg_HandCommand& b) {
  return a.stamp_ns == b.stamp_ns && a.sequence_number == b.sequence_number && a.session_id == b.session_id &&
         a.dof == b.dof && std::memcmp(a.tau_ff, b.tau_ff, sizeof a.tau_ff) == 0 &&
         std::memcmp(a.q_des, b.q_des, sizeof a.q_des) == 0 && std::memcmp(a.qd_des, b.qd_des, sizeof a.qd_des) == 0 &&
         std::memcmp(a.kp, b.kp, sizeof a.kp) == 0 && std::memcmp(a.kd, b.kd, sizeof a.kd) == 0 &&
         a.marks == b.marks;
}

bool same_state(const dexphase_msg_HandState& a, const dexphase_msg_HandState& b) {
  return a.stamp_ns == b.stamp_ns && a.frame_seq == b.frame_seq && a.command_seq == b.command_seq &&
         a.session_id == b.session_id && a.state == b.state && a.dof == b.dof && a.fingers == b.fingers &&
         a.skin_per_tick == b.skin_per_tick && std::memcmp(a.q, b.q, sizeof a.q) == 0 &&
         std::memcmp(a.qd, b.qd, sizeof a.qd) == 0 && std::memcmp(a.tau, b.tau, sizeof a.tau) == 0 &&
         std::memcmp(a.tip_force, b.tip_force, sizeof a.tip_force) == 0 &&
         std::memcmp(a.skin_accel, b.skin_accel, sizeof a.skin_accel) == 0 &&
         std::memcmp(a.stress_rate, b.stress_rate, sizeof a.stress_rate) == 0;
}

// An independent CDR writer, member by member (the reference the codec is checked against).
struct CdrWriter {
  bool big = false;
  std::size_t max_align = 8;  // XCDR1: 8, XCDR2: 4
  std::vector<unsigned char> out;
  explicit CdrWriter(std::uint16_t id, bool big_endian, std::size_t align) : big(big_endian), max_align(align) {
    out = {static_cast<unsigned char>(id >> 8), static_cast<unsigned char>(id & 0xff), 0, 0};
  }
  template <class T>
  void put(T v) {
    const std::size_t a = std::min(sizeof(T), max_align);
    while ((out.size() - 4) % a) out.push_back(0);
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    for (std::size_t i = 0; i < sizeof(T); ++i) out.push_back(big ? b[sizeof(T) - 1 - i] : b[i]);
  }
  template <class T, std::size_t N>
  void put(const T (&v)[N]) {
    for (const T& x : v) put(x);
  }
};

std::vector<unsigned char> reference_command(const dexphase_msg_HandCommand& c, std::uint16_t id, bool big,
                                             std::size_t align) {
  CdrWriter w(id, big, align);
  w.put(c.stamp_ns);
  w.put(c.sequence_number);
  w.put(c.session_id);
  w.put(c.dof);
  w.put(c.tau_ff);
  w.put(c.q_des);
  w.put(c.qd_des);
  w.put(c.kp);
  w.put(c.kd);
  w.put(c.marks);
  return w.out;
}

TEST(StreamCodec, CommandIsXcdr1LittleEndianWithZeroPadding) {
  const dexphase_msg_HandCommand c = some_command();
  std::vector<unsigned char> buf(stream_cdr_size(StreamKind::kCommand), 0xEE);
  ASSERT_EQ(stream_serialize(StreamKind::kCommand, &c, buf.data()), buf.size());
  const std::vector<unsigned char> ref = reference_command(c, 0x0001, false, 8);
  ASSERT_EQ(buf.size(), ref.size());
  EXPECT_TRUE(std::memcmp(buf.data(), ref.data(), ref.size()) == 0) << "bytes differ from member-wise XCDR1";
  dexphase_msg_HandCommand back{};
  ASSERT_TRUE(stream_deserialize(StreamKind::kCommand, buf.data(), buf.size(), &back));
  EXPECT_TRUE(same_command(back, c));
}

TEST(StreamCodec, StateRoundTripIsExact) {
  const dexphase_msg_HandState m = some_state();
  std::vector<unsigned char> buf(stream_cdr_size(StreamKind::kState));
  ASSERT_EQ(stream_serialize(StreamKind::kState, &m, buf.data()), 4 + sizeof m);
  EXPECT_EQ(buf[0], 0x00);
  EXPECT_EQ(buf[1], 0x01);  // CDR_LE
  EXPECT_EQ(buf[4 + 33], 0x00);  // the padding between state (octet) and dof, zeroed
  dexphase_msg_HandState back{};
  ASSERT_TRUE(stream_deserialize(StreamKind::kState, buf.data(), buf.size(), &back));
  EXPECT_TRUE(same_state(back, m));
}

TEST(StreamCodec, ReadsBigEndianAndXcdr2) {
  const dexphase_msg_HandCommand c = some_command();
  struct Case {
    const char* name;
    std::uint16_t id;
    bool big;
    std::size_t align;
  };
  for (const Case& k : {Case{"XCDR1 BE", 0x0000, true, 8}, Case{"XCDR2 LE", 0x0007, false, 4},
                        Case{"XCDR2 BE", 0x0006, true, 4}}) {
    const std::vector<unsigned char> bytes = reference_command(c, k.id, k.big, k.align);
    dexphase_msg_HandCommand back{};
    ASSERT_TRUE(stream_deserialize(StreamKind::kCommand, bytes.data(), bytes.size(), &back)) << k.name;
    EXPECT_TRUE(same_command(back, c)) << k.name;
  }
  // XCDR2 aligns doubles to 4: the command's arrays start 4 bytes earlier than in XCDR1
  EXPECT_EQ(reference_command(c, 0x0007, false, 4).size() + 4, reference_command(c, 0x0001, false, 8).size());
}

TEST(StreamCodec, TruncatedOrUnknownPayloadsAreRefused) {
  const dexphase_msg_HandCommand c = some_command();
  std::vector<unsigned char> be = reference_command(c, 0x0000, true, 8);
  dexphase_msg_HandCommand back{};
  EXPECT_FALSE(stream_deserialize(StreamKind::kCommand, be.data(), be.size() - 8, &back)) << "one double short";
  std::vector<unsigned char> le(stream_cdr_size(StreamKind::kCommand));
  stream_serialize(StreamKind::kCommand, &c, le.data());
  EXPECT_FALSE(stream_deserialize(StreamKind::kCommand, le.data(), le.size() - 1, &back)) << "one byte short";
  le[1] = 0x03;  // PL_CDR_LE: a mutable type's encoding, not this one's
  EXPECT_FALSE(stream_deserialize(StreamKind::kCommand, le.data(), le.size(), &back));
  EXPECT_FALSE(stream_deserialize(StreamKind::kCommand, le.data(), 3, &back));
}

TEST(StreamCodec, SerialisingDoesNotAllocate) {
  ASSERT_TRUE(testing::AllocCounter::available()) << "allocation counter unavailable (sanitizer build)";
  const dexphase_msg_HandState m = some_state();
  const dexphase_msg_HandCommand c = some_command();
  std::vector<unsigned char> sbuf(stream_cdr_size(StreamKind::kState)), cbuf(stream_cdr_size(StreamKind::kCommand));
  dexphase_msg_HandState ms{};
  dexphase_msg_HandCommand mc{};
  testing::CountAllocations count;
  for (int i = 0; i < 100; ++i) {
    stream_serialize(StreamKind::kState, &m, sbuf.data());
    stream_deserialize(StreamKind::kState, sbuf.data(), sbuf.size(), &ms);
    stream_serialize(StreamKind::kCommand, &c, cbuf.data());
    stream_deserialize(StreamKind::kCommand, cbuf.data(), cbuf.size(), &mc);
  }
  EXPECT_EQ(count.count(), 0u);
}

// --- against Cyclone's own (idlc) type, through real Cyclone in this process

// this test's own DDS domain (tests/bridge/dds/CMakeLists.txt lists them all)
constexpr dds_domainid_t kWireDomain = 75;
const char* kWireConfig =
    "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
    "<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
    "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery></Domain></CycloneDDS>";

template <class T>
bool take_one(dds_entity_t reader, T& out, std::chrono::seconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    void* buf[1] = {&out};
    dds_sample_info_t info;
    if (dds_take(reader, buf, &info, 1, 1) > 0 && info.valid_data) return true;
    if (std::chrono::steady_clock::now() >= until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

dds_qos_t* stream_like_qos(dds_data_representation_id_t rep) {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));  // no loss in the test
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_data_representation(q, 1, &rep);
  return q;
}

// The plain side, in a process of its own (this binary started again with
// DEXPHASE_STREAM_WIRE_PEER=1|2, the data representation of its writers: XCDR1 / XCDR2):
// idlc's types only. It reads a command from wire/hand_command and writes it back on
// wire/echo_command, and writes some_state() on wire/hand_state, until killed.
int plain_peer(int xcdr) {
  const dds_entity_t domain = dds_create_domain(kWireDomain, kWireConfig);
  if (domain < 0) return 3;
  const dds_entity_t pp = dds_create_participant(kWireDomain, nullptr, nullptr);
  const dds_entity_t cmd = dds_create_topic(pp, &dexphase_msg_HandCommand_desc, "wire/hand_command", nullptr, nullptr);
  const dds_entity_t echo = dds_create_topic(pp, &dexphase_msg_HandCommand_desc, "wire/echo_command", nullptr, nullptr);
  const dds_entity_t state = dds_create_topic(pp, &dexphase_msg_HandState_desc, "wire/hand_state", nullptr, nullptr);
  dds_qos_t* rq = stream_like_qos(DDS_DATA_REPRESENTATION_XCDR1);
  dds_qos_t* wq = stream_like_qos(xcdr == 2 ? DDS_DATA_REPRESENTATION_XCDR2 : DDS_DATA_REPRESENTATION_XCDR1);
  const dds_entity_t rd = dds_create_reader(pp, cmd, rq, nullptr);
  const dds_entity_t ewr = dds_create_writer(pp, echo, wq, nullptr);
  const dds_entity_t swr = dds_create_writer(pp, state, wq, nullptr);
  if (rd < 0 || ewr < 0 || swr < 0) return 4;
  const dexphase_msg_HandState m = some_state();
  for (int i = 0; i < 3000; ++i) {  // at most 30 s
    dexphase_msg_HandCommand c{};
    if (take_one(rd, c, std::chrono::seconds(0))) dds_write(ewr, &c);
    dds_write(swr, &m);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return 0;
}

[[maybe_unused]] const bool kPeerRan = [] {
  if (const char* role = std::getenv("DEXPHASE_STREAM_WIRE_PEER")) std::_Exit(plain_peer(std::atoi(role)));
  return false;
}();

TEST(StreamWire, PlainCycloneProgramsReadAndWriteTheStreams) {
  const dds_entity_t domain = dds_create_domain(kWireDomain, kWireConfig);
  ASSERT_TRUE(domain > 0 || domain == DDS_RETCODE_PRECONDITION_NOT_MET) << dds_strretcode(domain);
  const dds_entity_t pp = dds_create_participant(kWireDomain, nullptr, nullptr);
  ASSERT_GT(pp, 0);
  const dds_entity_t cmd = create_stream_topic(pp, StreamKind::kCommand, "wire/hand_command");
  const dds_entity_t echo = create_stream_topic(pp, StreamKind::kCommand, "wire/echo_command");
  const dds_entity_t state = create_stream_topic(pp, StreamKind::kState, "wire/hand_state");
  dds_qos_t* wq = stream_like_qos(DDS_DATA_REPRESENTATION_XCDR1);
  dds_qos_t* rq = dds_create_qos();
  dds_qset_reliability(rq, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(rq, DDS_HISTORY_KEEP_LAST, 1);
  set_stream_representation(rq, false);
  const dds_entity_t wr = dds_create_writer(pp, cmd, wq, nullptr);
  const dds_entity_t erd = dds_create_reader(pp, echo, rq, nullptr);
  const dds_entity_t srd = dds_create_reader(pp, state, rq, nullptr);
  dds_delete_qos(wq);
  dds_delete_qos(rq);
  ASSERT_GT(wr, 0);
  ASSERT_GT(erd, 0);
  ASSERT_GT(srd, 0);
  for (int xcdr : {1, 2}) {
    const std::string env = "DEXPHASE_STREAM_WIRE_PEER=" + std::to_string(xcdr);
    const pid_t peer = fork();
    if (peer == 0) {
      putenv(const_cast<char*>(env.c_str()));
      execl("/proc/self/exe", "dds_codec_test", static_cast<char*>(nullptr));
      std::_Exit(127);
    }
    ASSERT_GT(peer, 0);
    dexphase_msg_HandCommand c = some_command();
    c.sequence_number += static_cast<std::uint64_t>(xcdr);  // this round's
    dexphase_msg_HandCommand back{};
    dexphase_msg_HandState s{};
    bool got_echo = false, got_state = false;
    for (int i = 0; i < 1000 && !(got_echo && got_state); ++i) {  // at most ~20 s (discovery)
      dds_write(wr, &c);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (!got_echo && take_one(erd, back, std::chrono::seconds(0)))
        got_echo = back.sequence_number == c.sequence_number;
      if (!got_state) got_state = take_one(srd, s, std::chrono::seconds(0));
    }
    kill(peer, SIGKILL);
    waitpid(peer, nullptr, 0);
    const std::string name = "the plain peer writing XCDR" + std::to_string(xcdr);
    EXPECT_TRUE(got_echo) << name << ": no echo of our command (idlc's reader did not read it, or we did not read "
                                     "its writer)";
    EXPECT_TRUE(same_command(back, c)) << name;
    EXPECT_TRUE(got_state) << name << ": no state from idlc's writer";
    EXPECT_TRUE(same_state(s, some_state())) << name;
  }
  EXPECT_EQ(stream_pool_misses(), 0u);
  dds_delete(pp);
}

}  // namespace
}  // namespace dexphase::bridge::dds
