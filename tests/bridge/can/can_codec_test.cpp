// CAN codecs on bytes (no sockets): the documented layouts byte for byte, round trips
// within the fixed-point resolution, saturation, the classic skin channel, hello and
// session frames, a decode fuzz, and the bus-load budget from bit timings.
#include <gtest/gtest.h>
#include <linux/can/error.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <random>

#include "dexphase/bridge/can/bus_load.hpp"
#include "dexphase/bridge/can/codec.hpp"
#include "dexphase/bridge/can/dbc.hpp"
#include "dexphase/control/core/command_guard.hpp"
#include "dexphase/hil/handshake.hpp"
// the Hello conversion both CAN links use (internal to the library, header-only)
#include "link_common.hpp"  // the library's HELLO conversion (bridge/can/src)
#include "support/shared_hands.hpp"

namespace {

using namespace dexphase;
using namespace dexphase::bridge::can;

control::HandModel hand(const char* name) {
  return control::HandModel::from_urdf_file(std::string(DEXPHASE_SCENES_DIR) + "/hands/" + name + ".urdf");
}

control::SensorLayout sensors(const control::HandModel& h, int skin) {
  control::SensorLayout l;
  l.dof = h.dof();
  l.fingers = static_cast<int>(h.fingers().size());
  l.skin_samples_per_tick = skin;
  return l;
}

control::SensorFrame sample_frame(const control::SensorLayout& l, std::uint32_t seed) {
  control::SensorFrame f;
  f.resize(l);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < l.dof; ++i) {
    f.q[i] = 1.5 * u(rng);
    f.qd[i] = 5.0 * u(rng);
    f.tau[i] = 2.0 * u(rng);
  }
  for (int k = 0; k < l.fingers; ++k) {
    for (int a = 0; a < 3; ++a) f.tip_force(a, k) = 5.0 * u(rng);
    // the skin: the tick's slow motion and a vibration about it
    const double slow = 8.0 * u(rng), amp = 3.0 + 2.0 * u(rng), phase = 3.0 * u(rng);
    for (int s = 0; s < l.skin_samples_per_tick; ++s) f.skin_accel(k, s) = slow + amp * std::sin(2.1 * s + phase);
    f.stress_rate[k] = 300.0 * u(rng);
  }
  f.stamp = std::chrono::microseconds(123456789);
  return f;
}

control::HandCommand sample_command(int dof, std::uint32_t seed) {
  control::HandCommand c;
  c.resize(dof);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < dof; ++i) {
    c.tau_ff[i] = 2.0 * (u(rng) - 0.5);
    c.q_des[i] = 3.0 * (u(rng) - 0.5);
    c.qd_des[i] = 6.0 * (u(rng) - 0.5);
    c.kp[i] = 5.0 * u(rng);
    c.kd[i] = 0.2 * u(rng);
  }
  return c;
}

// The CAN FD command of node 0 of the two-finger hand, byte for byte (docs/can-protocol.md).
TEST(CanCodec, FdCommandBytes) {
  const control::HandModel h = hand("two_finger");
  const BusLayout b = BusLayout::of(h, sensors(h, 4), BusKind::kFd);
  ASSERT_EQ(b.node_count(), 2);
  ASSERT_EQ(b.nodes[0].dofs.size(), 2u);
  control::HandCommand cmd;
  cmd.resize(h.dof());
  const int d0 = b.nodes[0].dofs[0];
  cmd.tau_ff[d0] = 0.1234;   // 1234 = 0x04d2
  cmd.q_des[d0] = -0.5;      // -500000 = 0xfff85ee0
  cmd.qd_des[d0] = 1.0;      // 1000 = 0x03e8
  cmd.kp[d0] = 2.0;          // 2000 = 0x07d0
  cmd.kd[d0] = 0.05;         // 5000 = 0x1388
  cmd.marks = 0x1a5;         // anchors 0, 2, 5, 7 and 8: the bus carries bits 0-7 (0xa5)
  canfd_frame f[1];
  CodecCounters c;
  ASSERT_EQ(encode_command(b, 0, cmd, 0x2a, f, c), 1);
  EXPECT_EQ(f[0].can_id, 0x100u);
  EXPECT_EQ(f[0].len, 32);  // 4 + 2 x 12 = 28 -> DLC 32
  EXPECT_EQ(f[0].flags, CANFD_BRS | CANFD_FDF);
  const std::uint8_t want[] = {0x2a, 0, 2, 0xa5, 0xd2, 0x04, 0xe0, 0x5e, 0xf8, 0xff, 0xe8, 0x03, 0xd0, 0x07, 0x88, 0x13};
  EXPECT_EQ(std::memcmp(f[0].data, want, sizeof want), 0);
  EXPECT_EQ(c.saturated, 0u);
  // node 1's identifier
  ASSERT_EQ(encode_command(b, 1, cmd, 0, f, c), 1);
  EXPECT_EQ(f[0].can_id, 0x110u);
}

// A command frame decoded on the plant goes through the plant's check with the bus's 8-bit
// sequence: an old (or replayed) sequence is refused across the wrap, and a torque the
// fixed-point field can carry but the joint cannot is refused. (A fixed-point frame cannot
// carry a NaN: decoded values are always finite.)
TEST(CanCodec, DecodedFramesAreRefusedByThePlantsCheck) {
  const control::HandModel h = hand("two_finger");
  const BusLayout b = BusLayout::of(h, sensors(h, 4), BusKind::kFd);
  control::CommandGuard guard(control::CommandLimits::of(h), 8);
  guard.start_session(5);
  control::HandCommand cmd = sample_command(h.dof(), 3);
  cmd.q_des.setZero();
  cmd.qd_des.setZero();
  CodecCounters c;
  auto frame_through = [&](const control::HandCommand& sent, std::uint8_t seq) {
    control::HandCommand got;
    got.resize(h.dof());
    for (int n = 0; n < b.node_count(); ++n) {
      canfd_frame f[1];
      EXPECT_EQ(encode_command(b, n, sent, seq, f, c), 1);
      std::uint8_t s = 0;
      EXPECT_NE(decode_command(b, f[0], got, s, c), 0u);
      got.sequence = s;
    }
    EXPECT_TRUE(got.tau_ff.allFinite());
    return guard.admit(got, 5).reason;
  };
  for (int seq : {253, 254, 255, 0, 1}) EXPECT_EQ(frame_through(cmd, static_cast<std::uint8_t>(seq)), control::CommandRefusal::kNone) << seq;
  EXPECT_EQ(frame_through(cmd, 255), control::CommandRefusal::kStaleSequence);  // before the wrap
  EXPECT_EQ(frame_through(cmd, 1), control::CommandRefusal::kStaleSequence);    // a replay
  control::HandCommand huge = cmd;
  huge.tau_ff[0] = 3.2;  // inside the int16 field (+-3.2767 N m), beyond the joint's effort limit
  ASSERT_GT(3.2, h.dof_joint(0).effort_limit);
  EXPECT_EQ(frame_through(huge, 2), control::CommandRefusal::kOutOfRange);
  EXPECT_EQ(frame_through(cmd, 3), control::CommandRefusal::kNone);
  EXPECT_EQ(guard.applied(), 6u);
  EXPECT_EQ(guard.refused(control::CommandRefusal::kStaleSequence), 2u);
  EXPECT_EQ(guard.refused(control::CommandRefusal::kOutOfRange), 1u);
}

TEST(CanCodec, ClassicStateBytes) {
  const control::HandModel h = hand("two_finger");
  const BusLayout b = BusLayout::of(h, sensors(h, 4), BusKind::kClassic);
  control::SensorFrame s;
  s.resize(sensors(h, 4));
  const int d = b.nodes[1].dofs[1];
  s.q[d] = 0.25;     // 2500 = 0x09c4
  s.qd[d] = -0.002;  // -2 = 0xfffe
  s.tau[d] = 0.01;   // 100 = 0x0064
  s.tip_force(2, 1) = -1.5;  // -1500 = 0xfa24
  // mean 0.75 -> 38 (0.02), AC rms sqrt(4.6875) = 2.165 -> 108 = 0x6c; 0x6c | 38 << 12 = 0x02606c; peak -300
  for (int k = 0; k < 4; ++k) s.skin_accel(1, k) = k == 2 ? -3.0 : 2.0;
  s.stress_rate[1] = 12.3;   // 123
  canfd_frame f[4];
  CodecCounters c;
  ASSERT_EQ(encode_state(b, 1, s, 7, 6, NodeState::kActive, f, c), 4);
  EXPECT_EQ(f[1].can_id, 0x211u);
  EXPECT_EQ(f[1].len, 8);
  EXPECT_EQ(f[1].flags, 0);
  const std::uint8_t joint[] = {7, 0xc4, 0x09, 0xfe, 0xff, 0x64, 0x00, 1};
  EXPECT_EQ(std::memcmp(f[1].data, joint, 8), 0);
  EXPECT_EQ(f[2].can_id, 0x218u);
  const std::uint8_t tip[] = {7, 0, 0, 0, 0, 0x24, 0xfa, 6};  // 7: the echo
  EXPECT_EQ(std::memcmp(f[2].data, tip, 8), 0);
  EXPECT_EQ(f[3].can_id, 0x219u);
  const std::uint8_t tactile[] = {7, 0x6c, 0x60, 0x02, 0xd4, 0xfe, 123, 0};
  EXPECT_EQ(std::memcmp(f[3].data, tactile, 8), 0);
}

void expect_state_near(const control::SensorFrame& a, const control::SensorFrame& b, double q_tol, bool samples) {
  for (Eigen::Index i = 0; i < a.q.size(); ++i) {
    EXPECT_NEAR(a.q[i], b.q[i], q_tol) << i;
    EXPECT_NEAR(a.qd[i], b.qd[i], 0.5e-3) << i;
    EXPECT_NEAR(a.tau[i], b.tau[i], 0.5e-4) << i;
  }
  EXPECT_LE((a.tip_force - b.tip_force).cwiseAbs().maxCoeff(), 0.5e-3);
  EXPECT_LE((a.stress_rate - b.stress_rate).cwiseAbs().maxCoeff(), 0.05 + 1e-9);
  for (Eigen::Index k = 0; k < a.skin_accel.rows(); ++k) {
    if (samples) {
      EXPECT_LE((a.skin_accel.row(k) - b.skin_accel.row(k)).cwiseAbs().maxCoeff(), 0.005 + 1e-9);
    } else {
      // the same mean, AC energy and peak (to the fields' resolutions)
      const double n = static_cast<double>(a.skin_accel.cols());
      const double ma = a.skin_accel.row(k).mean(), mb = b.skin_accel.row(k).mean();
      EXPECT_NEAR(ma, mb, 0.011);
      const double aca = std::sqrt((a.skin_accel.row(k).array() - ma).square().sum() / n);
      const double acb = std::sqrt((b.skin_accel.row(k).array() - mb).square().sum() / n);
      EXPECT_NEAR(aca, acb, 0.03 * aca + 0.011);
      EXPECT_NEAR(a.skin_accel.row(k).cwiseAbs().maxCoeff(), b.skin_accel.row(k).cwiseAbs().maxCoeff(), 0.006);
    }
  }
}

void round_trip(const char* hand_name, BusKind kind, int skin) {
  SCOPED_TRACE(std::string(hand_name) + " " + to_string(kind));
  const control::HandModel h = hand(hand_name);
  const control::SensorLayout sl = sensors(h, skin);
  const BusLayout b = BusLayout::of(h, sl, kind);
  const control::SensorFrame in = sample_frame(sl, 11);
  control::SensorFrame out;
  out.resize(sl);
  CodecCounters c;
  for (int n = 0; n < b.node_count(); ++n) {
    canfd_frame f[16];
    const int count = encode_state(b, n, in, 200, 199, NodeState::kActive, f, c);
    ASSERT_EQ(count, b.state_frames(n));
    unsigned parts = 0;
    for (int i = 0; i < count; ++i) {
      EXPECT_EQ(f[i].len, b.state_len(n));
      StateMeta m;
      const unsigned bit = decode_state(b, f[i], out, m, c);
      ASSERT_NE(bit, 0u) << "frame " << i;
      parts |= bit;
      EXPECT_EQ(m.seq, 200);
      if (m.has_state) {
        EXPECT_EQ(m.node_state, NodeState::kActive);
      }
      if (m.has_echo) {
        EXPECT_EQ(m.echo, 199);
      }
    }
    EXPECT_EQ(parts, state_parts(b, n));
  }
  EXPECT_EQ(c.rejects, 0u);
  EXPECT_EQ(c.saturated, 0u);
  const bool samples = kind == BusKind::kFd && b.nodes[0].skin_on_bus == skin;
  expect_state_near(in, out, kind == BusKind::kFd ? 0.5e-6 : 0.5e-4, samples);
  if (kind == BusKind::kFd) {
    EXPECT_EQ(out.stamp, in.stamp);
  }

  control::HandCommand cin = sample_command(h.dof(), 5);
  cin.marks = 0x5c;  // world anchors 2, 3, 4 and 6 happened
  control::HandCommand cout;
  cout.resize(h.dof());
  cout.marks = 0xff;
  for (int n = 0; n < b.node_count(); ++n) {
    canfd_frame f[16];
    const int count = encode_command(b, n, cin, 9, f, c);
    ASSERT_EQ(count, b.command_frames(n));
    unsigned parts = 0;
    for (int i = 0; i < count; ++i) {
      std::uint8_t seq = 0;
      parts |= decode_command(b, f[i], cout, seq, c);
      EXPECT_EQ(seq, 9);
    }
    EXPECT_EQ(parts, command_parts(b, n));
  }
  EXPECT_EQ(c.rejects, 0u);
  const bool fd = kind == BusKind::kFd;
  // CAN FD carries the world marks in every node's command; classic CAN none
  EXPECT_EQ(cout.marks, fd ? cin.marks : 0u);
  for (int i = 0; i < h.dof(); ++i) {
    EXPECT_NEAR(cin.tau_ff[i], cout.tau_ff[i], 0.5e-4);
    EXPECT_NEAR(cin.q_des[i], cout.q_des[i], fd ? 0.5e-6 : 0.5e-4);
    EXPECT_NEAR(cin.qd_des[i], cout.qd_des[i], fd ? 0.5e-3 : 0.025);
    EXPECT_NEAR(cin.kp[i], cout.kp[i], fd ? 0.5e-3 : 0.025);
    EXPECT_NEAR(cin.kd[i], cout.kd[i], fd ? 0.5e-5 : 0.0005);
  }
}

TEST(CanCodec, RoundTripEveryHandAndBus) {
  for (const char* name : {"two_finger", "three_finger", "four_finger"})
    for (BusKind k : {BusKind::kFd, BusKind::kClassic}) round_trip(name, k, 4);
  // more skin samples than a CAN FD frame carries: rms + peak, as on classic CAN
  round_trip("four_finger", BusKind::kFd, 12);
}

TEST(CanCodec, SaturationIsCountedNotWrapped) {
  const control::HandModel h = hand("two_finger");
  const BusLayout b = BusLayout::of(h, sensors(h, 1), BusKind::kClassic);
  control::HandCommand cmd;
  cmd.resize(h.dof());
  cmd.tau_ff.setConstant(10.0);  // above 3.2767 N m
  cmd.kp.setConstant(-1.0);      // below 0
  cmd.q_des.setConstant(std::nan(""));
  canfd_frame f[8];
  CodecCounters c;
  encode_command(b, 0, cmd, 0, f, c);
  EXPECT_EQ(c.saturated, 6u);  // 2 joints x (tau_ff, kp, q_des)
  control::HandCommand out;
  out.resize(h.dof());
  std::uint8_t seq;
  ASSERT_NE(decode_command(b, f[0], out, seq, c), 0u);
  const int d = b.nodes[0].dofs[0];
  EXPECT_NEAR(out.tau_ff[d], 3.2767, 1e-9);
  EXPECT_EQ(out.kp[d], 0.0);
  EXPECT_EQ(out.q_des[d], 0.0);
}

// The skin channel rebuilt from mean, AC rms and peak keeps all three (the AC rms from 3
// samples on; with 2 the mean and the peak fix both), for even and odd counts, and no
// rebuilt sample is larger than the peak; a slow signal (its tick all mean) gives no
// spread, so that the skin-energy features' high-pass sees no vibration the hand did not
// measure.
TEST(CanCodec, ClassicSkinKeepsMeanAcEnergyAndPeak) {
  std::mt19937 rng(11);
  std::normal_distribution<double> vib(0.0, 0.3);
  for (int n : {2, 3, 4, 9, 10}) {
    for (int trial = 0; trial < 50; ++trial) {
      SCOPED_TRACE(std::to_string(n) + " samples, trial " + std::to_string(trial));
      std::vector<double> x(static_cast<std::size_t>(n)), s(x.size());
      const double slow = 4.0 * (trial % 5 - 2);  // the tick's slow motion, m/s^2
      SkinStats st;
      for (double& v : x) {
        v = slow + vib(rng);
        st.mean += v / n;
        if (std::abs(v) > std::abs(st.peak)) st.peak = v;
      }
      for (double v : x) st.ac_rms += (v - st.mean) * (v - st.mean) / n;
      st.ac_rms = std::sqrt(st.ac_rms);
      skin_from_stats(st, n, s.data());
      double mean = 0, largest = 0;
      for (double v : s) {
        mean += v / n;
        largest = std::max(largest, std::abs(v));
      }
      double ac = 0;
      for (double v : s) ac += (v - mean) * (v - mean) / n;
      EXPECT_EQ(s[0], st.peak);
      EXPECT_EQ(largest, std::abs(st.peak));
      EXPECT_NEAR(mean, st.mean, 0.05 * st.ac_rms + 1e-12);  // a sample held at the peak's size moves it a little
      if (n >= 3) {
        EXPECT_NEAR(std::sqrt(ac), st.ac_rms, 0.15 * st.ac_rms + 1e-12);
      }
    }
  }
  double c[10];
  skin_from_stats(SkinStats{2.5, 0.0, 2.5}, 10, c);
  for (double v : c) EXPECT_NEAR(v, 2.5, 1e-12);
  skin_from_stats(SkinStats{}, 10, c);
  for (double v : c) EXPECT_EQ(v, 0.0);
  // statistics no tick can have (an AC rms the peak alone exceeds): finite, within the peak
  skin_from_stats(SkinStats{0.0, 0.1, 5.0}, 10, c);
  for (double v : c) EXPECT_TRUE(std::isfinite(v) && std::abs(v) <= 5.0);
  skin_from_stats(SkinStats{0.0, 50.0, 1.0}, 10, c);
  for (double v : c) EXPECT_TRUE(std::isfinite(v) && std::abs(v) <= 1.0);
}

// Classic CAN through its frames: a tick of slow motion (a 1.5 m/s^2 mean with a small
// ripple) decodes with that mean and ripple, and the skin-energy feature's high-pass of
// the decoded samples stays at the ripple's energy, not the mean's.
TEST(CanCodec, ClassicSkinChannelKeepsSlowMotionOutOfTheVibration) {
  const control::HandModel h = hand("two_finger");
  const control::SensorLayout sl = sensors(h, 10);
  const BusLayout b = BusLayout::of(h, sl, BusKind::kClassic, false);
  control::SensorFrame in = sample_frame(sl, 5), out = sample_frame(sl, 6);
  for (int k = 0; k < 10; ++k) in.skin_accel(0, k) = 1.5 + ((k & 1) ? -0.05 : 0.05);
  canfd_frame f[16];
  CodecCounters c;
  const int count = encode_state(b, 0, in, 3, 4, NodeState::kActive, f, c);
  StateMeta meta;
  for (int i = 0; i < count; ++i) ASSERT_NE(decode_state(b, f[i], out, meta, c), 0u);
  EXPECT_NEAR(out.skin_accel.row(0).mean(), 1.5, 0.05 + 1e-9);
  double ac = 0;
  for (int k = 0; k < 10; ++k) ac += std::pow(out.skin_accel(0, k) - out.skin_accel.row(0).mean(), 2);
  EXPECT_NEAR(std::sqrt(ac / 10), 0.05, 0.01);
  EXPECT_TRUE(meta.has_echo);
  EXPECT_EQ(meta.echo, 4);
}

TEST(CanCodec, HelloSessionHeartbeat) {
  HelloMsg m;
  m.protocol_version = 1;
  m.dof = 12;
  m.fingers = 4;
  m.skin_samples = 4;
  m.bus = BusKind::kClassic;
  m.hand_hash = 0x0123456789abcdefull;
  m.rate_mhz = 333000;
  m.session_id = 0xfedcba9876543210ull;
  m.names_digest = names_digest({"a", "b"});
  m.nonce = 0x1122334455667788ull;
  m.peer_nonce = 0x99aabbccddeeff01ull;
  canfd_frame f[kHelloFrames];
  encode_hello(id::kPlantHello, m, f);
  // every frame: the multiplexer, then the tag (the nonce's low 24 bits)
  for (int k = 0; k < kHelloFrames; ++k) {
    EXPECT_EQ(f[k].data[0], k);
    EXPECT_EQ(f[k].data[1], 0x88);
    EXPECT_EQ(f[k].data[2], 0x77);
    EXPECT_EQ(f[k].data[3], 0x66);
  }
  EXPECT_EQ(f[0].data[4], 1);   // protocol version
  EXPECT_EQ(f[0].data[5], 12);  // dof
  EXPECT_EQ(f[0].data[6], 4);   // skin samples
  EXPECT_EQ(f[0].data[7], 4);   // fingers, bus classic (bit 7 clear)
  EXPECT_EQ(f[7].data[4], 0x88);  // nonce, low 32 bits first
  EXPECT_EQ(f[8].data[7], 0x11);
  EXPECT_EQ(f[9].data[4], 0x01);  // peer nonce
  EXPECT_EQ(f[10].data[7], 0x99);
  HelloMsg out;
  CodecCounters c;
  unsigned parts = 0;
  std::uint32_t tag = 0;
  for (int k = kHelloFrames - 1; k >= 0; --k) parts |= decode_hello(f[k], out, tag, c);  // any order
  EXPECT_EQ(parts, kHelloComplete);
  EXPECT_EQ(kHelloFrames, 11);
  EXPECT_EQ(tag, 0x667788u);
  EXPECT_EQ(out.nonce, m.nonce);
  EXPECT_EQ(out.peer_nonce, m.peer_nonce);
  EXPECT_EQ(out.fingers, 4);
  EXPECT_EQ(out.hand_hash, m.hand_hash);
  EXPECT_EQ(out.session_id, m.session_id);
  EXPECT_EQ(out.rate_mhz, m.rate_mhz);
  EXPECT_EQ(out.dof, 12);
  EXPECT_EQ(out.bus, BusKind::kClassic);
  EXPECT_EQ(out.names_digest, m.names_digest);
  EXPECT_NE(names_digest({"a", "b"}), names_digest({"ab"}));

  SessionMsg s;
  s.kind = SessionMsg::Kind::kRefuse;
  s.reason = 1;
  s.seq = 3;
  s.session_id = 0xdeadbeef;
  canfd_frame sf;
  encode_session(id::kPlantSession, s, sf);
  EXPECT_EQ(sf.can_id, 0x083u);
  SessionMsg so;
  ASSERT_TRUE(decode_session(sf, so, c));
  EXPECT_EQ(so.kind, SessionMsg::Kind::kRefuse);
  EXPECT_EQ(so.session_id, 0xdeadbeefu);

  HeartbeatMsg hb;
  hb.state = NodeState::kFault;
  hb.joints = 3;
  hb.commands_refused = 0x89abcdef;
  encode_heartbeat(5, hb, sf);
  EXPECT_EQ(sf.can_id, 0x705u);
  HeartbeatMsg ho;
  ASSERT_TRUE(decode_heartbeat(sf, ho, c));
  EXPECT_EQ(ho.state, NodeState::kFault);
  EXPECT_EQ(ho.commands_refused, 0x89abcdefu);
  EXPECT_EQ(c.rejects, 0u);
}

// Random frames (any identifier, flags, length, bytes) never crash a decoder; the ones
// that look like ours but are malformed are counted as rejects and change nothing.
TEST(CanCodec, FuzzedDecodeNeverCrashesAndCountsRejects) {
  const control::HandModel h = hand("three_finger");
  const control::SensorLayout sl = sensors(h, 4);
  for (BusKind kind : {BusKind::kFd, BusKind::kClassic}) {
    const BusLayout b = BusLayout::of(h, sl, kind);
    control::SensorFrame frame;
    frame.resize(sl);
    control::HandCommand cmd;
    cmd.resize(h.dof());
    std::mt19937_64 rng(42);
    CodecCounters c;
    std::uint64_t ours = 0, accepted = 0;
    for (int i = 0; i < 200000; ++i) {
      canfd_frame f;
      std::memset(&f, 0, sizeof f);
      const std::uint64_t r = rng();
      // half the identifiers in the protocol's range, the rest anywhere (with flags)
      f.can_id = (r & 1) ? static_cast<canid_t>(0x080 + (r >> 8) % 0x700) : static_cast<canid_t>(r >> 16);
      f.len = static_cast<std::uint8_t>((r >> 40) % 80);  // also lengths past 64
      f.flags = static_cast<std::uint8_t>((r >> 48) & 0x07);
      for (auto& byte : f.data) byte = static_cast<std::uint8_t>(rng());
      const FrameId fid = classify(f);
      StateMeta m;
      std::uint8_t seq;
      SessionMsg s;
      HeartbeatMsg hb;
      HelloMsg hm;
      unsigned bit = 0;
      switch (fid.kind) {
        case FrameKind::kState: ++ours; bit = decode_state(b, f, frame, m, c); break;
        case FrameKind::kCommand: ++ours; bit = decode_command(b, f, cmd, seq, c); break;
        case FrameKind::kSession: ++ours; bit = decode_session(f, s, c) ? 1 : 0; break;
        case FrameKind::kHeartbeat: ++ours; bit = decode_heartbeat(f, hb, c) ? 1 : 0; break;
        case FrameKind::kHello: {
          ++ours;
          std::uint32_t tag = 0;
          bit = decode_hello(f, hm, tag, c);
          break;
        }
        default: break;
      }
      if (bit) ++accepted;
    }
    EXPECT_GT(ours, 25000u);
    EXPECT_EQ(c.rejects + accepted, ours);  // every frame of ours is either accepted or counted
    EXPECT_GT(c.rejects, ours / 2);
    // whatever got through decodes to finite numbers
    EXPECT_TRUE(frame.q.allFinite() && frame.tip_force.allFinite() && frame.skin_accel.allFinite());
    EXPECT_TRUE(cmd.kp.allFinite() && (cmd.kp.array() >= 0).all());
  }
}

TEST(CanBusLoad, FrameTimesFromBitTimings) {
  EXPECT_EQ(classic_frame_bits(8), 135);  // 98 bits, 24 stuff bits, 13 bits of ACK, EOF and IFS
  EXPECT_EQ(classic_frame_bits(0), 55);
  BitTiming t;  // 1 Mbit/s, 5 Mbit/s data
  EXPECT_NEAR(classic_frame_time_s(8, t) * 1e6, 135.0, 1e-9);
  // 64 bytes at 1/5 Mbit/s: 34 nominal bits + 678 data bits = 169.6 us
  EXPECT_NEAR(fd_frame_time_s(64, t) * 1e6, 169.6, 1e-9);
  // without the bit-rate switch the data phase runs at the nominal rate
  BitTiming slow;
  slow.data_bps = slow.nominal_bps;
  EXPECT_NEAR(fd_frame_time_s(64, slow) * 1e6, 34 + 678, 1e-9);
}

TEST(CanBusLoad, ClassicCannotCarryTheDefaultHandAt1kHz) {
  const control::HandModel h = hand("two_finger");
  const BusLayout classic = BusLayout::of(h, sensors(h, 4), BusKind::kClassic);
  const BitTiming t;
  const BusLoad at1k = bus_load(classic, t, 1000.0);
  EXPECT_EQ(at1k.frames_per_cycle, 12);  // per finger 2 commands + 2 joints + tip + tactile
  EXPECT_FALSE(at1k.fits());
  EXPECT_NEAR(at1k.cycle_time_s, 12 * 135e-6, 1e-12);
  // the highest rate keeps the load within the ceiling, one more Hz does not
  EXPECT_TRUE(bus_load(classic, t, at1k.max_rate_hz).fits());
  EXPECT_FALSE(bus_load(classic, t, at1k.max_rate_hz + 1).fits());
  EXPECT_GT(at1k.max_rate_hz, 333.0);
  EXPECT_LT(at1k.max_rate_hz, 500.0);
  const std::string text = at1k.describe(classic, t);
  EXPECT_NE(text.find("above the 70% ceiling"), std::string::npos) << text;
  EXPECT_NE(text.find("highest rate that fits is " + std::to_string(static_cast<int>(at1k.max_rate_hz)) + " Hz"),
            std::string::npos)
      << text;
  // the rate the budget picks among the control rates a 4 kHz plant can run
  EXPECT_EQ(pick_rate(classic, t, 0.7, {1000, 800, 500, 400, 250, 200}), 400.0);
  // CAN FD carries it at 1 kHz
  const BusLayout fd = BusLayout::of(h, sensors(h, 4), BusKind::kFd);
  EXPECT_TRUE(bus_load(fd, t, 1000.0).fits()) << bus_load(fd, t, 1000.0).describe(fd, t);
}

// A scene's phase-relative parts need their anchors' marks on every command: CAN FD carries
// 8, classic CAN none; a scene that needs more is refused naming the anchors and the way out.
TEST(CanWorldMarks, AScenesAnchorsMustFitTheBus) {
  control::SceneSpec scene;
  EXPECT_EQ(world_marks_problem(scene, BusKind::kClassic), "");  // no anchor: any bus
  auto anchored = [](const std::string& phase) {
    control::DisturbanceSpec d;
    d.name = "knock_" + phase;
    d.at.anchor = control::TriggerSpec::Anchor::kPhase;
    d.at.name = phase;
    return d;
  };
  scene.disturbances.push_back(anchored("Hold"));
  EXPECT_EQ(world_marks_problem(scene, BusKind::kFd), "");
  const std::string classic = world_marks_problem(scene, BusKind::kClassic);
  EXPECT_NE(classic.find("need 1 world anchor(s) (phase Hold), and classic CAN carries none"), std::string::npos)
      << classic;
  EXPECT_NE(classic.find("Use CAN FD (--fd, 8 anchors) or DDS"), std::string::npos) << classic;
  for (int i = 1; i < 8; ++i) scene.disturbances.push_back(anchored("P" + std::to_string(i)));
  EXPECT_EQ(world_marks_problem(scene, BusKind::kFd), "") << "8 anchors fit CAN FD";
  scene.disturbances.push_back(anchored("Hold"));  // the same anchor again: still 8
  EXPECT_EQ(world_marks_problem(scene, BusKind::kFd), "");
  scene.disturbances.push_back(anchored("P8"));
  const std::string fd = world_marks_problem(scene, BusKind::kFd);
  EXPECT_NE(fd.find("need 9 world anchor(s) (phase Hold, phase P1,"), std::string::npos) << fd;
  EXPECT_NE(fd.find("CAN FD carries 8 with each command"), std::string::npos) << fd;
}

TEST(CanLayout, RefusesHandsThatDoNotFit) {
  const control::HandModel h = hand("four_finger");
  const BusLayout b = BusLayout::of(h, sensors(h, 4), BusKind::kFd);
  EXPECT_EQ(b.node_count(), 4);
  EXPECT_EQ(b.nodes[0].skin_on_bus, 4);
  EXPECT_EQ(b.state_len(0), 64);  // 20 + 3 x 8 + 2 x 4 = 52 bytes -> DLC 64
  EXPECT_EQ(b.command_len(0), 48);  // 4 + 3 x 12 = 40 -> DLC 48
  const control::HandModel two = hand("two_finger");
  const BusLayout t = BusLayout::of(two, sensors(two, 4), BusKind::kFd);
  EXPECT_EQ(t.state_len(0), 48);  // 20 + 2 x 8 + 8 = 44 -> 48
  EXPECT_EQ(t.command_len(0), 32);
  EXPECT_EQ(t.command_auth_at(0), -1);
  // with a key: freshness (4) and MAC (8) after the joints
  const BusLayout ts = BusLayout::of(two, sensors(two, 4), BusKind::kFd, true);
  EXPECT_EQ(ts.command_auth_at(0), 28);
  EXPECT_EQ(ts.command_len(0), 48);  // 28 + 12 = 40 -> 48
  EXPECT_EQ(ts.state_len(0), 48);    // state frames are not authenticated
  const BusLayout bs = BusLayout::of(h, sensors(h, 4), BusKind::kFd, true);
  EXPECT_EQ(bs.command_len(0), 64);  // 40 + 12 = 52 -> 64
  EXPECT_EQ(BusLayout::of(two, sensors(two, 4), BusKind::kClassic, true).command_len(0), 8);
}

// A parallel gripper: both fingers hang on one dof (URDF mimic joints). The first finger's
// node carries the joint (command and state); the second node carries its finger's sensor
// frames, its heartbeat, and no command: nothing addressed to it decodes, and the bus
// load, the DBC and the codecs agree.
void expect_gripper_layout(const control::HandModel& h, BusKind kind, bool secured) {
  SCOPED_TRACE(h.name() + " on " + to_string(kind) + (secured ? " with a key" : ""));
  ASSERT_EQ(h.dof(), 1);
  ASSERT_GE(h.fingers().size(), 2u);
  for (const control::Finger& f : h.fingers()) ASSERT_EQ(f.dofs, (std::vector<int>{0})) << f.name;
  const control::SensorLayout sl = sensors(h, 4);
  const BusLayout b = BusLayout::of(h, sl, kind, secured);
  ASSERT_EQ(b.node_count(), static_cast<int>(h.fingers().size()));
  EXPECT_EQ(b.nodes[0].dofs, (std::vector<int>{0}));
  EXPECT_TRUE(b.nodes[0].shared.empty());
  EXPECT_EQ(b.command_frames(0), 1);
  const bool fd = kind == BusKind::kFd;
  for (int n = 1; n < b.node_count(); ++n) {
    const NodeLayout& node = b.nodes[static_cast<std::size_t>(n)];
    EXPECT_EQ(node.finger, n);
    EXPECT_TRUE(node.dofs.empty()) << node.name;
    EXPECT_EQ(node.shared, (std::vector<int>{0})) << node.name;
    EXPECT_EQ(b.command_frames(n), 0);
    EXPECT_EQ(b.command_len(n), 0);
    EXPECT_EQ(b.command_auth_at(n), -1);
    EXPECT_EQ(command_parts(b, n), 0u);
    EXPECT_EQ(b.state_frames(n), fd ? 1 : 2);  // CAN FD: one frame; classic: TIP and TACTILE
    if (fd) {
      EXPECT_EQ(b.state_len(n), 32);  // 20 + 0 joints + 2 x 4 samples = 28 -> 32
    }
  }
  // the joint's kind decides its fields' scales: a prismatic finger's positions in metres,
  // within its stroke
  const JointKind kind0 = h.dof_joint(0).type == control::JointType::kPrismatic ? JointKind::kPrismatic : JointKind::kRotary;
  EXPECT_EQ(b.nodes[0].kinds, (std::vector<JointKind>{kind0}));
  const double metres = kind0 == JointKind::kPrismatic ? 0.02 : 1.0;  // samples of +-1.5 rad -> +-0.03 m
  const double q_tol = 0.5 * (fd ? scales_of(kind0).fd_q : scales_of(kind0).classic_q) * (1 + 1e-9);
  // commands: node 0's frames carry the dof, the other nodes get none
  control::HandCommand cin = sample_command(1, 21);
  cin.q_des *= metres;
  cin.qd_des *= metres;
  control::HandCommand cout;
  cout.resize(1);
  CodecCounters c;
  canfd_frame f[16];
  ASSERT_EQ(encode_command(b, 0, cin, 7, f, c), 1);
  EXPECT_EQ(f[0].can_id, id::command(0));
  std::uint8_t seq = 0;
  EXPECT_EQ(decode_command(b, f[0], cout, seq, c), command_parts(b, 0));
  EXPECT_NEAR(cout.q_des[0], cin.q_des[0], q_tol);
  EXPECT_EQ(c.saturated, 0u);
  for (int n = 1; n < b.node_count(); ++n) EXPECT_EQ(encode_command(b, n, cin, 7, f + 1, c), 0);
  // a command frame addressed to a node without joints (node 0's frame on node 1's id) is refused
  canfd_frame forged = f[0];
  forged.can_id = id::command(1);
  control::HandCommand untouched = cout;
  EXPECT_EQ(decode_command(b, forged, untouched, seq, c), 0u);
  EXPECT_EQ(c.rejects, 1u);
  EXPECT_EQ(untouched.q_des[0], cout.q_des[0]);
  // state: every node carries its own finger's sensors; only node 0 carries q
  control::SensorFrame in = sample_frame(sl, 5);
  in.q *= metres;
  in.qd *= metres;
  control::SensorFrame out;
  out.resize(sl);
  out.q.setConstant(99.0);
  for (int n = b.node_count() - 1; n >= 0; --n) {
    const int count = encode_state(b, n, in, 40, 39, NodeState::kActive, f, c);
    ASSERT_EQ(count, b.state_frames(n));
    unsigned parts = 0;
    for (int i = 0; i < count; ++i) {
      StateMeta m;
      parts |= decode_state(b, f[i], out, m, c);
      if (m.has_echo) {
        EXPECT_EQ(m.echo, 39);
      }
    }
    EXPECT_EQ(parts, state_parts(b, n));
    const int finger = b.nodes[static_cast<std::size_t>(n)].finger;
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(out.tip_force(a, finger), in.tip_force(a, finger), 0.5e-3);
    EXPECT_NEAR(out.stress_rate[finger], in.stress_rate[finger], 0.05);
    if (n > 0) {
      EXPECT_EQ(out.q[0], 99.0) << "node " << n << " carries no joint";
    }
  }
  EXPECT_NEAR(out.q[0], in.q[0], q_tol);
  EXPECT_EQ(c.rejects, 1u);
  // the budget counts node 0's command only
  const BusLoad load = bus_load(b, BitTiming{}, 100.0);
  EXPECT_EQ(load.frames_per_cycle, fd ? 1 + b.node_count() : 1 + 3 + 2 * (b.node_count() - 1));
  // the DBC describes no command for the other nodes, and their sensor frames
  const Dbc dbc = Dbc::parse(dbc_text(b), "generated");
  EXPECT_NE(dbc.find(id::command(0)), nullptr);
  for (int n = 1; n < b.node_count(); ++n) {
    EXPECT_EQ(dbc.find(id::command(n)), nullptr) << n;
    EXPECT_NE(dbc.find(fd ? id::state(n) : id::state(n, id::kTipFrame)), nullptr) << n;
    EXPECT_NE(dbc.find(id::heartbeat(n)), nullptr) << n;
  }
}

TEST(CanLayout, AGrippersFingersShareOneDofOnTheFirstNode) {
  const control::HandModel h =
      control::HandModel::from_urdf_file(std::string(DEXPHASE_SOURCE_DIR) + "/tests/data/mimic_gripper.urdf");
  ASSERT_EQ(h.fingers().size(), 2u);
  for (BusKind kind : {BusKind::kFd, BusKind::kClassic})
    for (bool secured : {false, true}) expect_gripper_layout(h, kind, secured);
}

// tests/data/mimic_gripper.urdf with the right tip's tilt actuated on its own (its <mimic>
// removed): q = [grip, right_tilt], the right finger on both
control::HandModel gripper_with_tilt_actuated() {
  std::ifstream in(std::string(DEXPHASE_SOURCE_DIR) + "/tests/data/mimic_gripper.urdf");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string urdf = ss.str();
  const std::string mimic = R"(<mimic joint="grip" multiplier="-5" offset="-0.05"/>)";
  const std::size_t at = urdf.find(mimic);
  if (at == std::string::npos) throw std::runtime_error("mimic_gripper.urdf: no " + mimic);
  urdf.erase(at, mimic.size());
  return control::HandModel::from_urdf_string(urdf, "mimic_gripper (right_tilt actuated)");
}

// A finger with a joint of its own beside a shared one: its node carries its own joint
// (the gripper with the right tip's tilt actuated on its own: q = [grip, right_tilt]).
TEST(CanLayout, ANodeCarriesItsOwnJointsBesideASharedOne) {
  const control::HandModel h = gripper_with_tilt_actuated();
  ASSERT_EQ(h.dof(), 2);
  const int tilt = h.dof_index("right_tilt");
  ASSERT_EQ(h.fingers()[1].dofs, (std::vector<int>{0, tilt}));
  for (BusKind kind : {BusKind::kFd, BusKind::kClassic}) {
    SCOPED_TRACE(to_string(kind));
    const BusLayout b = BusLayout::of(h, sensors(h, 4), kind, true);
    EXPECT_EQ(b.nodes[0].dofs, (std::vector<int>{0}));
    EXPECT_EQ(b.nodes[1].dofs, (std::vector<int>{tilt}));
    EXPECT_EQ(b.nodes[1].shared, (std::vector<int>{0}));
    EXPECT_EQ(b.command_frames(1), 1);
    const control::HandCommand cin = sample_command(2, 8);
    control::HandCommand cout;
    cout.resize(2);
    cout.q_des.setConstant(99.0);
    CodecCounters c;
    canfd_frame f[4];
    ASSERT_EQ(encode_command(b, 1, cin, 3, f, c), 1);
    std::uint8_t seq = 0;
    EXPECT_EQ(decode_command(b, f[0], cout, seq, c), command_parts(b, 1));
    EXPECT_NEAR(cout.q_des[tilt], cin.q_des[tilt], kind == BusKind::kFd ? 0.5e-6 : 0.5e-4);
    EXPECT_EQ(cout.q_des[0], 99.0) << "the shared joint travels with node 0 only";
  }
}

// --- a gripper's prismatic joint: its own scales (m, N, N/m, N s/m) ---

control::HandModel mimic_gripper() {
  return control::HandModel::from_urdf_file(std::string(DEXPHASE_SOURCE_DIR) + "/tests/data/mimic_gripper.urdf");
}

// A gripper's servo at realistic values: kp 2000 N/m, kd 40 N s/m, a 60 N squeeze, the
// finger at 37.1 mm (the rotary scales carried kp 12.75 N/m, kd 0.255 N s/m and 3.28 N on
// classic CAN, and the position at 0.1 mm). Byte for byte, and back within half a step.
TEST(CanPrismatic, GripperValuesRoundTripOnBothBuses) {
  const control::HandModel h = mimic_gripper();
  ASSERT_EQ(h.dof_joint(0).type, control::JointType::kPrismatic);
  for (BusKind kind : {BusKind::kFd, BusKind::kClassic}) {
    SCOPED_TRACE(to_string(kind));
    const bool fd = kind == BusKind::kFd;
    const BusLayout b = BusLayout::of(h, sensors(h, 4), kind);
    ASSERT_EQ(b.nodes[0].kinds, (std::vector<JointKind>{JointKind::kPrismatic}));
    EXPECT_TRUE(b.has_prismatic());
    control::HandCommand cmd;
    cmd.resize(1);
    cmd.kp[0] = 2000.0;
    cmd.kd[0] = 40.0;
    cmd.tau_ff[0] = 60.0;
    cmd.q_des[0] = 0.0371;
    cmd.qd_des[0] = 0.05;
    canfd_frame f[2];
    CodecCounters c;
    ASSERT_EQ(encode_command(b, 0, cmd, 3, f, c), 1);
    EXPECT_EQ(c.saturated, 0u);
    if (fd) {
      // tau_ff 12000 (5e-3 N), q_des 371000 (1e-7 m), qd_des 1000 (5e-5 m/s), kp 10000 (0.2 N/m), kd 20000 (2e-3 N s/m)
      const std::uint8_t want[] = {3, 0, 1, 0, 0xe0, 0x2e, 0x38, 0xa9, 0x05, 0x00, 0xe8, 0x03, 0x10, 0x27, 0x20, 0x4e};
      EXPECT_EQ(std::memcmp(f[0].data, want, sizeof want), 0);
    } else {
      // tau_ff 12000 (5e-3 N), q_des 18550 (2e-6 m), qd_des 25 (2e-3 m/s), kp 40 (50 N/m), kd 80 (0.5 N s/m)
      const std::uint8_t want[] = {3, 0xe0, 0x2e, 0x76, 0x48, 25, 40, 80};
      EXPECT_EQ(std::memcmp(f[0].data, want, sizeof want), 0);
    }
    control::HandCommand got;
    got.resize(1);
    std::uint8_t seq = 0;
    ASSERT_EQ(decode_command(b, f[0], got, seq, c), 1u);
    const JointScales& s = kPrismaticScales;
    EXPECT_NEAR(got.kp[0], 2000.0, 1e-9);
    EXPECT_NEAR(got.kd[0], 40.0, 1e-9);
    EXPECT_NEAR(got.tau_ff[0], 60.0, 1e-9);
    EXPECT_NEAR(got.q_des[0], 0.0371, 0.5 * (fd ? s.fd_qdes : s.classic_qdes));
    EXPECT_NEAR(got.qd_des[0], 0.05, 0.5 * (fd ? s.qd : s.classic_qddes));
    // resolution: a micrometre of position is seen on both buses
    cmd.q_des[0] = 0.037101;
    ASSERT_EQ(encode_command(b, 0, cmd, 4, f, c), 1);
    ASSERT_EQ(decode_command(b, f[0], got, seq, c), 1u);
    EXPECT_NEAR(got.q_des[0] - 0.0371, 1e-6, fd ? 1e-7 : 1e-6);

    // state: the finger at 37.1 mm, closing at 20 mm/s, pushing with 60 N
    const control::SensorLayout sl = sensors(h, 4);
    control::SensorFrame in = sample_frame(sl, 9);
    in.q[0] = 0.0371;
    in.qd[0] = -0.02;
    in.tau[0] = 60.0;
    control::SensorFrame out;
    out.resize(sl);
    canfd_frame sf[4];
    const int count = encode_state(b, 0, in, 5, 4, NodeState::kActive, sf, c);
    EXPECT_EQ(c.saturated, 0u);
    for (int i = 0; i < count; ++i) {
      StateMeta m;
      ASSERT_NE(decode_state(b, sf[i], out, m, c), 0u);
    }
    if (fd) {
      const std::uint8_t joint[] = {0x38, 0xa9, 0x05, 0x00, 0x70, 0xfe, 0xe0, 0x2e};  // 371000, -400, 12000
      EXPECT_EQ(std::memcmp(sf[0].data + FdOffsets::kStateJoint0, joint, sizeof joint), 0);
    } else {
      const std::uint8_t joint[] = {5, 0x76, 0x48, 0x70, 0xfe, 0xe0, 0x2e, 1};  // 18550, -400, 12000
      EXPECT_EQ(std::memcmp(sf[0].data, joint, sizeof joint), 0);
    }
    EXPECT_NEAR(out.q[0], 0.0371, 0.5 * (fd ? s.fd_q : s.classic_q));
    EXPECT_NEAR(out.qd[0], -0.02, 0.5 * s.qd);
    EXPECT_NEAR(out.tau[0], 60.0, 1e-9);
    EXPECT_EQ(c.rejects, 0u);

    // the DBC says the same, in the prismatic units
    const Dbc dbc = Dbc::parse(dbc_text(b), "generated");
    const std::optional<DecodedFrame> dc = dbc.decode(f[0]);
    ASSERT_TRUE(dc);
    const std::string j = fd ? "0" : "";
    EXPECT_NEAR(dc->signal("kp" + j), 2000.0, 1e-9);
    EXPECT_NEAR(dc->signal("kd" + j), 40.0, 1e-9);
    EXPECT_NEAR(dc->signal("tau_ff" + j), 60.0, 1e-9);
    EXPECT_DOUBLE_EQ(dc->signal("q_des" + j), got.q_des[0]);
    const std::optional<DecodedFrame> ds = dbc.decode(sf[0]);
    ASSERT_TRUE(ds);
    EXPECT_DOUBLE_EQ(ds->signal("q" + j), out.q[0]);
    EXPECT_DOUBLE_EQ(ds->signal("tau" + j), out.tau[0]);
    const DbcMessage* cm = dbc.find(id::command(0));
    ASSERT_NE(cm, nullptr);
    std::map<std::string, std::string> unit;
    for (const DbcSignal& sig : cm->signals) unit[sig.name] = sig.unit;
    EXPECT_EQ(unit["kp" + j], "N/m");
    EXPECT_EQ(unit["kd" + j], "N s/m");
    EXPECT_EQ(unit["tau_ff" + j], "N");
    EXPECT_EQ(unit["q_des" + j], "m");
    EXPECT_EQ(unit["qd_des" + j], "m/s");
  }
}

// The prismatic fields saturate at their own bounds (counted, never wrapped): classic kp
// 12750 N/m, kd 127.5 N s/m; CAN FD kp 13107 N/m, kd 131.07 N s/m; forces +-163.835 N;
// classic positions +-65.534 mm.
TEST(CanPrismatic, SaturatesAtTheNewBounds) {
  const control::HandModel h = mimic_gripper();
  struct Case {
    BusKind kind;
    double kp_max, kd_max, q_max;
  };
  for (const Case& k : {Case{BusKind::kClassic, 12750.0, 127.5, 32767 * 2e-6}, Case{BusKind::kFd, 13107.0, 131.07, 0.0}}) {
    SCOPED_TRACE(to_string(k.kind));
    const BusLayout b = BusLayout::of(h, sensors(h, 1), k.kind);
    control::HandCommand cmd, got;
    cmd.resize(1);
    got.resize(1);
    canfd_frame f[2];
    CodecCounters c;
    std::uint8_t seq = 0;
    // at the bounds: carried, nothing counted
    cmd.kp[0] = k.kp_max;
    cmd.kd[0] = k.kd_max;
    cmd.tau_ff[0] = -163.84;
    cmd.q_des[0] = k.q_max > 0 ? k.q_max : 0.03;
    ASSERT_EQ(encode_command(b, 0, cmd, 0, f, c), 1);
    EXPECT_EQ(c.saturated, 0u);
    ASSERT_NE(decode_command(b, f[0], got, seq, c), 0u);
    EXPECT_NEAR(got.kp[0], k.kp_max, 1e-9);
    EXPECT_NEAR(got.kd[0], k.kd_max, 1e-9);
    EXPECT_NEAR(got.tau_ff[0], -163.84, 1e-9);
    // beyond them: clamped to the bounds and counted, one per field
    cmd.kp[0] = 2.0 * k.kp_max;
    cmd.kd[0] = 2.0 * k.kd_max;
    cmd.tau_ff[0] = 200.0;
    cmd.q_des[0] = k.q_max > 0 ? 0.07 : 0.03;
    ASSERT_EQ(encode_command(b, 0, cmd, 1, f, c), 1);
    EXPECT_EQ(c.saturated, k.q_max > 0 ? 4u : 3u);
    ASSERT_NE(decode_command(b, f[0], got, seq, c), 0u);
    EXPECT_NEAR(got.kp[0], k.kp_max, 1e-9);
    EXPECT_NEAR(got.kd[0], k.kd_max, 1e-9);
    EXPECT_NEAR(got.tau_ff[0], 163.835, 1e-9);
    if (k.q_max > 0) {
      EXPECT_NEAR(got.q_des[0], k.q_max, 1e-12);
    }
    // a state beyond the force field
    control::SensorFrame st = sample_frame(sensors(h, 1), 2);
    st.q[0] = 0.01;
    st.qd[0] = 0.0;
    st.tau[0] = -500.0;
    CodecCounters sc;
    canfd_frame sf[4];
    encode_state(b, 0, st, 0, 0, NodeState::kActive, sf, sc);
    EXPECT_EQ(sc.saturated, 1u);
  }
}

// A revolute joint keeps the rotary scales byte for byte, on a hand that also has a
// prismatic joint: the gripper with the right tip's tilt actuated on its own, its command
// with FdCommandBytes' values gives FdCommandBytes' bytes for that joint.
TEST(CanPrismatic, RevoluteJointsKeepTheRotaryBytesBesideAPrismaticOne) {
  const control::HandModel h = gripper_with_tilt_actuated();
  const int tilt = h.dof_index("right_tilt");
  ASSERT_GE(tilt, 0);
  const BusLayout b = BusLayout::of(h, sensors(h, 4), BusKind::kFd);
  ASSERT_EQ(b.nodes[1].dofs, (std::vector<int>{tilt}));
  EXPECT_EQ(b.nodes[0].kinds, (std::vector<JointKind>{JointKind::kPrismatic}));
  EXPECT_EQ(b.nodes[1].kinds, (std::vector<JointKind>{JointKind::kRotary}));
  control::HandCommand cmd;
  cmd.resize(h.dof());
  cmd.tau_ff[tilt] = 0.1234;
  cmd.q_des[tilt] = -0.5;
  cmd.qd_des[tilt] = 1.0;
  cmd.kp[tilt] = 2.0;
  cmd.kd[tilt] = 0.05;
  canfd_frame f[1];
  CodecCounters c;
  ASSERT_EQ(encode_command(b, 1, cmd, 0x2a, f, c), 1);
  const std::uint8_t want[] = {0x2a, 0, 1, 0, 0xd2, 0x04, 0xe0, 0x5e, 0xf8, 0xff, 0xe8, 0x03, 0xd0, 0x07, 0x88, 0x13};
  EXPECT_EQ(std::memcmp(f[0].data, want, sizeof want), 0);
  // and its DBC signals are the rotary ones
  const Dbc dbc = Dbc::parse(dbc_text(b), "generated");
  const DbcMessage* m = dbc.find(id::command(1));
  ASSERT_NE(m, nullptr);
  for (const DbcSignal& sig : m->signals) {
    if (sig.name == "kp0") {
      EXPECT_EQ(sig.unit, "N m/rad");
      EXPECT_DOUBLE_EQ(sig.factor, 1e-3);
    }
    if (sig.name == "q_des0") {
      EXPECT_EQ(sig.unit, "rad");
    }
  }
  // hands without a prismatic joint: every joint rotary
  for (const char* name : {"two_finger", "three_finger", "four_finger"}) {
    const control::HandModel r = hand(name);
    const BusLayout rb = BusLayout::of(r, sensors(r, 4), BusKind::kClassic);
    EXPECT_FALSE(rb.has_prismatic()) << name;
    for (const NodeLayout& n : rb.nodes) EXPECT_EQ(n.kinds, std::vector<JointKind>(n.dofs.size(), JointKind::kRotary));
  }
}

// A stroke the classic position field cannot carry (+-65.5 mm) is refused with the
// numbers; CAN FD carries it.
TEST(CanPrismatic, AStrokeBeyondThePositionFieldIsRefused) {
  std::ifstream in(std::string(DEXPHASE_SOURCE_DIR) + "/tests/data/mimic_gripper.urdf");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string urdf = ss.str();
  const std::string limit = R"(<limit lower="-0.005" upper="0.035")";
  ASSERT_NE(urdf.find(limit), std::string::npos);
  urdf.replace(urdf.find(limit), limit.size(), R"(<limit lower="-0.005" upper="0.1")");
  const control::HandModel h = control::HandModel::from_urdf_string(urdf, "long stroke");
  try {
    BusLayout::of(h, sensors(h, 4), BusKind::kClassic);
    FAIL() << "a 0.1 m stroke was accepted on classic CAN";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "CAN layout: prismatic joint grip has limits [-0.005, 0.1] m, the classic CAN position "
                           "field carries +-0.065534 m");
  }
  EXPECT_NO_THROW(BusLayout::of(h, sensors(h, 4), BusKind::kFd));
}

// The Hello of a layout with a prismatic joint sets bit 7 of the protocol version; two
// sides that both have it agree, a side that does not (a build before the prismatic
// scales) is refused as another protocol version, both ways; a rotary hand's Hello is
// unchanged.
TEST(CanPrismatic, HelloRefusesAPeerWithoutThePrismaticScales) {
  const control::HandModel g = mimic_gripper();
  const control::SensorLayout gl = sensors(g, 4);
  const BusLayout gb = BusLayout::of(g, gl, BusKind::kFd);
  const hil::Hello ctl = hil::make_hello(hil::Role::kController, "controller", g, gl, 1000.0);
  const hil::Hello plant = hil::make_hello(hil::Role::kPlant, "plant", g, gl, 1000.0);
  const HelloMsg m = detail::hello_msg(plant, gb);
  EXPECT_EQ(m.protocol_version, hil::kProtocolVersion | 0x80u);
  canfd_frame hf[kHelloFrames];
  encode_hello(id::kPlantHello, m, hf);
  EXPECT_EQ(hf[0].data[4], hil::kProtocolVersion | 0x80u);
  const hil::Hello seen = detail::hello_from(m, hil::Role::kPlant, "vcan0", ctl, gb);
  EXPECT_EQ(seen.protocol_version, hil::kProtocolVersion);
  EXPECT_EQ(hil::handshake_mismatch(ctl, seen), "");
  // a peer that sends the plain version (its fields at the rotary scales)
  HelloMsg old = m;
  old.protocol_version = static_cast<std::uint8_t>(hil::kProtocolVersion);
  const std::string why = hil::handshake_mismatch(ctl, detail::hello_from(old, hil::Role::kPlant, "vcan0", ctl, gb));
  EXPECT_NE(why.find("protocol version differs"), std::string::npos) << why;
  EXPECT_NE(why.find("has " + std::to_string(hil::kProtocolVersion | 0x80u)), std::string::npos) << why;
  // that peer, reading our Hello, sees another version too (it compares the byte as it is)
  EXPECT_NE(m.protocol_version, hil::kProtocolVersion);
  // a rotary hand: the version as it always was
  const control::HandModel r = hand("two_finger");
  const control::SensorLayout rl = sensors(r, 4);
  const BusLayout rb = BusLayout::of(r, rl, BusKind::kFd);
  const hil::Hello rh = hil::make_hello(hil::Role::kPlant, "plant", r, rl, 1000.0);
  const HelloMsg rm = detail::hello_msg(rh, rb);
  EXPECT_EQ(rm.protocol_version, hil::kProtocolVersion);
  EXPECT_EQ(detail::hello_from(rm, hil::Role::kPlant, "vcan0", rh, rb).protocol_version, hil::kProtocolVersion);
}

// The public grippers, loaded as scenes/real_hands loads them (package paths): the Franka
// hand (panda_finger_joint2 mimics panda_finger_joint1) and the Robotiq 2F-85 (every
// finger on finger_joint).
TEST(CanLayout, PublicGrippersShareOneDofOnTheFirstNode) {
  DEXPHASE_REQUIRE_SHARED_HANDS();
  control::HandLoadOptions franka, robotiq;
  franka.package_path = {test::shared_hand("franka_hand")};
  robotiq.package_path = {test::shared_hand("robotiq_2f_85")};
  const control::HandModel fh = control::HandModel::from_urdf_file(test::shared_hand("franka_hand/hand.urdf"), franka);
  const control::HandModel rh = control::HandModel::from_urdf_file(
      test::shared_hand("robotiq_2f_85/robotiq_arg85_description.URDF"), robotiq);
  EXPECT_EQ(fh.fingers().size(), 2u);
  EXPECT_EQ(rh.fingers().size(), 4u);
  for (const control::HandModel* h : {&fh, &rh})
    for (BusKind kind : {BusKind::kFd, BusKind::kClassic}) expect_gripper_layout(*h, kind, true);
}

// The budget with authentication: the longer CAN FD commands and an AUTH companion for
// every SESSION alive and HEARTBEAT (20 Hz each); classic commands are unchanged.
TEST(CanBusLoad, AuthenticationBytesAreInTheBudget) {
  const control::HandModel h = hand("two_finger");
  const BitTiming t;
  const BusLayout fd = BusLayout::of(h, sensors(h, 4), BusKind::kFd);
  const BusLayout fds = BusLayout::of(h, sensors(h, 4), BusKind::kFd, true);
  const BusLoad plain = bus_load(fd, t, 1000.0), secured = bus_load(fds, t, 1000.0);
  EXPECT_EQ(secured.frames_per_cycle, plain.frames_per_cycle);
  // per node: the command grows from 32 to 48 bytes
  EXPECT_NEAR(secured.cycle_time_s - plain.cycle_time_s, 2 * (fd_frame_time_s(48, t) - fd_frame_time_s(32, t)), 1e-12);
  // (2 heartbeats + 1 alive) x 20 Hz companions of 135 us; hellos 2 x 11 x 2 Hz either way
  EXPECT_NEAR(secured.periodic_time_s - plain.periodic_time_s, 3 * 20 * 135e-6, 1e-12);
  EXPECT_NEAR(plain.periodic_time_s, (3 * 20 + 2 * 11 * 2) * 135e-6, 1e-12);
  EXPECT_LT(secured.max_rate_hz, plain.max_rate_hz);
  EXPECT_TRUE(secured.fits());
  EXPECT_NE(secured.describe(fds, t).find("CAN FD (authenticated)"), std::string::npos) << secured.describe(fds, t);
  const BusLayout cl = BusLayout::of(h, sensors(h, 4), BusKind::kClassic);
  const BusLayout cls = BusLayout::of(h, sensors(h, 4), BusKind::kClassic, true);
  EXPECT_NEAR(bus_load(cls, t, 400.0).cycle_time_s, bus_load(cl, t, 400.0).cycle_time_s, 1e-15);
  EXPECT_NEAR(bus_load(cls, t, 400.0).load - bus_load(cl, t, 400.0).load, 3 * 20 * 135e-6, 1e-12);
}

// Two senders' HELLOs interleaved frame by frame on one identifier: each assembles into its
// own Hello, never one mixing fields of both; a third sender takes over the least recently
// used assembly.
TEST(CanHello, InterleavedSendersNeverMix) {
  auto hello = [](std::uint64_t nonce, std::uint64_t session, std::uint8_t dof) {
    HelloMsg m;
    m.protocol_version = 1;
    m.dof = dof;
    m.fingers = 2;
    m.skin_samples = 4;
    m.bus = BusKind::kFd;
    m.hand_hash = 0xabcdef0123456789ull + dof;
    m.rate_mhz = 400000u + dof;
    m.session_id = session;
    m.names_digest = 0x1000u + dof;
    m.nonce = nonce;
    m.peer_nonce = ~nonce;
    return m;
  };
  const HelloMsg a = hello(0x0123456789abcdefull, 0, 4), b = hello(0xfedcba9876543210ull, 0, 6);
  canfd_frame fa[kHelloFrames], fb[kHelloFrames];
  encode_hello(id::kPlantHello, a, fa);
  encode_hello(id::kPlantHello, b, fb);
  auto same = [](const HelloMsg& x, const HelloMsg& y) {
    return x.protocol_version == y.protocol_version && x.dof == y.dof && x.fingers == y.fingers &&
           x.skin_samples == y.skin_samples && x.bus == y.bus && x.hand_hash == y.hand_hash &&
           x.rate_mhz == y.rate_mhz && x.session_id == y.session_id && x.names_digest == y.names_digest &&
           x.nonce == y.nonce && x.peer_nonce == y.peer_nonce;
  };
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    // a random interleaving of the two senders' frames, each sender's own order shuffled too
    std::vector<const canfd_frame*> order;
    std::vector<int> ka(kHelloFrames), kb(kHelloFrames);
    for (int k = 0; k < kHelloFrames; ++k) ka[static_cast<std::size_t>(k)] = kb[static_cast<std::size_t>(k)] = k;
    std::shuffle(ka.begin(), ka.end(), rng);
    std::shuffle(kb.begin(), kb.end(), rng);
    std::size_t ia = 0, ib = 0;
    while (ia < ka.size() || ib < kb.size()) {
      const bool take_a = ib == kb.size() || (ia < ka.size() && (rng() & 1));
      order.push_back(take_a ? &fa[ka[ia++]] : &fb[kb[ib++]]);
    }
    HelloAssembler asm_;
    CodecCounters c;
    int got_a = 0, got_b = 0;
    for (const canfd_frame* f : order) {
      HelloMsg out;
      if (!asm_.feed(*f, out, c)) continue;
      if (same(out, a))
        ++got_a;
      else if (same(out, b))
        ++got_b;
      else
        ADD_FAILURE() << "a Hello mixing both senders (trial " << trial << ")";
    }
    EXPECT_EQ(got_a, 1) << trial;
    EXPECT_EQ(got_b, 1) << trial;
    EXPECT_EQ(c.rejects, 0u);
  }
  // before the change the frames carried no tag: the old assembly, one bit mask per id,
  // completed with the fields of whichever sender came last (what this test would catch)

  // a nonce frame whose value does not match its tag is refused
  canfd_frame bad = fa[7];
  bad.data[4] ^= 1;
  HelloMsg m;
  std::uint32_t tag = 0;
  CodecCounters c;
  EXPECT_EQ(decode_hello(bad, m, tag, c), 0u);
  EXPECT_EQ(c.rejects, 1u);
  // three senders, round robin: two assemblies at a time never mix (nothing completes
  // when they thrash, nothing wrong comes out); sent one after the other each completes
  const HelloMsg d = hello(0x5555555555aaaaaaull, 9, 8);
  canfd_frame fd3[kHelloFrames];
  encode_hello(id::kPlantHello, d, fd3);
  HelloAssembler three;
  int good = 0;
  for (int k = 0; k < kHelloFrames; ++k)
    for (const canfd_frame* f : {&fa[k], &fb[k], &fd3[k]}) {
      HelloMsg out;
      if (three.feed(*f, out, c)) {
        EXPECT_TRUE(same(out, a) || same(out, b) || same(out, d));
        ++good;
      }
    }
  for (const canfd_frame* fs : {fa, fb, fd3})
    for (int k = 0; k < kHelloFrames; ++k) {
      HelloMsg out;
      if (three.feed(fs[k], out, c)) {
        EXPECT_TRUE(same(out, a) || same(out, b) || same(out, d));
        ++good;
      }
    }
  EXPECT_GE(good, 3);
}

}  // namespace

namespace {

// The shipped DBC files are dbc_text() of the two-finger hand (4 skin samples per tick) with a key;
// DEXPHASE_UPDATE_DBC=1 rewrites them.
TEST(CanDbc, ShippedFilesMatchTheLayout) {
  const control::HandModel h = hand("two_finger");
  for (BusKind kind : {BusKind::kFd, BusKind::kClassic}) {
    // the authenticated layout (a bus with a key): AUTH companions, CAN FD commands with
    // freshness and MAC
    const BusLayout b = BusLayout::of(h, sensors(h, 4), kind, true);
    const std::string path = std::string(DEXPHASE_SOURCE_DIR) + "/bridge/can/dexphase_" +
                             (kind == BusKind::kFd ? "fd" : "classic") + ".dbc";
    const std::string text = dbc_text(b);
    if (std::getenv("DEXPHASE_UPDATE_DBC")) {
      std::ofstream(path) << text;
    }
    std::ifstream in(path);
    ASSERT_TRUE(in) << path;
    std::stringstream ss;
    ss << in.rdbuf();
    EXPECT_EQ(ss.str(), text) << path << " is stale: run DEXPHASE_UPDATE_DBC=1 can_codec_test --gtest_filter=CanDbc.*";
  }
}

// Every frame the codecs write decodes through the DBC reader to the values the codecs
// decode themselves.
TEST(CanDbc, DecodesWhatTheCodecsWrite) {
  for (BusKind kind : {BusKind::kFd, BusKind::kClassic}) {
    const control::HandModel h = hand("three_finger");
    const control::SensorLayout sl = sensors(h, 4);
    const BusLayout b = BusLayout::of(h, sl, kind);
    const Dbc dbc = Dbc::parse(dbc_text(b), "generated");
    const control::SensorFrame in = sample_frame(sl, 3);
    control::SensorFrame out;
    out.resize(sl);
    CodecCounters c;
    for (int n = 0; n < b.node_count(); ++n) {
      canfd_frame f[16];
      const int count = encode_state(b, n, in, 17, 16, NodeState::kActive, f, c);
      for (int i = 0; i < count; ++i) {
        StateMeta m;
        ASSERT_NE(decode_state(b, f[i], out, m, c), 0u);
        const std::optional<DecodedFrame> d = dbc.decode(f[i]);
        ASSERT_TRUE(d) << std::hex << f[i].can_id;
        EXPECT_EQ(d->signal("seq"), 17);
      }
      const NodeLayout& node = b.nodes[static_cast<std::size_t>(n)];
      // the last frames of the node, once more, for their signals
      for (int i = 0; i < count; ++i) {
        const DecodedFrame d = *dbc.decode(f[i]);
        if (kind == BusKind::kFd) {
          for (std::size_t j = 0; j < node.dofs.size(); ++j) {
            EXPECT_DOUBLE_EQ(d.signal("q" + std::to_string(j)), out.q[node.dofs[j]]);
            EXPECT_DOUBLE_EQ(d.signal("tau" + std::to_string(j)), out.tau[node.dofs[j]]);
          }
          EXPECT_DOUBLE_EQ(d.signal("fz"), out.tip_force(2, node.finger));
          EXPECT_DOUBLE_EQ(d.signal("skin0"), out.skin_accel(node.finger, 0));
        } else if (i < static_cast<int>(node.dofs.size())) {
          EXPECT_DOUBLE_EQ(d.signal("q"), out.q[node.dofs[static_cast<std::size_t>(i)]]);
        } else if (d.message.rfind("TIP_", 0) == 0) {
          EXPECT_DOUBLE_EQ(d.signal("fz"), out.tip_force(2, node.finger));
          EXPECT_EQ(d.signal("echo"), 16);
        } else if (d.message.rfind("TACTILE_", 0) == 0) {
          EXPECT_DOUBLE_EQ(d.signal("stress_rate"), out.stress_rate[node.finger]);
          // the decoded samples keep the tick's mean (to the int8's 0.1 m/s^2) and its peak
          EXPECT_NEAR(d.signal("skin_mean"), out.skin_accel.row(node.finger).mean(), 0.05 + 1e-9);
          EXPECT_DOUBLE_EQ(d.signal("skin_peak"), out.skin_accel(node.finger, 0));
        }
      }
    }
    // hello, multiplexed
    HelloMsg hm;
    hm.rate_mhz = 250000;
    hm.dof = 9;
    canfd_frame hf[kHelloFrames];
    encode_hello(id::kPlantHello, hm, hf);
    EXPECT_EQ(dbc.decode(hf[0])->signal("dof"), 9);
    hm.nonce = 0x0102030405060708ull;
    hm.bus = BusKind::kFd;
    hm.fingers = 3;
    encode_hello(id::kPlantHello, hm, hf);
    EXPECT_EQ(dbc.decode(hf[0])->signal("fingers"), 3);
    EXPECT_EQ(dbc.decode(hf[0])->signal("bus_fd"), 1);
    EXPECT_EQ(dbc.decode(hf[0])->signal("tag"), 0x060708);
    EXPECT_EQ(dbc.decode(hf[7])->signal("nonce_lo"), 0x05060708);
    EXPECT_EQ(dbc.decode(hf[8])->signal("nonce_hi"), 0x01020304);
    EXPECT_TRUE(std::isnan(dbc.decode(hf[0])->signal("rate")));
    EXPECT_DOUBLE_EQ(dbc.decode(hf[3])->signal("rate"), 250.0);
  }
}

TEST(CanDbc, CandumpLines) {
  std::optional<canfd_frame> f = parse_candump_line("(1700000000.123456) vcan0 210##1112233");
  ASSERT_TRUE(f);
  EXPECT_EQ(f->can_id, 0x210u);
  EXPECT_EQ(f->len, 3);
  EXPECT_EQ(f->flags, CANFD_FDF | CANFD_BRS);
  EXPECT_EQ(f->data[0], 0x11);
  f = parse_candump_line("(1700000000.123456) vcan1 705#0102030405060708");
  ASSERT_TRUE(f);
  EXPECT_EQ(f->len, 8);
  EXPECT_EQ(f->flags, 0);
  f = parse_candump_line("(1700000000.123456) vcan0 20000040#0000000000000000");
  ASSERT_TRUE(f);
  EXPECT_EQ(f->can_id, CAN_ERR_FLAG | CAN_ERR_BUSOFF);
  EXPECT_FALSE(parse_candump_line("garbage"));
  EXPECT_FALSE(parse_candump_line("(1.0) vcan0 12#00"));
  EXPECT_FALSE(parse_candump_line("(1.0) vcan0 123#0"));
  EXPECT_FALSE(parse_candump_line("(1.0) vcan0 123#00112233445566778899"));  // 10 bytes classic
  // bad DBC text is reported with its line
  try {
    Dbc::parse("BO_ 1 X: 8 N\n SG_ a : 0|8@0+ (1,0) [0|1] \"\" N\n", "t.dbc");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("t.dbc:2:"), std::string::npos) << e.what();
  }
}

}  // namespace
