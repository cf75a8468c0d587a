// The two namings of the bridge's topics and types (DdsOptions::naming, docs/hil.md "ROS 2"):
// the topic names, the namespace check, and the proof that the ROS 2 types
// (idl/dexphase_msgs.idl) lay out exactly as the bridge's own (idl/dexphase_hand.idl), so
// that the codecs' C structs are written and read through either type's descriptor.
#include <algorithm>
#include <cstddef>
#include <string>

#include "dexphase/bridge/dds/dds_options.hpp"
#include "dexphase_hand.h"
#include "dexphase_msgs.h"

namespace dexphase::bridge::dds {
namespace {

#define DEXPHASE_SAME_MEMBER(T, m, rm)                                                     \
  static_assert(offsetof(dexphase_msg_##T, m) == offsetof(dexphase_msgs_msg_dds__##T##_, rm) && \
                    sizeof(dexphase_msg_##T::m) == sizeof(dexphase_msgs_msg_dds__##T##_::rm), \
                #T "." #m ": the ROS 2 type's member differs from dexphase::msg's")
#define DEXPHASE_SAME_SIZE(T)                                                              \
  static_assert(sizeof(dexphase_msg_##T) == sizeof(dexphase_msgs_msg_dds__##T##_), \
                #T ": the ROS 2 type's size differs from dexphase::msg's")

DEXPHASE_SAME_SIZE(HandState);
DEXPHASE_SAME_MEMBER(HandState, stamp_ns, stamp_ns);
DEXPHASE_SAME_MEMBER(HandState, frame_seq, frame_seq);
DEXPHASE_SAME_MEMBER(HandState, command_seq, command_seq);
DEXPHASE_SAME_MEMBER(HandState, session_id, session_id);
DEXPHASE_SAME_MEMBER(HandState, state, state);
DEXPHASE_SAME_MEMBER(HandState, dof, dof);
DEXPHASE_SAME_MEMBER(HandState, fingers, fingers);
DEXPHASE_SAME_MEMBER(HandState, skin_per_tick, skin_per_tick);
DEXPHASE_SAME_MEMBER(HandState, q, q);
DEXPHASE_SAME_MEMBER(HandState, qd, qd);
DEXPHASE_SAME_MEMBER(HandState, tau, tau);
DEXPHASE_SAME_MEMBER(HandState, tip_force, tip_force);
DEXPHASE_SAME_MEMBER(HandState, skin_accel, skin_accel);
DEXPHASE_SAME_MEMBER(HandState, stress_rate, stress_rate);

DEXPHASE_SAME_SIZE(HandCommand);
DEXPHASE_SAME_MEMBER(HandCommand, stamp_ns, stamp_ns);
DEXPHASE_SAME_MEMBER(HandCommand, sequence_number, sequence_number);
DEXPHASE_SAME_MEMBER(HandCommand, session_id, session_id);
DEXPHASE_SAME_MEMBER(HandCommand, dof, dof);
DEXPHASE_SAME_MEMBER(HandCommand, tau_ff, tau_ff);
DEXPHASE_SAME_MEMBER(HandCommand, q_des, q_des);
DEXPHASE_SAME_MEMBER(HandCommand, qd_des, qd_des);
DEXPHASE_SAME_MEMBER(HandCommand, kp, kp);
DEXPHASE_SAME_MEMBER(HandCommand, kd, kd);
DEXPHASE_SAME_MEMBER(HandCommand, marks, marks);

DEXPHASE_SAME_SIZE(Hello);
DEXPHASE_SAME_MEMBER(Hello, role, role);
DEXPHASE_SAME_MEMBER(Hello, session_id, session_id);
DEXPHASE_SAME_MEMBER(Hello, nonce, nonce);
DEXPHASE_SAME_MEMBER(Hello, peer_nonce, peer_nonce);
DEXPHASE_SAME_MEMBER(Hello, protocol_version, protocol_version);
DEXPHASE_SAME_MEMBER(Hello, name, name);
DEXPHASE_SAME_MEMBER(Hello, hand_name, hand_name);
DEXPHASE_SAME_MEMBER(Hello, hand_model_hash, hand_model_hash);
DEXPHASE_SAME_MEMBER(Hello, joint_count, joint_count);
DEXPHASE_SAME_MEMBER(Hello, joint_names, joint_names);
DEXPHASE_SAME_MEMBER(Hello, control_rate_hz, control_rate_hz);
DEXPHASE_SAME_MEMBER(Hello, dof, dof);
DEXPHASE_SAME_MEMBER(Hello, fingers, fingers);
DEXPHASE_SAME_MEMBER(Hello, skin_per_tick, skin_per_tick);

DEXPHASE_SAME_SIZE(Session);
DEXPHASE_SAME_MEMBER(Session, kind, kind);
DEXPHASE_SAME_MEMBER(Session, from, from_role);
DEXPHASE_SAME_MEMBER(Session, session_id, session_id);
DEXPHASE_SAME_MEMBER(Session, reason, reason);

DEXPHASE_SAME_SIZE(Event);
DEXPHASE_SAME_MEMBER(Event, session_id, session_id);
DEXPHASE_SAME_MEMBER(Event, t_ns, t_ns);
DEXPHASE_SAME_MEMBER(Event, kind, kind);
DEXPHASE_SAME_MEMBER(Event, event_name, event_name);
DEXPHASE_SAME_MEMBER(Event, phase_name, phase_name);
DEXPHASE_SAME_MEMBER(Event, to_name, to_name);
DEXPHASE_SAME_MEMBER(Event, confidence, confidence);
DEXPHASE_SAME_MEMBER(Event, value, value);
DEXPHASE_SAME_MEMBER(Event, limit, limit);
DEXPHASE_SAME_MEMBER(Event, constraint_name, constraint_name);
DEXPHASE_SAME_MEMBER(Event, hard, hard);
DEXPHASE_SAME_MEMBER(Event, reason, reason);

DEXPHASE_SAME_SIZE(Heartbeat);
DEXPHASE_SAME_MEMBER(Heartbeat, role, role);
DEXPHASE_SAME_MEMBER(Heartbeat, session_id, session_id);
DEXPHASE_SAME_MEMBER(Heartbeat, count, count);
DEXPHASE_SAME_MEMBER(Heartbeat, stamp_ns, stamp_ns);
DEXPHASE_SAME_MEMBER(Heartbeat, state, state);
DEXPHASE_SAME_MEMBER(Heartbeat, commands_refused, commands_refused);

#undef DEXPHASE_SAME_MEMBER
#undef DEXPHASE_SAME_SIZE

bool token_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
}

std::string strip_slash(const std::string& ns) { return !ns.empty() && ns.front() == '/' ? ns.substr(1) : ns; }

}  // namespace

std::string ros_namespace_problem(const std::string& given) {
  const std::string ns = strip_slash(given);
  if (ns.empty()) return "expected a namespace such as lab/hand1 (the root namespace is not used)";
  if (ns.back() == '/') return "ends with '/'";
  if (ns.find("__") != std::string::npos) return "holds \"__\" (ROS 2 reserves it)";
  std::size_t start = 0;
  while (start <= ns.size()) {
    const std::size_t end = std::min(ns.find('/', start), ns.size());
    const std::string token = ns.substr(start, end - start);
    if (token.empty()) return "holds an empty token (\"//\")";
    if (token[0] >= '0' && token[0] <= '9') return "token \"" + token + "\" starts with a digit";
    for (char c : token)
      if (!token_char(c))
        return std::string("holds '") + c + "' (a ROS 2 name holds letters, digits, '_' and '/' only)";
    start = end + 1;
  }
  return {};
}

std::string topic_name(const DdsOptions& options, const std::string& name) {
  if (options.naming == Naming::kRos2) return "rt/" + strip_slash(options.ros_namespace) + "/" + name;
  return options.prefix + "/" + name;
}

}  // namespace dexphase::bridge::dds
