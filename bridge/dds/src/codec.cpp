#include "dexphase/bridge/dds/codec.hpp"

#include <algorithm>
#include <cstring>

#include "dexphase/control/core/action_phase.hpp"
#include "dexphase/control/core/task.hpp"

namespace dexphase::bridge::dds {

namespace {

constexpr int kMaxDof = dexphase_msg_MAX_DOF;
constexpr int kMaxFingers = dexphase_msg_MAX_FINGERS;
constexpr int kMaxSkin = dexphase_msg_MAX_SKIN;

// the IDL writes its array bounds out (idl/dexphase_hand.idl): they must be its constants
template <class T, std::size_t N>
constexpr std::size_t count_of(const T (&)[N]) {
  return N;
}
#define DEXPHASE_BOUND(T, m, bound)                                                              \
  static_assert(count_of(dexphase_msg_##T{}.m) == static_cast<std::size_t>(dexphase_msg_##bound), \
                #T "." #m ": its array bound is not " #bound " (idl/dexphase_hand.idl)")
DEXPHASE_BOUND(HandState, q, MAX_DOF);
DEXPHASE_BOUND(HandState, qd, MAX_DOF);
DEXPHASE_BOUND(HandState, tau, MAX_DOF);
DEXPHASE_BOUND(HandState, tip_force, MAX_TIP_FORCE);
DEXPHASE_BOUND(HandState, skin_accel, MAX_SKIN);
DEXPHASE_BOUND(HandState, stress_rate, MAX_FINGERS);
DEXPHASE_BOUND(HandCommand, tau_ff, MAX_DOF);
DEXPHASE_BOUND(HandCommand, q_des, MAX_DOF);
DEXPHASE_BOUND(HandCommand, qd_des, MAX_DOF);
DEXPHASE_BOUND(HandCommand, kp, MAX_DOF);
DEXPHASE_BOUND(HandCommand, kd, MAX_DOF);
DEXPHASE_BOUND(Hello, joint_names, MAX_DOF);
#undef DEXPHASE_BOUND
static_assert(dexphase_msg_MAX_TIP_FORCE == 3 * dexphase_msg_MAX_FINGERS, "a force of 3 components per finger");

// copy into a bounded string; false when it did not fit (truncated)
template <std::size_t N>
bool copy_string(char (&dst)[N], const std::string& src) {
  const std::size_t n = std::min(src.size(), N - 1);
  std::memcpy(dst, src.data(), n);
  dst[n] = '\0';
  return src.size() <= N - 1;
}

template <std::size_t N>
bool copy_cstring(char (&dst)[N], const char* src) {
  std::size_t i = 0;
  for (; src && src[i] && i < N - 1; ++i) dst[i] = src[i];
  dst[i] = '\0';
  return !src || src[i] == '\0';
}

// `prefix` then `src`, cut to fit (no allocation)
template <std::size_t N>
void copy_prefixed(char (&dst)[N], const char* prefix, const char* src) {
  std::size_t i = 0;
  for (; prefix[i] && i < N - 1; ++i) dst[i] = prefix[i];
  for (std::size_t k = 0; src && src[k] && i < N - 1; ++k, ++i) dst[i] = src[k];
  dst[i] = '\0';
}

template <std::size_t N>
std::string to_string(const char (&src)[N]) {
  return std::string(src, strnlen(src, N));
}

}  // namespace

std::uint8_t encode_hand_state(control::HandState s) {
  switch (s) {
    case control::HandState::kInactive: return 0;
    case control::HandState::kActive: return 1;
    case control::HandState::kStopping: return 2;
    case control::HandState::kFault: return 3;
  }
  return 3;
}

control::HandState decode_hand_state(std::uint8_t v) {
  switch (v) {
    case 0: return control::HandState::kInactive;
    case 1: return control::HandState::kActive;
    case 2: return control::HandState::kStopping;
    default: return control::HandState::kFault;
  }
}

bool encode_state(const control::SensorFrame& f, const StateMeta& meta, dexphase_msg_HandState& out) {
  const int dof = static_cast<int>(f.q.size());
  const int fingers = static_cast<int>(f.tip_force.cols());
  const int skin = static_cast<int>(f.skin_accel.cols());
  if (dof > kMaxDof || fingers > kMaxFingers || fingers * skin > kMaxSkin || f.qd.size() != dof ||
      f.tau.size() != dof || f.stress_rate.size() != fingers || f.skin_accel.rows() != fingers)
    return false;
  out.stamp_ns = f.stamp.count();
  out.frame_seq = f.sequence;
  out.command_seq = meta.command_sequence;
  out.session_id = meta.session_id;
  out.state = encode_hand_state(meta.state);
  out.dof = static_cast<std::uint16_t>(dof);
  out.fingers = static_cast<std::uint16_t>(fingers);
  out.skin_per_tick = static_cast<std::uint16_t>(skin);
  for (int i = 0; i < dof; ++i) {
    out.q[i] = f.q[i];
    out.qd[i] = f.qd[i];
    out.tau[i] = f.tau[i];
  }
  for (int k = 0; k < fingers; ++k) {
    for (int a = 0; a < 3; ++a) out.tip_force[3 * k + a] = f.tip_force(a, k);
    for (int j = 0; j < skin; ++j) out.skin_accel[k * skin + j] = f.skin_accel(k, j);
    out.stress_rate[k] = f.stress_rate[k];
  }
  return true;
}

bool decode_state(const dexphase_msg_HandState& m, control::SensorFrame& out, StateMeta& meta) {
  const int dof = m.dof, fingers = m.fingers, skin = m.skin_per_tick;
  if (dof > kMaxDof || fingers > kMaxFingers || fingers * skin > kMaxSkin) return false;
  if (out.q.size() != dof || out.qd.size() != dof || out.tau.size() != dof || out.tip_force.cols() != fingers ||
      out.skin_accel.rows() != fingers || out.skin_accel.cols() != skin || out.stress_rate.size() != fingers)
    return false;
  out.stamp = std::chrono::nanoseconds(m.stamp_ns);
  out.sequence = m.frame_seq;
  for (int i = 0; i < dof; ++i) {
    out.q[i] = m.q[i];
    out.qd[i] = m.qd[i];
    out.tau[i] = m.tau[i];
  }
  for (int k = 0; k < fingers; ++k) {
    for (int a = 0; a < 3; ++a) out.tip_force(a, k) = m.tip_force[3 * k + a];
    for (int j = 0; j < skin; ++j) out.skin_accel(k, j) = m.skin_accel[k * skin + j];
    out.stress_rate[k] = m.stress_rate[k];
  }
  meta.command_sequence = m.command_seq;
  meta.session_id = m.session_id;
  meta.state = decode_hand_state(m.state);
  return true;
}

bool encode_command(const control::HandCommand& c, std::uint64_t session_id, dexphase_msg_HandCommand& out) {
  const int dof = static_cast<int>(c.tau_ff.size());
  if (dof > kMaxDof || c.q_des.size() != dof || c.qd_des.size() != dof || c.kp.size() != dof || c.kd.size() != dof)
    return false;
  out.stamp_ns = c.stamp.count();
  out.sequence_number = c.sequence;
  out.marks = c.marks;
  out.session_id = session_id;
  out.dof = static_cast<std::uint16_t>(dof);
  for (int i = 0; i < dof; ++i) {
    out.tau_ff[i] = c.tau_ff[i];
    out.q_des[i] = c.q_des[i];
    out.qd_des[i] = c.qd_des[i];
    out.kp[i] = c.kp[i];
    out.kd[i] = c.kd[i];
  }
  return true;
}

bool decode_command(const dexphase_msg_HandCommand& m, control::HandCommand& out, std::uint64_t& session_id) {
  const int dof = m.dof;
  if (dof > kMaxDof || out.tau_ff.size() != dof || out.q_des.size() != dof || out.qd_des.size() != dof ||
      out.kp.size() != dof || out.kd.size() != dof)
    return false;
  out.stamp = std::chrono::nanoseconds(m.stamp_ns);
  out.sequence = m.sequence_number;
  out.marks = m.marks;
  for (int i = 0; i < dof; ++i) {
    out.tau_ff[i] = m.tau_ff[i];
    out.q_des[i] = m.q_des[i];
    out.qd_des[i] = m.qd_des[i];
    out.kp[i] = m.kp[i];
    out.kd[i] = m.kd[i];
  }
  session_id = m.session_id;
  return true;
}

void encode_event(const control::Record& r, const control::Task* task, std::uint64_t session_id,
                  dexphase_msg_Event& out, const char* safe_reason) {
  out.session_id = session_id;
  out.t_ns = r.t.count();
  out.kind = static_cast<std::uint8_t>(r.kind);
  out.confidence = r.confidence;
  out.value = r.value;
  out.limit = r.limit;
  out.hard = r.hard;
  out.event_name[0] = out.phase_name[0] = out.to_name[0] = out.constraint_name[0] = '\0';
  copy_cstring(out.reason, r.kind == control::RecordKind::kSafePhase ? safe_reason : nullptr);
  if (!task) return;
  const auto& phases = task->phases();
  if (r.event >= 0 && r.event < static_cast<int>(task->event_names().size()))
    copy_cstring(out.event_name, task->event_name(r.event).c_str());
  if (r.phase >= 0 && r.phase < static_cast<int>(phases.size()))
    copy_cstring(out.phase_name, phases[static_cast<std::size_t>(r.phase)]->name().c_str());
  if (r.phase_to >= 0 && r.phase_to < static_cast<int>(phases.size()))
    copy_cstring(out.to_name, phases[static_cast<std::size_t>(r.phase_to)]->name().c_str());
  else if (r.outcome >= 0 && r.outcome < static_cast<int>(task->outcome_names().size())) {
    // a commit into an outcome as events.jsonl writes it ("outcome:NAME": a phase may be
    // called as an outcome is); the task's end carries the outcome's name
    if (r.kind == control::RecordKind::kCommit)
      copy_prefixed(out.to_name, "outcome:", task->outcome_name(r.outcome).c_str());
    else
      copy_cstring(out.to_name, task->outcome_name(r.outcome).c_str());
  }
  if (r.kind == control::RecordKind::kViolation && r.phase >= 0 && r.phase < static_cast<int>(phases.size())) {
    const auto* a = dynamic_cast<const control::ActionPhase*>(phases[static_cast<std::size_t>(r.phase)].get());
    if (a && r.constraint >= 0 && r.constraint < static_cast<int>(a->constraints().size()))
      copy_cstring(out.constraint_name, a->constraints()[static_cast<std::size_t>(r.constraint)].name().c_str());
  }
}

EventSample decode_event(const dexphase_msg_Event& m) {
  EventSample e;
  e.session_id = m.session_id;
  e.t = std::chrono::nanoseconds(m.t_ns);
  e.kind_known = m.kind <= static_cast<std::uint8_t>(control::RecordKind::kAlertCancel);  // the last kind
  if (e.kind_known) e.kind = static_cast<control::RecordKind>(m.kind);
  e.event = to_string(m.event_name);
  e.phase = to_string(m.phase_name);
  e.to = to_string(m.to_name);
  e.constraint = to_string(m.constraint_name);
  e.reason = to_string(m.reason);
  e.confidence = m.confidence;
  e.value = m.value;
  e.limit = m.limit;
  e.hard = m.hard;
  return e;
}

bool encode_hello(const hil::Hello& h, dexphase_msg_Hello& out) {
  std::memset(&out, 0, sizeof out);
  bool ok = true;
  out.role = h.role == hil::Role::kController ? 0 : 1;
  out.session_id = h.session_id;
  out.nonce = h.nonce;
  out.peer_nonce = h.peer_nonce;
  out.protocol_version = h.protocol_version;
  copy_string(out.name, h.name);
  ok &= copy_string(out.hand_name, h.hand_name);
  ok &= copy_string(out.hand_model_hash, h.hand_model_hash);
  if (h.joint_names.size() > static_cast<std::size_t>(kMaxDof)) ok = false;
  const std::size_t n = std::min(h.joint_names.size(), static_cast<std::size_t>(kMaxDof));
  out.joint_count = static_cast<std::uint16_t>(n);
  for (std::size_t i = 0; i < n; ++i) ok &= copy_string(out.joint_names[i], h.joint_names[i]);
  out.control_rate_hz = h.control_rate_hz;
  out.dof = static_cast<std::uint16_t>(h.layout.dof);
  out.fingers = static_cast<std::uint16_t>(h.layout.fingers);
  out.skin_per_tick = static_cast<std::uint16_t>(h.layout.skin_samples_per_tick);
  return ok;
}

hil::Hello decode_hello(const dexphase_msg_Hello& m) {
  hil::Hello h;
  h.role = m.role == 0 ? hil::Role::kController : hil::Role::kPlant;
  h.session_id = m.session_id;
  h.nonce = m.nonce;
  h.peer_nonce = m.peer_nonce;
  h.protocol_version = m.protocol_version;
  h.name = to_string(m.name);
  h.hand_name = to_string(m.hand_name);
  h.hand_model_hash = to_string(m.hand_model_hash);
  const int n = std::min<int>(m.joint_count, kMaxDof);
  for (int i = 0; i < n; ++i) h.joint_names.push_back(to_string(m.joint_names[i]));
  h.control_rate_hz = m.control_rate_hz;
  h.layout.dof = m.dof;
  h.layout.fingers = m.fingers;
  h.layout.skin_samples_per_tick = m.skin_per_tick;
  return h;
}

void encode_session(const hil::SessionMessage& s, dexphase_msg_Session& out) {
  out.kind = static_cast<std::uint8_t>(s.kind);
  out.from = s.from == hil::Role::kController ? 0 : 1;
  out.session_id = s.session_id;
  copy_string(out.reason, s.reason);
}

hil::SessionMessage decode_session(const dexphase_msg_Session& m) {
  hil::SessionMessage s;
  s.kind = m.kind <= 3 ? static_cast<hil::SessionMessage::Kind>(m.kind) : hil::SessionMessage::Kind::kRefuse;
  s.from = m.from == 0 ? hil::Role::kController : hil::Role::kPlant;
  s.session_id = m.session_id;
  s.reason = to_string(m.reason);
  return s;
}

}  // namespace dexphase::bridge::dds
