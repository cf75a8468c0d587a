// Where and how the DDS bridge talks: domain, naming, topic prefix, Cyclone configuration,
// QoS timing. Topics (docs/hil.md): <prefix>/hand_state, <prefix>/hand_command,
// <prefix>/hello, <prefix>/session, <prefix>/events, <prefix>/heartbeat; with ROS 2 naming
// rt/<namespace>/hand_state and so on, of the types dexphase_msgs::msg::dds_::HandState_ ...
#pragma once

#include <chrono>
#include <string>
#include <vector>

namespace dexphase::bridge::dds {

// How topics and types are named on the wire (docs/hil.md, "ROS 2"):
// kDexphase: topics <prefix>/NAME, types dexphase::msg::NAME (Hello keyed by role);
// kRos2: ROS 2's mapping of the topic /<namespace>/NAME and the message type
// dexphase_msgs/msg/NAME: DDS topics rt/<namespace>/NAME, types
// dexphase_msgs::msg::dds_::NAME_, every type keyless, the streams with ROS 2's sensor-data
// QoS (best effort, volatile, keep-last 5). The samples' bytes are the same.
enum class Naming { kDexphase, kRos2 };

struct DdsOptions {
  int domain = 0;
  Naming naming = Naming::kDexphase;
  std::string prefix = "dexphase/hand";     // kDexphase
  std::string ros_namespace = "dexphase";   // kRos2: the ROS 2 namespace, without the leading '/'
  // Cyclone configuration: XML text or a file:// URI. Empty: the CYCLONEDDS_URI
  // environment variable when set, otherwise the shipped loopback configuration
  // (loopback_config(): no traffic leaves the machine).
  std::string config;
  // DDS Security (docs/hil.md, "Deployment with DDS Security"): the directory of this
  // participant's identity, holding the files of security_files(); set on the participant
  // through QoS properties, so it works with any configuration. Empty: off (a Cyclone
  // configuration with a <Security> section still applies).
  std::string security_dir;
  // (The state and command streams carry no deadline QoS: Cyclone 0.10 wakes its
  // timed-event thread for every sample of a stream with a deadline, docs/hil.md. The
  // sessions' watchdogs, state / command timeout, judge staleness from arrival times.)
  // the deadline of the 10 Hz heartbeat topic: a side whose heartbeats stop (or come
  // late) for this long is seen lost (peer_alive() false). No writer has a finite
  // liveliness lease (docs/hil.md: Cyclone renews it per received message).
  std::chrono::nanoseconds liveliness_lease = std::chrono::milliseconds(250);
  std::chrono::nanoseconds activation_timeout = std::chrono::seconds(3);
  // SCHED_FIFO priority of Cyclone's threads (receive, delivery, timed events, gc) and of
  // the bridge's heartbeat sender. -1 (auto): when the thread creating the endpoints runs
  // SCHED_FIFO/SCHED_RR at priority p (e.g. after --realtime), p - 1, so the real-time
  // loop preempts them and they preempt everything else; otherwise as created. 0: as
  // created (they inherit the creator's scheduling).
  int thread_priority = -1;
};

// One file of a security directory: its fixed name, the Cyclone QoS property it is given
// to, and what it must hold.
struct SecurityFile {
  const char* name;
  const char* property;
  const char* what;
};
// identity_ca.pem, permissions_ca.pem, governance.p7s, permissions.p7s, cert.pem, key.pem
const std::vector<SecurityFile>& security_files();
// Empty when options.security_dir is empty or every file in it is there, readable and of
// the expected form; otherwise "PATH: error: SOURCE: what is wrong; expected what"
// (`source` names where the directory came from, e.g. "--security").
std::string security_problem(const DdsOptions& options, const std::string& source = "security_dir");

// The priority `options.thread_priority` resolves to on the calling thread (0: none).
int effective_thread_priority(const DdsOptions& options);

// Empty when `ns` is a valid ROS 2 namespace for kRos2 (tokens of letters, digits and '_'
// separated by '/', each starting with a letter or '_', no "__", no leading or trailing '/'
// once a leading '/' is dropped); otherwise what is wrong.
std::string ros_namespace_problem(const std::string& ns);

// The DDS topic name of topic `name` ("hand_state", ...) under `options`' naming.
std::string topic_name(const DdsOptions& options, const std::string& name);

// bridge/dds/cyclonedds-loopback.xml, compiled in.
const char* loopback_config();

}  // namespace dexphase::bridge::dds
