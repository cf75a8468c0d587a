#include "dexphase/bridge/can/codec.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>

namespace dexphase::bridge::can {
namespace {

// --- little-endian fixed-point fields ---

// A value off the fast path of quantize: out of the field's range (saturated, counted),
// exactly on the rounding edge of its range, NaN (sent as 0, counted) or infinite.
template <typename T>
[[gnu::noinline]] T saturate(double x, CodecCounters& c) {
  constexpr double lo = static_cast<double>(std::numeric_limits<T>::min());
  constexpr double hi = static_cast<double>(std::numeric_limits<T>::max());
  if (x == lo - 0.5) return std::numeric_limits<T>::min();
  if (x == hi + 0.5) return std::numeric_limits<T>::max();
  ++c.saturated;
  if (std::isnan(x)) return T{0};
  return x < 0 ? std::numeric_limits<T>::min() : std::numeric_limits<T>::max();
}

// raw = round(v / scale), half away from zero. `scale` is a compile-time constant at every
// call site: once inlined, 1 / scale folds into a constant and the per-field cost is a
// multiplication, one range test and a truncation (no division, no libm call).
template <typename T>
[[gnu::always_inline]] inline T quantize(double v, double scale, CodecCounters& c) {
  constexpr double lo = static_cast<double>(std::numeric_limits<T>::min());
  constexpr double hi = static_cast<double>(std::numeric_limits<T>::max());
  const double x = v * (1.0 / scale);
  // inside (lo - 0.5, hi + 0.5) the rounded value lies in [lo, hi]; false for NaN
  if (x > lo - 0.5 && x < hi + 0.5) [[likely]]
    return static_cast<T>(static_cast<std::int64_t>(x + std::copysign(0.5, x)));
  return saturate<T>(x, c);
}

// little-endian stores and loads (one move each on a little-endian host)
template <typename T>
[[gnu::always_inline]] inline void store(std::uint8_t* p, T v) {
  using U = std::make_unsigned_t<T>;
  U u = static_cast<U>(v);
  if constexpr (std::endian::native == std::endian::little) {
    std::memcpy(p, &u, sizeof u);
  } else {
    for (std::size_t i = 0; i < sizeof(T); ++i) p[i] = static_cast<std::uint8_t>(u >> (8 * i));
  }
}

template <typename T>
[[gnu::always_inline]] inline T load(const std::uint8_t* p) {
  using U = std::make_unsigned_t<T>;
  U u = 0;
  if constexpr (std::endian::native == std::endian::little) {
    std::memcpy(&u, p, sizeof u);
  } else {
    for (std::size_t i = 0; i < sizeof(T); ++i) u = static_cast<U>(u | (static_cast<U>(p[i]) << (8 * i)));
  }
  return static_cast<T>(u);
}

template <typename T>
[[gnu::always_inline]] inline void put(std::uint8_t* data, int offset, double v, double scale, CodecCounters& c) {
  store<T>(data + offset, quantize<T>(v, scale, c));
}

template <typename T>
[[gnu::always_inline]] inline double get(const std::uint8_t* data, int offset, double scale) {
  return static_cast<double>(load<T>(data + offset)) * scale;
}

// A `Bits`-wide field (two's complement when signed): raw = round(v / scale), saturated
// (counted) outside its range, NaN sent as 0 (counted).
template <int Bits, bool Signed>
[[gnu::always_inline]] inline std::uint32_t quantize_bits(double v, double scale, CodecCounters& c) {
  constexpr double lo = Signed ? -static_cast<double>(1 << (Bits - 1)) : 0.0;
  constexpr double hi = Signed ? static_cast<double>((1 << (Bits - 1)) - 1) : static_cast<double>((1 << Bits) - 1);
  const double x = v * (1.0 / scale);
  double r;
  if (x > lo - 0.5 && x < hi + 0.5) [[likely]] {
    r = static_cast<double>(static_cast<std::int64_t>(x + std::copysign(0.5, x)));
  } else {
    ++c.saturated;
    r = std::isnan(x) ? 0.0 : (x < 0 ? lo : hi);
  }
  return static_cast<std::uint32_t>(static_cast<std::int64_t>(r)) & ((1u << Bits) - 1u);
}

template <int Bits, bool Signed>
[[gnu::always_inline]] inline double dequantize_bits(std::uint32_t raw, double scale) {
  raw &= (1u << Bits) - 1u;
  if constexpr (Signed) {
    const std::int64_t v = (raw & (1u << (Bits - 1))) ? static_cast<std::int64_t>(raw) - (std::int64_t{1} << Bits)
                                                       : static_cast<std::int64_t>(raw);
    return static_cast<double>(v) * scale;
  }
  return static_cast<double>(raw) * scale;
}

// classic TACTILE bytes 1-3: the skin's AC rms (u12, bits 0-11) and tick mean (i12, bits 12-23)
void put_skin_ac_mean(std::uint8_t* p, double ac_rms, double mean, CodecCounters& c) {
  const std::uint32_t w = quantize_bits<12, false>(ac_rms, scale::kSkinClassic, c) |
                          (quantize_bits<12, true>(mean, scale::kSkinClassic, c) << 12);
  p[0] = static_cast<std::uint8_t>(w);
  p[1] = static_cast<std::uint8_t>(w >> 8);
  p[2] = static_cast<std::uint8_t>(w >> 16);
}

void get_skin_ac_mean(const std::uint8_t* p, double& ac_rms, double& mean) {
  const std::uint32_t w = static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
                          (static_cast<std::uint32_t>(p[2]) << 16);
  ac_rms = dequantize_bits<12, false>(w, scale::kSkinClassic);
  mean = dequantize_bits<12, true>(w >> 12, scale::kSkinClassic);
}

// Calls f with a joint's kind as a compile-time constant (std::integral_constant): each
// field's scale (scales_of) stays a constant at its call site, as quantize wants.
template <typename F>
[[gnu::always_inline]] inline void with_scales(JointKind k, F&& f) {
  if (k == JointKind::kPrismatic)
    f(std::integral_constant<JointKind, JointKind::kPrismatic>{});
  else
    f(std::integral_constant<JointKind, JointKind::kRotary>{});
}

void clear(canfd_frame& f, std::uint32_t can_id, int len, bool fd) {
  std::memset(&f, 0, sizeof f);
  f.can_id = can_id;
  f.len = static_cast<std::uint8_t>(len);
  f.flags = fd ? static_cast<std::uint8_t>(CANFD_BRS | CANFD_FDF) : 0;
}

bool is_fd(const canfd_frame& f) { return (f.flags & CANFD_FDF) != 0; }

bool data_frame(const canfd_frame& f) {
  return (f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) == 0 && f.len <= CANFD_MAX_DLEN;
}

unsigned reject(CodecCounters& c) {
  ++c.rejects;
  return 0;
}

// the mean, the rms about the mean (AC rms) and the largest-magnitude sample of a
// finger's skin samples of one tick
void skin_stats(const control::SensorFrame& frame, int finger, SkinStats& out) {
  out = SkinStats{};
  const Eigen::Index n = frame.skin_accel.cols();
  if (n == 0 || finger >= frame.skin_accel.rows()) return;
  double sum = 0.0;
  for (Eigen::Index k = 0; k < n; ++k) {
    const double a = frame.skin_accel(finger, k);
    sum += a;
    if (std::abs(a) > std::abs(out.peak)) out.peak = a;
  }
  out.mean = sum / static_cast<double>(n);
  double dev = 0.0;
  for (Eigen::Index k = 0; k < n; ++k) {
    const double d = frame.skin_accel(finger, k) - out.mean;
    dev += d * d;
  }
  out.ac_rms = std::sqrt(dev / static_cast<double>(n));
}

}  // namespace

FrameId classify(const canfd_frame& f) {
  FrameId r;
  if (f.can_id & CAN_ERR_FLAG) {
    r.kind = FrameKind::kError;
    return r;
  }
  if (f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) return r;
  const std::uint32_t id = f.can_id & CAN_SFF_MASK;
  if (id == id::kSession || id == id::kPlantSession) {
    r.kind = FrameKind::kSession;
  } else if (id == id::kControllerHello || id == id::kPlantHello) {
    r.kind = FrameKind::kHello;
  } else if (id >= id::kCommandBase && id < id::kCommandBase + 16 * kMaxNodes) {
    r.kind = FrameKind::kCommand;
    r.node = static_cast<int>((id - id::kCommandBase) / 16);
    r.k = static_cast<int>((id - id::kCommandBase) % 16);
  } else if (id >= id::kStateBase && id < id::kStateBase + 16 * kMaxNodes) {
    r.kind = FrameKind::kState;
    r.node = static_cast<int>((id - id::kStateBase) / 16);
    r.k = static_cast<int>((id - id::kStateBase) % 16);
  } else if (id >= id::kHeartbeatBase && id < id::kHeartbeatBase + kMaxNodes) {
    r.kind = FrameKind::kHeartbeat;
    r.node = static_cast<int>(id - id::kHeartbeatBase);
  } else if (id >= id::kHeartbeatAuthBase && id < id::kHeartbeatAuthBase + kMaxNodes) {
    r.kind = FrameKind::kAuth;
    r.node = static_cast<int>(id - id::kHeartbeatAuthBase);
  } else if (id == id::kSessionAuth || id == id::kPlantSessionAuth) {
    r.kind = FrameKind::kAuth;
  }
  return r;
}

// ---------------------------------------------------------------- session, heartbeat

void encode_session(std::uint32_t can_id, const SessionMsg& m, canfd_frame& out) {
  clear(out, can_id, 8, false);
  out.data[0] = static_cast<std::uint8_t>(m.kind);
  out.data[1] = m.reason;
  out.data[2] = m.seq;
  store<std::uint32_t>(out.data + 4, m.session_id);
}

bool decode_session(const canfd_frame& f, SessionMsg& m, CodecCounters& c) {
  const std::uint32_t id = f.can_id & CAN_SFF_MASK;
  if (!data_frame(f) || (id != id::kSession && id != id::kPlantSession) || f.len != 8 || is_fd(f) || f.data[0] > 4)
    return reject(c) != 0;
  m.kind = static_cast<SessionMsg::Kind>(f.data[0]);
  m.reason = f.data[1];
  m.seq = f.data[2];
  m.session_id = load<std::uint32_t>(f.data + 4);
  return true;
}

std::uint32_t names_digest(const std::vector<std::string>& joint_names) {
  std::uint32_t h = 2166136261u;
  for (const std::string& n : joint_names) {
    for (char ch : n) h = (h ^ static_cast<std::uint8_t>(ch)) * 16777619u;
    h = (h ^ static_cast<std::uint8_t>(',')) * 16777619u;
  }
  return h;
}

void encode_hello(std::uint32_t can_id, const HelloMsg& m, canfd_frame out[kHelloFrames]) {
  const std::uint32_t tag = hello_tag(m.nonce);
  for (int k = 0; k < kHelloFrames; ++k) {
    clear(out[k], can_id, 8, false);
    out[k].data[0] = static_cast<std::uint8_t>(k);
    out[k].data[1] = static_cast<std::uint8_t>(tag);
    out[k].data[2] = static_cast<std::uint8_t>(tag >> 8);
    out[k].data[3] = static_cast<std::uint8_t>(tag >> 16);
  }
  out[0].data[4] = m.protocol_version;
  out[0].data[5] = m.dof;
  out[0].data[6] = m.skin_samples;
  out[0].data[7] = static_cast<std::uint8_t>((m.fingers & 0x7f) | (m.bus == BusKind::kFd ? 0x80 : 0));
  store<std::uint32_t>(out[1].data + 4, static_cast<std::uint32_t>(m.hand_hash));
  store<std::uint32_t>(out[2].data + 4, static_cast<std::uint32_t>(m.hand_hash >> 32));
  store<std::uint32_t>(out[3].data + 4, m.rate_mhz);
  store<std::uint32_t>(out[4].data + 4, static_cast<std::uint32_t>(m.session_id));
  store<std::uint32_t>(out[5].data + 4, static_cast<std::uint32_t>(m.session_id >> 32));
  store<std::uint32_t>(out[6].data + 4, m.names_digest);
  store<std::uint32_t>(out[7].data + 4, static_cast<std::uint32_t>(m.nonce));
  store<std::uint32_t>(out[8].data + 4, static_cast<std::uint32_t>(m.nonce >> 32));
  store<std::uint32_t>(out[9].data + 4, static_cast<std::uint32_t>(m.peer_nonce));
  store<std::uint32_t>(out[10].data + 4, static_cast<std::uint32_t>(m.peer_nonce >> 32));
}

unsigned decode_hello(const canfd_frame& f, HelloMsg& m, std::uint32_t& tag, CodecCounters& c) {
  const std::uint32_t id = f.can_id & CAN_SFF_MASK;
  if (!data_frame(f) || (id != id::kControllerHello && id != id::kPlantHello) || f.len != 8 || is_fd(f) ||
      f.data[0] >= kHelloFrames)
    return reject(c);
  tag = static_cast<std::uint32_t>(f.data[1]) | static_cast<std::uint32_t>(f.data[2]) << 8 |
        static_cast<std::uint32_t>(f.data[3]) << 16;
  const std::uint32_t v = load<std::uint32_t>(f.data + 4);
  switch (f.data[0]) {
    case 0:
      m.protocol_version = f.data[4];
      m.dof = f.data[5];
      m.skin_samples = f.data[6];
      m.fingers = f.data[7] & 0x7f;
      m.bus = (f.data[7] & 0x80) ? BusKind::kFd : BusKind::kClassic;
      break;
    case 1: m.hand_hash = (m.hand_hash & 0xffffffff00000000ull) | v; break;
    case 2: m.hand_hash = (m.hand_hash & 0xffffffffull) | (static_cast<std::uint64_t>(v) << 32); break;
    case 3: m.rate_mhz = v; break;
    case 4: m.session_id = (m.session_id & 0xffffffff00000000ull) | v; break;
    case 5: m.session_id = (m.session_id & 0xffffffffull) | (static_cast<std::uint64_t>(v) << 32); break;
    case 6: m.names_digest = v; break;
    case 7:
      // the tag is the nonce's low 24 bits: a frame that says otherwise is not one sender's
      if ((v & 0xffffffu) != tag) return reject(c);
      m.nonce = (m.nonce & 0xffffffff00000000ull) | v;
      break;
    case 8: m.nonce = (m.nonce & 0xffffffffull) | (static_cast<std::uint64_t>(v) << 32); break;
    case 9: m.peer_nonce = (m.peer_nonce & 0xffffffff00000000ull) | v; break;
    default: m.peer_nonce = (m.peer_nonce & 0xffffffffull) | (static_cast<std::uint64_t>(v) << 32); break;
  }
  return 1u << f.data[0];
}

void HelloAssembler::clear() {
  for (Slot& s : slots_) s = Slot{};
}

bool HelloAssembler::feed(const canfd_frame& f, HelloMsg& out, CodecCounters& c) {
  // the tag first, without touching any assembly
  HelloMsg scratch;
  std::uint32_t tag = 0;
  const unsigned bit = decode_hello(f, scratch, tag, c);
  if (bit == 0) return false;
  Slot* slot = nullptr;
  for (Slot& s : slots_)
    if (s.busy && s.tag == tag) slot = &s;
  if (!slot) {
    for (Slot& s : slots_)
      if (!s.busy) {
        slot = &s;
        break;
      }
  }
  if (!slot) {
    slot = &slots_[0];
    for (Slot& s : slots_)
      if (s.used < slot->used) slot = &s;
  }
  if (!slot->busy || slot->tag != tag) {
    *slot = Slot{};
    slot->busy = true;
    slot->tag = tag;
  }
  slot->used = ++clock_;
  CodecCounters quiet;
  decode_hello(f, slot->msg, tag, quiet);
  slot->parts |= bit;
  if (slot->parts != kHelloComplete) return false;
  out = slot->msg;
  slot->parts = 0;
  return true;
}

void encode_heartbeat(int node, const HeartbeatMsg& m, canfd_frame& out) {
  clear(out, id::heartbeat(node), 8, false);
  out.data[0] = static_cast<std::uint8_t>(m.state);
  out.data[1] = m.seq;
  out.data[2] = m.joints;
  out.data[3] = m.fault_code;
  store<std::uint32_t>(out.data + 4, m.commands_refused);
}

bool decode_heartbeat(const canfd_frame& f, HeartbeatMsg& m, CodecCounters& c) {
  const FrameId fid = classify(f);
  if (fid.kind != FrameKind::kHeartbeat || f.len != 8 || is_fd(f) || f.data[0] > 3) return reject(c) != 0;
  m.state = static_cast<NodeState>(f.data[0]);
  m.seq = f.data[1];
  m.joints = f.data[2];
  m.fault_code = f.data[3];
  m.commands_refused = load<std::uint32_t>(f.data + 4);
  return true;
}

// ---------------------------------------------------------------- commands

unsigned command_parts(const BusLayout& layout, int node) {
  return (1u << layout.command_frames(node)) - 1u;
}

int encode_command(const BusLayout& layout, int node, const control::HandCommand& cmd, std::uint8_t seq,
                   canfd_frame* out, CodecCounters& c) {
  const NodeLayout& n = layout.nodes[static_cast<std::size_t>(node)];
  const int joints = static_cast<int>(n.dofs.size());
  if (joints == 0) return 0;  // a node with no joint of its own gets no command
  if (layout.kind == BusKind::kFd) {
    canfd_frame& f = out[0];
    clear(f, id::command(node), layout.command_len(node), true);
    f.data[0] = seq;
    f.data[2] = static_cast<std::uint8_t>(joints);
    f.data[FdOffsets::kCmdMarks] = static_cast<std::uint8_t>(cmd.marks & 0xffu);
    for (int i = 0; i < joints; ++i) {
      const Eigen::Index d = n.dofs[static_cast<std::size_t>(i)];
      const int o = FdOffsets::kCmdJoint0 + FdOffsets::kCmdJointSize * i;
      with_scales(n.kinds[static_cast<std::size_t>(i)], [&](auto jk) {
        constexpr const JointScales& s = scales_of(decltype(jk)::value);
        put<std::int16_t>(f.data, o + 0, cmd.tau_ff[d], s.tau, c);
        put<std::int32_t>(f.data, o + 2, cmd.q_des[d], s.fd_qdes, c);
        put<std::int16_t>(f.data, o + 6, cmd.qd_des[d], s.qd, c);
        put<std::uint16_t>(f.data, o + 8, cmd.kp[d], s.fd_kp, c);
        put<std::uint16_t>(f.data, o + 10, cmd.kd[d], s.fd_kd, c);
      });
    }
    return 1;
  }
  for (int i = 0; i < joints; ++i) {
    const Eigen::Index d = n.dofs[static_cast<std::size_t>(i)];
    canfd_frame& f = out[i];
    clear(f, id::command(node, i), 8, false);
    f.data[0] = seq;
    with_scales(n.kinds[static_cast<std::size_t>(i)], [&](auto jk) {
      constexpr const JointScales& s = scales_of(decltype(jk)::value);
      put<std::int16_t>(f.data, 1, cmd.tau_ff[d], s.tau, c);
      put<std::int16_t>(f.data, 3, cmd.q_des[d], s.classic_qdes, c);
      put<std::int8_t>(f.data, 5, cmd.qd_des[d], s.classic_qddes, c);
      put<std::uint8_t>(f.data, 6, cmd.kp[d], s.classic_kp, c);
      put<std::uint8_t>(f.data, 7, cmd.kd[d], s.classic_kd, c);
    });
  }
  return joints;
}

unsigned decode_command(const BusLayout& layout, const canfd_frame& f, control::HandCommand& cmd, std::uint8_t& seq,
                        CodecCounters& c) {
  const FrameId fid = classify(f);
  if (fid.kind != FrameKind::kCommand || !data_frame(f) || fid.node >= layout.node_count()) return reject(c);
  const NodeLayout& n = layout.nodes[static_cast<std::size_t>(fid.node)];
  const int joints = static_cast<int>(n.dofs.size());
  if (joints == 0) return reject(c);  // no command goes to a node with no joint
  if (cmd.tau_ff.size() != layout.dof || cmd.q_des.size() != layout.dof || cmd.qd_des.size() != layout.dof ||
      cmd.kp.size() != layout.dof || cmd.kd.size() != layout.dof)
    return reject(c);
  if (layout.kind == BusKind::kFd) {
    if (fid.k != 0 || !is_fd(f) || f.len != layout.command_len(fid.node) || f.data[2] != joints) return reject(c);
    seq = f.data[0];
    cmd.marks = f.data[FdOffsets::kCmdMarks];  // every node's frame carries them
    for (int i = 0; i < joints; ++i) {
      const Eigen::Index d = n.dofs[static_cast<std::size_t>(i)];
      const int o = FdOffsets::kCmdJoint0 + FdOffsets::kCmdJointSize * i;
      with_scales(n.kinds[static_cast<std::size_t>(i)], [&](auto jk) {
        constexpr const JointScales& s = scales_of(decltype(jk)::value);
        cmd.tau_ff[d] = get<std::int16_t>(f.data, o + 0, s.tau);
        cmd.q_des[d] = get<std::int32_t>(f.data, o + 2, s.fd_qdes);
        cmd.qd_des[d] = get<std::int16_t>(f.data, o + 6, s.qd);
        cmd.kp[d] = get<std::uint16_t>(f.data, o + 8, s.fd_kp);
        cmd.kd[d] = get<std::uint16_t>(f.data, o + 10, s.fd_kd);
      });
    }
    return 1u;
  }
  if (fid.k >= joints || is_fd(f) || f.len != 8) return reject(c);
  const Eigen::Index d = n.dofs[static_cast<std::size_t>(fid.k)];
  seq = f.data[0];
  cmd.marks = 0;  // classic CAN carries none (world_marks_problem refuses a scene that needs them)
  with_scales(n.kinds[static_cast<std::size_t>(fid.k)], [&](auto jk) {
    constexpr const JointScales& s = scales_of(decltype(jk)::value);
    cmd.tau_ff[d] = get<std::int16_t>(f.data, 1, s.tau);
    cmd.q_des[d] = get<std::int16_t>(f.data, 3, s.classic_qdes);
    cmd.qd_des[d] = get<std::int8_t>(f.data, 5, s.classic_qddes);
    cmd.kp[d] = get<std::uint8_t>(f.data, 6, s.classic_kp);
    cmd.kd[d] = get<std::uint8_t>(f.data, 7, s.classic_kd);
  });
  return 1u << fid.k;
}

// ---------------------------------------------------------------- state

unsigned state_parts(const BusLayout& layout, int node) {
  if (layout.kind == BusKind::kFd) return 1u;
  const int joints = static_cast<int>(layout.nodes[static_cast<std::size_t>(node)].dofs.size());
  return ((1u << joints) - 1u) | (1u << id::kTipFrame) | (1u << id::kTactileFrame);
}

void skin_from_stats(const SkinStats& st, int samples, double* out) {
  if (samples <= 0) return;
  const double cap = std::abs(st.peak);
  out[0] = st.peak;
  if (samples == 1) return;
  // One sample holds the peak. The other r take two values, u (k of them) and v, chosen to
  // keep the tick's sum and sum of squares: their mean mu and spread sd follow, and
  //   u = mu + sd sqrt((r - k) / k),  v = mu - sd sqrt(k / (r - k)).
  // k from r/2 outward, the first whose values stay within the peak's magnitude (a real
  // tick has one; the fields' rounding may leave none, and then the closest, clamped).
  // The u are spread evenly among the v: what varies within a tick is vibration.
  const int r = samples - 1;
  const double n = static_cast<double>(samples);
  const double mu = (n * st.mean - st.peak) / static_cast<double>(r);
  const double sq = n * (st.ac_rms * st.ac_rms + st.mean * st.mean) - st.peak * st.peak;
  const double var = sq / static_cast<double>(r) - mu * mu;
  const double sd = var > 0.0 ? std::sqrt(var) : 0.0;
  if (r == 1 || sd == 0.0) {
    for (int j = 1; j < samples; ++j) out[j] = std::clamp(mu, -cap, cap);
    return;
  }
  int best_k = r / 2;
  double best_u = 0.0, best_v = 0.0, best_worst = std::numeric_limits<double>::infinity();
  for (int step = 0; step < r; ++step) {
    const int k = r / 2 + ((step & 1) ? (step + 1) / 2 : -(step / 2));
    if (k < 1 || k > r - 1) continue;
    const double u = mu + sd * std::sqrt(static_cast<double>(r - k) / k);
    const double v = mu - sd * std::sqrt(static_cast<double>(k) / (r - k));
    const double worst = std::max(std::abs(u), std::abs(v));
    if (worst < best_worst) {
      best_k = k;
      best_u = u;
      best_v = v;
      best_worst = worst;
    }
    if (worst <= cap) break;
  }
  for (int j = 0; j < r; ++j) {
    const bool is_u = ((j + 1) * best_k) / r > (j * best_k) / r;
    out[1 + j] = std::clamp(is_u ? best_u : best_v, -cap, cap);
  }
}

int encode_state(const BusLayout& layout, int node, const control::SensorFrame& frame, std::uint8_t seq,
                 std::uint8_t echo, NodeState state, canfd_frame* out, CodecCounters& c) {
  const NodeLayout& n = layout.nodes[static_cast<std::size_t>(node)];
  const int joints = static_cast<int>(n.dofs.size());
  const int finger = n.finger;
  SkinStats skin;
  skin_stats(frame, finger, skin);
  const double stress = finger < frame.stress_rate.size() ? frame.stress_rate[finger] : 0.0;
  const bool tip = finger < frame.tip_force.cols();
  if (layout.kind == BusKind::kFd) {
    canfd_frame& f = out[0];
    clear(f, id::state(node), layout.state_len(node), true);
    f.data[0] = seq;
    f.data[1] = static_cast<std::uint8_t>(state);
    f.data[2] = static_cast<std::uint8_t>(joints | (n.skin_on_bus << 4));
    f.data[3] = echo;
    const auto us = static_cast<std::uint64_t>(frame.stamp.count() / 1000);
    store<std::uint32_t>(f.data + 4, static_cast<std::uint32_t>(us));
    for (int a = 0; a < 3; ++a) put<std::int16_t>(f.data, 8 + 2 * a, tip ? frame.tip_force(a, finger) : 0.0, scale::kForce, c);
    put<std::int16_t>(f.data, 14, stress, scale::kStressRate, c);
    put<std::uint16_t>(f.data, 16, skin.ac_rms, scale::kSkin, c);
    put<std::int16_t>(f.data, 18, skin.peak, scale::kSkin, c);
    for (int i = 0; i < joints; ++i) {
      const Eigen::Index d = n.dofs[static_cast<std::size_t>(i)];
      const int o = FdOffsets::kStateJoint0 + FdOffsets::kStateJointSize * i;
      with_scales(n.kinds[static_cast<std::size_t>(i)], [&](auto jk) {
        constexpr const JointScales& s = scales_of(decltype(jk)::value);
        put<std::int32_t>(f.data, o + 0, frame.q[d], s.fd_q, c);
        put<std::int16_t>(f.data, o + 4, frame.qd[d], s.qd, c);
        put<std::int16_t>(f.data, o + 6, frame.tau[d], s.tau, c);
      });
    }
    const int s0 = FdOffsets::state_samples_at(joints);
    for (int k = 0; k < n.skin_on_bus; ++k)
      put<std::int16_t>(f.data, s0 + 2 * k, frame.skin_accel(finger, k), scale::kSkin, c);
    if (n.skin_on_bus == 0) put<std::int16_t>(f.data, s0, skin.mean, scale::kSkin, c);
    return 1;
  }
  for (int i = 0; i < joints; ++i) {
    const Eigen::Index d = n.dofs[static_cast<std::size_t>(i)];
    canfd_frame& f = out[i];
    clear(f, id::state(node, i), 8, false);
    f.data[0] = seq;
    with_scales(n.kinds[static_cast<std::size_t>(i)], [&](auto jk) {
      constexpr const JointScales& s = scales_of(decltype(jk)::value);
      put<std::int16_t>(f.data, 1, frame.q[d], s.classic_q, c);
      put<std::int16_t>(f.data, 3, frame.qd[d], s.qd, c);
      put<std::int16_t>(f.data, 5, frame.tau[d], s.tau, c);
    });
    f.data[7] = static_cast<std::uint8_t>(state);
  }
  canfd_frame& t = out[joints];
  clear(t, id::state(node, id::kTipFrame), 8, false);
  t.data[0] = seq;
  for (int a = 0; a < 3; ++a) put<std::int16_t>(t.data, 1 + 2 * a, tip ? frame.tip_force(a, finger) : 0.0, scale::kForce, c);
  t.data[7] = echo;
  canfd_frame& s = out[joints + 1];
  clear(s, id::state(node, id::kTactileFrame), 8, false);
  s.data[0] = seq;
  put_skin_ac_mean(s.data + 1, skin.ac_rms, skin.mean, c);
  put<std::int16_t>(s.data, 4, skin.peak, scale::kSkin, c);
  put<std::int16_t>(s.data, 6, stress, scale::kStressRate, c);
  return joints + 2;
}

unsigned decode_state(const BusLayout& layout, const canfd_frame& f, control::SensorFrame& frame, StateMeta& meta,
                      CodecCounters& c) {
  const FrameId fid = classify(f);
  if (fid.kind != FrameKind::kState || !data_frame(f) || fid.node >= layout.node_count()) return reject(c);
  const NodeLayout& n = layout.nodes[static_cast<std::size_t>(fid.node)];
  const int joints = static_cast<int>(n.dofs.size());
  const int finger = n.finger;
  if (frame.q.size() != layout.dof || frame.qd.size() != layout.dof || frame.tau.size() != layout.dof ||
      frame.tip_force.cols() <= finger || frame.stress_rate.size() <= finger || frame.skin_accel.rows() <= finger ||
      frame.skin_accel.cols() != layout.skin_samples)
    return reject(c);
  const int samples = static_cast<int>(frame.skin_accel.cols());
  if (layout.kind == BusKind::kFd) {
    if (fid.k != 0 || !is_fd(f) || f.len != layout.state_len(fid.node) || f.data[1] > 3 ||
        f.data[2] != (joints | (n.skin_on_bus << 4)))
      return reject(c);
    meta.seq = f.data[0];
    meta.node_state = static_cast<NodeState>(f.data[1]);
    meta.echo = f.data[3];
    meta.has_state = meta.has_echo = true;
    frame.stamp = std::chrono::nanoseconds(static_cast<std::int64_t>(load<std::uint32_t>(f.data + 4)) * 1000);
    for (int a = 0; a < 3; ++a) frame.tip_force(a, finger) = get<std::int16_t>(f.data, 8 + 2 * a, scale::kForce);
    frame.stress_rate[finger] = get<std::int16_t>(f.data, 14, scale::kStressRate);
    for (int i = 0; i < joints; ++i) {
      const Eigen::Index d = n.dofs[static_cast<std::size_t>(i)];
      const int o = FdOffsets::kStateJoint0 + FdOffsets::kStateJointSize * i;
      with_scales(n.kinds[static_cast<std::size_t>(i)], [&](auto jk) {
        constexpr const JointScales& s = scales_of(decltype(jk)::value);
        frame.q[d] = get<std::int32_t>(f.data, o + 0, s.fd_q);
        frame.qd[d] = get<std::int16_t>(f.data, o + 4, s.qd);
        frame.tau[d] = get<std::int16_t>(f.data, o + 6, s.tau);
      });
    }
    if (n.skin_on_bus == samples) {
      const int s0 = FdOffsets::state_samples_at(joints);
      for (int k = 0; k < samples; ++k) frame.skin_accel(finger, k) = get<std::int16_t>(f.data, s0 + 2 * k, scale::kSkin);
    } else {
      double buf[64];
      const int m = std::min(samples, 64);
      const SkinStats st{get<std::int16_t>(f.data, FdOffsets::state_samples_at(joints), scale::kSkin),
                         get<std::uint16_t>(f.data, 16, scale::kSkin), get<std::int16_t>(f.data, 18, scale::kSkin)};
      skin_from_stats(st, m, buf);
      for (int k = 0; k < samples; ++k) frame.skin_accel(finger, k) = k < m ? buf[k] : 0.0;
    }
    return 1u;
  }
  if (is_fd(f) || f.len != 8) return reject(c);
  if (fid.k < joints) {
    if (f.data[7] > 3) return reject(c);
    const Eigen::Index d = n.dofs[static_cast<std::size_t>(fid.k)];
    meta.seq = f.data[0];
    meta.node_state = static_cast<NodeState>(f.data[7]);
    meta.has_state = true;
    with_scales(n.kinds[static_cast<std::size_t>(fid.k)], [&](auto jk) {
      constexpr const JointScales& s = scales_of(decltype(jk)::value);
      frame.q[d] = get<std::int16_t>(f.data, 1, s.classic_q);
      frame.qd[d] = get<std::int16_t>(f.data, 3, s.qd);
      frame.tau[d] = get<std::int16_t>(f.data, 5, s.tau);
    });
    return 1u << fid.k;
  }
  if (fid.k == id::kTipFrame) {
    meta.seq = f.data[0];
    meta.echo = f.data[7];
    meta.has_echo = true;
    for (int a = 0; a < 3; ++a) frame.tip_force(a, finger) = get<std::int16_t>(f.data, 1 + 2 * a, scale::kForce);
    return 1u << fid.k;
  }
  if (fid.k == id::kTactileFrame) {
    meta.seq = f.data[0];
    double buf[64];
    const int m = std::min(samples, 64);
    SkinStats st;
    get_skin_ac_mean(f.data + 1, st.ac_rms, st.mean);
    st.peak = get<std::int16_t>(f.data, 4, scale::kSkin);
    skin_from_stats(st, m, buf);
    for (int k = 0; k < samples; ++k) frame.skin_accel(finger, k) = k < m ? buf[k] : 0.0;
    frame.stress_rate[finger] = get<std::int16_t>(f.data, 6, scale::kStressRate);
    return 1u << fid.k;
  }
  return reject(c);
}

can_frame to_classic(const canfd_frame& f) {
  can_frame out;
  std::memset(&out, 0, sizeof out);
  out.can_id = f.can_id;
  out.len = static_cast<std::uint8_t>(std::min<int>(f.len, CAN_MAX_DLEN));
  std::memcpy(out.data, f.data, out.len);
  return out;
}

canfd_frame from_classic(const can_frame& f) {
  canfd_frame out;
  std::memset(&out, 0, sizeof out);
  out.can_id = f.can_id;
  out.len = static_cast<std::uint8_t>(std::min<int>(f.len, CAN_MAX_DLEN));
  std::memcpy(out.data, f.data, out.len);
  return out;
}

}  // namespace dexphase::bridge::can
