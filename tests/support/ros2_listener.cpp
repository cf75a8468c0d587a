// A session's reader written as a ROS 2 node would see it, with plain Cyclone DDS and no
// part of dexphase: the types come from ros2/dexphase_msgs/msg/*.msg through ROS 2's
// mapping (tests/support/ros2_idl.py: dexphase_msgs::msg::dds_::NAME_, keyless), the topics
// are ROS 2's DDS names (rt/<namespace>/NAME), the QoS ROS 2's profiles: sensor data for
// hand_state (best effort, volatile, keep-last 5), reliable transient-local for the event
// records, session messages and Hellos (what rclcpp::QoS(...).reliable().transient_local()
// asks for).
//
// Usage: ros2_listener CONFIG.xml DOMAIN NAMESPACE SECONDS
// Prints one JSON object per line on stdout for every sample (hello, session, events,
// hand_state), and ends SECONDS after it started or 0.5 s after the controller's stop.
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "dds/dds.h"
#include "ros2_msgs.h"

namespace {

dds_entity_t ok(dds_entity_t e, const char* what) {
  if (e < 0) {
    std::fprintf(stderr, "ros2_listener: %s: %s\n", what, dds_strretcode(e));
    std::exit(1);
  }
  return e;
}

std::string quoted(const char* s) {
  std::string out = "\"";
  for (const char* p = s; *p; ++p) {
    if (*p == '"' || *p == '\\') out += '\\';
    out += *p;
  }
  return out + "\"";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: ros2_listener CONFIG.xml DOMAIN NAMESPACE SECONDS\n");
    return 2;
  }
  std::ifstream cf(argv[1]);
  std::stringstream xml;
  xml << cf.rdbuf();
  const auto domain = static_cast<dds_domainid_t>(std::atoi(argv[2]));
  const std::string ns = argv[3];
  const double seconds = std::atof(argv[4]);
  ok(dds_create_domain(domain, xml.str().c_str()), "dds_create_domain");
  const dds_entity_t pp = ok(dds_create_participant(domain, nullptr, nullptr), "dds_create_participant");

  auto topic = [&](const dds_topic_descriptor_t* d, const char* name) {
    const std::string full = "rt/" + ns + "/" + name;
    return ok(dds_create_topic(pp, d, full.c_str(), nullptr, nullptr), full.c_str());
  };
  // rclcpp::SensorDataQoS()
  dds_qos_t* sensor = dds_create_qos();
  dds_qset_reliability(sensor, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_durability(sensor, DDS_DURABILITY_VOLATILE);
  dds_qset_history(sensor, DDS_HISTORY_KEEP_LAST, 5);
  // rclcpp::QoS(rclcpp::KeepAll()).reliable().transient_local()
  dds_qos_t* latched = dds_create_qos();
  dds_qset_reliability(latched, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(latched, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(latched, DDS_HISTORY_KEEP_ALL, 0);

  const dds_entity_t state = ok(dds_create_reader(pp, topic(&dexphase_msgs_msg_dds__HandState__desc, "hand_state"),
                                                  sensor, nullptr), "reader hand_state");
  const dds_entity_t events = ok(dds_create_reader(pp, topic(&dexphase_msgs_msg_dds__Event__desc, "events"),
                                                   latched, nullptr), "reader events");
  const dds_entity_t session = ok(dds_create_reader(pp, topic(&dexphase_msgs_msg_dds__Session__desc, "session"),
                                                    latched, nullptr), "reader session");
  const dds_entity_t hello = ok(dds_create_reader(pp, topic(&dexphase_msgs_msg_dds__Hello__desc, "hello"),
                                                  latched, nullptr), "reader hello");
  dds_delete_qos(sensor);
  dds_delete_qos(latched);
  const dds_entity_t ws = ok(dds_create_waitset(pp), "waitset");
  for (dds_entity_t r : {state, events, session, hello})
    dds_waitset_attach(ws, dds_create_readcondition(r, DDS_ANY_STATE), 0);
  std::printf("{\"topic\":\"listening\"}\n");
  std::fflush(stdout);

  const dds_time_t start = dds_time();
  dds_time_t stop_at = start + static_cast<dds_time_t>(seconds * 1e9);
  bool stopped = false;
  while (dds_time() < stop_at) {
    dds_waitset_wait(ws, nullptr, 0, DDS_MSECS(20));
    dds_sample_info_t info;
    {
      dexphase_msgs_msg_dds__HandState_ m{};
      void* buf[1] = {&m};
      while (dds_take(state, buf, &info, 1, 1) > 0) {
        if (!info.valid_data) continue;
        std::printf("{\"topic\":\"hand_state\",\"session_id\":\"%016" PRIx64 "\",\"frame_seq\":%" PRIu64
                    ",\"state\":%u,\"dof\":%u,\"q\":[",
                    m.session_id, m.frame_seq, m.state, m.dof);
        for (unsigned i = 0; i < m.dof && i < 32; ++i) std::printf("%s%.17g", i ? "," : "", m.q[i]);
        std::printf("]}\n");
      }
    }
    {
      dexphase_msgs_msg_dds__Event_ m{};
      void* buf[1] = {&m};
      while (dds_take(events, buf, &info, 1, 1) > 0) {
        if (!info.valid_data) continue;
        std::printf("{\"topic\":\"events\",\"session_id\":\"%016" PRIx64 "\",\"t_ns\":%" PRId64
                    ",\"kind\":%u,\"event\":%s,\"phase\":%s,\"to\":%s,\"reason\":%s}\n",
                    m.session_id, m.t_ns, m.kind, quoted(m.event_name).c_str(), quoted(m.phase_name).c_str(),
                    quoted(m.to_name).c_str(), quoted(m.reason).c_str());
      }
    }
    {
      dexphase_msgs_msg_dds__Session_ m{};
      void* buf[1] = {&m};
      while (dds_take(session, buf, &info, 1, 1) > 0) {
        if (!info.valid_data) continue;
        std::printf("{\"topic\":\"session\",\"session_id\":\"%016" PRIx64 "\",\"kind\":%u,\"from_role\":%u}\n",
                    m.session_id, m.kind, m.from_role);
        if (m.kind == 3 && m.from_role == 0 && !stopped) {  // the controller's stop
          stopped = true;
          stop_at = dds_time() + DDS_MSECS(500);
        }
      }
    }
    {
      dexphase_msgs_msg_dds__Hello_ m{};
      void* buf[1] = {&m};
      while (dds_take(hello, buf, &info, 1, 1) > 0) {
        if (!info.valid_data) continue;
        std::printf("{\"topic\":\"hello\",\"role\":%u,\"hash\":%s,\"joint_count\":%u,\"joint_names\":[", m.role,
                    quoted(m.hand_model_hash).c_str(), m.joint_count);
        for (unsigned i = 0; i < m.joint_count && i < 32; ++i)
          std::printf("%s%s", i ? "," : "", quoted(m.joint_names[i]).c_str());
        std::printf("]}\n");
      }
    }
    std::fflush(stdout);
  }
  dds_delete(pp);
  return stopped ? 0 : 1;
}
