#include "dexphase/control/command_guard.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <utility>

#include "dexphase/control/hand_model.hpp"

namespace dexphase::control {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

CommandVerdict refusal(CommandRefusal r, const char* field, int dof, double value, double limit = 0.0) {
  CommandVerdict v;
  v.reason = r;
  v.field = field;
  v.dof = dof;
  v.value = value;
  v.limit = limit;
  return v;
}

std::string number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

const char* to_string(CommandRefusal r) {
  switch (r) {
    case CommandRefusal::kNone: return "none";
    case CommandRefusal::kWrongSession: return "wrong_session";
    case CommandRefusal::kStaleSequence: return "stale_sequence";
    case CommandRefusal::kSizeMismatch: return "size_mismatch";
    case CommandRefusal::kNonFinite: return "non_finite";
    case CommandRefusal::kOutOfRange: return "out_of_range";
    case CommandRefusal::kWrongSender: return "wrong_sender";
  }
  return "?";
}

bool sequence_newer(std::uint64_t a, std::uint64_t b, int bits) {
  if (bits < 1) bits = 1;
  if (bits > 64) bits = 64;
  const std::uint64_t mask = bits == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << bits) - 1;
  const std::uint64_t half = std::uint64_t{1} << (bits - 1);
  const std::uint64_t d = (a - b) & mask;
  return d != 0 && d < half;
}

CommandLimits CommandLimits::unbounded(int dof) {
  CommandLimits l;
  l.effort.setConstant(dof, kInf);
  l.velocity.setConstant(dof, kInf);
  l.lower.setConstant(dof, -kInf);
  l.upper.setConstant(dof, kInf);
  return l;
}

CommandLimits CommandLimits::of(const HandModel& hand, double kp_max, double kd_max) {
  CommandLimits l = unbounded(hand.dof());
  l.kp_max = kp_max;
  l.kd_max = kd_max;
  for (int i = 0; i < hand.dof(); ++i) {
    const Joint& j = hand.dof_joint(i);
    if (j.effort_limit > 0) l.effort[i] = j.effort_limit;
    if (j.velocity_limit > 0) l.velocity[i] = j.velocity_limit;
    if (j.lower < j.upper) {
      l.lower[i] = j.lower;
      l.upper[i] = j.upper;
    }
  }
  return l;
}

CommandVerdict check_command_values(const HandCommand& c, const CommandLimits& l) {
  const Eigen::Index dof = l.effort.size();
  if (c.tau_ff.size() != dof || c.q_des.size() != dof || c.qd_des.size() != dof || c.kp.size() != dof ||
      c.kd.size() != dof || l.velocity.size() != dof || l.lower.size() != dof || l.upper.size() != dof)
    return refusal(CommandRefusal::kSizeMismatch, "size", -1, static_cast<double>(c.tau_ff.size()),
                   static_cast<double>(dof));
  // finiteness first, over every field: a NaN anywhere is named as such
  for (Eigen::Index i = 0; i < dof; ++i) {
    const int d = static_cast<int>(i);
    if (!std::isfinite(c.tau_ff[i])) return refusal(CommandRefusal::kNonFinite, "tau_ff", d, c.tau_ff[i]);
    if (!std::isfinite(c.q_des[i])) return refusal(CommandRefusal::kNonFinite, "q_des", d, c.q_des[i]);
    if (!std::isfinite(c.qd_des[i])) return refusal(CommandRefusal::kNonFinite, "qd_des", d, c.qd_des[i]);
    if (!std::isfinite(c.kp[i])) return refusal(CommandRefusal::kNonFinite, "kp", d, c.kp[i]);
    if (!std::isfinite(c.kd[i])) return refusal(CommandRefusal::kNonFinite, "kd", d, c.kd[i]);
  }
  for (Eigen::Index i = 0; i < dof; ++i) {
    const int d = static_cast<int>(i);
    if (std::abs(c.tau_ff[i]) > l.effort[i])
      return refusal(CommandRefusal::kOutOfRange, "tau_ff", d, c.tau_ff[i], l.effort[i]);
    if (c.kp[i] < 0.0) return refusal(CommandRefusal::kOutOfRange, "kp", d, c.kp[i], 0.0);
    if (c.kp[i] > l.kp_max) return refusal(CommandRefusal::kOutOfRange, "kp", d, c.kp[i], l.kp_max);
    if (c.kd[i] < 0.0) return refusal(CommandRefusal::kOutOfRange, "kd", d, c.kd[i], 0.0);
    if (c.kd[i] > l.kd_max) return refusal(CommandRefusal::kOutOfRange, "kd", d, c.kd[i], l.kd_max);
    if (c.kp[i] > 0.0 && c.q_des[i] < l.lower[i])
      return refusal(CommandRefusal::kOutOfRange, "q_des", d, c.q_des[i], l.lower[i]);
    if (c.kp[i] > 0.0 && c.q_des[i] > l.upper[i])
      return refusal(CommandRefusal::kOutOfRange, "q_des", d, c.q_des[i], l.upper[i]);
    if (c.kd[i] > 0.0 && std::abs(c.qd_des[i]) > l.velocity[i])
      return refusal(CommandRefusal::kOutOfRange, "qd_des", d, c.qd_des[i], l.velocity[i]);
  }
  return {};
}

bool saturate_command(HandCommand& c, const CommandLimits& l) {
  const Eigen::Index dof = l.effort.size();
  if (c.tau_ff.size() != dof || c.q_des.size() != dof || c.qd_des.size() != dof || c.kp.size() != dof ||
      c.kd.size() != dof)
    return false;
  bool clamped = false;
  const auto clamp = [&clamped](double& v, double lo, double hi) {
    if (v < lo) {
      v = lo;
      clamped = true;
    } else if (v > hi) {
      v = hi;
      clamped = true;
    }
  };
  for (Eigen::Index i = 0; i < dof; ++i) {
    clamp(c.tau_ff[i], -l.effort[i], l.effort[i]);
    clamp(c.kp[i], 0.0, l.kp_max);
    clamp(c.kd[i], 0.0, l.kd_max);
    if (c.kp[i] > 0.0) clamp(c.q_des[i], l.lower[i], l.upper[i]);
    if (c.kd[i] > 0.0) clamp(c.qd_des[i], -l.velocity[i], l.velocity[i]);
  }
  return clamped;
}

std::string describe(const CommandVerdict& v, const std::vector<std::string>& joint_names) {
  std::string s = to_string(v.reason);
  switch (v.reason) {
    case CommandRefusal::kNone: return s;
    case CommandRefusal::kWrongSession:
      return s + " (session " + std::to_string(v.got) + ", current " + std::to_string(v.expected) + ")";
    case CommandRefusal::kStaleSequence:
      return s + " (sequence " + std::to_string(v.got) + ", last applied " + std::to_string(v.expected) + ")";
    case CommandRefusal::kSizeMismatch:
      return s + " (" + number(v.value) + " joints, the hand has " + number(v.limit) + ")";
    case CommandRefusal::kWrongSender: return s + " (not from the session's controller)";
    default: break;
  }
  std::string joint = v.dof >= 0 && v.dof < static_cast<int>(joint_names.size())
                          ? joint_names[static_cast<std::size_t>(v.dof)]
                          : "dof " + std::to_string(v.dof);
  s += " (joint " + joint + " " + v.field + " " + number(v.value);
  if (v.reason == CommandRefusal::kOutOfRange) s += ", limit " + number(v.limit);
  return s + ")";
}

bool frame_finite(const SensorFrame& f, const char** field, int* index, double* value) {
  auto scan = [&](const char* name, const double* data, Eigen::Index n) {
    for (Eigen::Index i = 0; i < n; ++i)
      if (!std::isfinite(data[i])) {
        if (field) *field = name;
        if (index) *index = static_cast<int>(i);
        if (value) *value = data[i];
        return false;
      }
    return true;
  };
  return scan("q", f.q.data(), f.q.size()) && scan("qd", f.qd.data(), f.qd.size()) &&
         scan("tau", f.tau.data(), f.tau.size()) && scan("tip_force", f.tip_force.data(), f.tip_force.size()) &&
         scan("skin_accel", f.skin_accel.data(), f.skin_accel.size()) &&
         scan("stress_rate", f.stress_rate.data(), f.stress_rate.size());
}

CommandGuard::CommandGuard(CommandLimits limits, int sequence_bits)
    : limits_(std::move(limits)), bits_(sequence_bits) {}

void CommandGuard::start_session(std::uint64_t session_id) {
  session_ = session_id;
  have_last_ = false;
  last_seq_ = 0;
  consecutive_ = 0;
}

CommandVerdict CommandGuard::admit(const HandCommand& cmd, std::uint64_t session_id, int carried_dof) {
  CommandVerdict v;
  if (session_ == 0 || session_id != session_) {
    v = refusal(CommandRefusal::kWrongSession, "session", -1, 0.0);
    v.got = session_id;
    v.expected = session_;
  } else if (carried_dof >= 0 && carried_dof != limits_.dof()) {
    v = refusal(CommandRefusal::kSizeMismatch, "size", -1, carried_dof, limits_.dof());
  } else if (have_last_ && !sequence_newer(cmd.sequence, last_seq_, bits_)) {
    v = refusal(CommandRefusal::kStaleSequence, "sequence", -1, 0.0);
    v.got = cmd.sequence;
    v.expected = last_seq_;
  } else {
    v = check_command_values(cmd, limits_);
  }
  if (v.ok()) {
    have_last_ = true;
    last_seq_ = cmd.sequence;
    ++applied_;
    consecutive_ = 0;
  } else {
    ++counts_[static_cast<std::size_t>(v.reason)];
    ++refused_total_;
    ++consecutive_;
    last_ = v;
  }
  return v;
}

void CommandGuard::count_wrong_sender(std::uint64_t n) {
  counts_[static_cast<std::size_t>(CommandRefusal::kWrongSender)] += n;
  refused_total_ += n;
}

std::string CommandGuard::counts_json() const {
  std::string s;
  for (int r = 1; r < kCommandRefusalKinds; ++r) {
    if (!s.empty()) s += ",";
    s += "\"" + std::string(to_string(static_cast<CommandRefusal>(r))) + "\":" + std::to_string(counts_[static_cast<std::size_t>(r)]);
  }
  return s;
}

std::string CommandGuard::counts_text() const {
  if (refused_total_ == 0) return "none refused";
  std::string s;
  for (int r = 1; r < kCommandRefusalKinds; ++r) {
    const std::uint64_t n = counts_[static_cast<std::size_t>(r)];
    if (n == 0) continue;
    if (!s.empty()) s += ", ";
    s += std::string(to_string(static_cast<CommandRefusal>(r))) + " " + std::to_string(n);
  }
  return std::to_string(refused_total_) + " refused (" + s + ")";
}

}  // namespace dexphase::control
