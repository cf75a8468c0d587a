// A session's participant written with eProsima Fast DDS (Debian's libfastrtps 2.9), not
// with the bridge's code: the types come from bridge/dds/idl through fastddsgen (after
// fastdds_idl.py), the topic names and QoS are those docs/hil.md gives. Used by the
// interop tests (tests/bridge/dds/hil_dds_test.py, the fastdds_* cases): fastdds_listener
// (a subscriber) and fastdds_plant (the hand side).
//
// Loopback only, as the shipped Cyclone configuration: UDPv4 on 127.0.0.1, no shared
// memory, no multicast; discovery by unicast to 127.0.0.1, probing the ports of
// participant indices 0-60 (Cyclone's MaxAutoParticipantIndex in
// bridge/dds/cyclonedds-loopback.xml).
#pragma once

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include "dexphase_hand.h"
#include "dexphase_handPubSubTypes.h"
#include "dexphase_msgs.h"
#include "dexphase_msgsPubSubTypes.h"

namespace dexphase::fastdds_peer {

namespace fdds = eprosima::fastdds::dds;

// The bridge's own naming: topics <prefix>/NAME, types dexphase::msg::NAME (Hello keyed).
struct DexphaseTypes {
  using HandState = dexphase::msg::HandState;
  using HandCommand = dexphase::msg::HandCommand;
  using Hello = dexphase::msg::Hello;
  using Session = dexphase::msg::Session;
  using Event = dexphase::msg::Event;
  using Heartbeat = dexphase::msg::Heartbeat;
  using HandStatePS = dexphase::msg::HandStatePubSubType;
  using HandCommandPS = dexphase::msg::HandCommandPubSubType;
  using HelloPS = dexphase::msg::HelloPubSubType;
  using SessionPS = dexphase::msg::SessionPubSubType;
  using EventPS = dexphase::msg::EventPubSubType;
  using HeartbeatPS = dexphase::msg::HeartbeatPubSubType;
  static std::uint8_t from(const Session& s) { return s.from(); }
  static void set_from(Session& s, std::uint8_t v) { s.from(v); }
  static constexpr int kStreamDepth = 1;
};

// ROS 2 naming: topics rt/<namespace>/NAME, types dexphase_msgs::msg::dds_::NAME_ (keyless).
struct Ros2Types {
  using HandState = dexphase_msgs::msg::dds_::HandState_;
  using HandCommand = dexphase_msgs::msg::dds_::HandCommand_;
  using Hello = dexphase_msgs::msg::dds_::Hello_;
  using Session = dexphase_msgs::msg::dds_::Session_;
  using Event = dexphase_msgs::msg::dds_::Event_;
  using Heartbeat = dexphase_msgs::msg::dds_::Heartbeat_;
  using HandStatePS = dexphase_msgs::msg::dds_::HandState_PubSubType;
  using HandCommandPS = dexphase_msgs::msg::dds_::HandCommand_PubSubType;
  using HelloPS = dexphase_msgs::msg::dds_::Hello_PubSubType;
  using SessionPS = dexphase_msgs::msg::dds_::Session_PubSubType;
  using EventPS = dexphase_msgs::msg::dds_::Event_PubSubType;
  using HeartbeatPS = dexphase_msgs::msg::dds_::Heartbeat_PubSubType;
  static std::uint8_t from(const Session& s) { return s.from_role(); }
  static void set_from(Session& s, std::uint8_t v) { s.from_role(v); }
  static constexpr int kStreamDepth = 5;  // rmw's sensor-data profile
};

// Where the session's topics are: `naming` "dexphase" (topics under `prefix`) or "ros2"
// (under rt/`ros_namespace`).
struct Where {
  int domain = 0;
  std::string naming = "dexphase";
  std::string prefix = "dexphase/hand";
  std::string ros_namespace = "dexphase";
  bool ros2() const { return naming == "ros2"; }
  std::string topic(const std::string& name) const {
    return ros2() ? "rt/" + ros_namespace + "/" + name : prefix + "/" + name;
  }
};

// A participant on loopback with the six topics registered under `W`'s naming.
class Participant {
 public:
  template <class T>
  static Participant make(const Where& where, const char* name) {
    Participant p;
    fdds::DomainParticipantQos q;
    q.name(name);
    q.transport().use_builtin_transports = false;
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    udp->interfaceWhiteList.emplace_back("127.0.0.1");
    udp->maxInitialPeersRange = 61;
    q.transport().user_transports.push_back(udp);
    eprosima::fastrtps::rtps::Locator_t peer;
    peer.kind = LOCATOR_KIND_UDPv4;
    eprosima::fastrtps::rtps::IPLocator::setIPv4(peer, 127, 0, 0, 1);
    q.wire_protocol().builtin.initialPeersList.push_back(peer);
    // unicast metatraffic only (no multicast locator: the default port of the domain)
    eprosima::fastrtps::rtps::Locator_t meta;
    meta.kind = LOCATOR_KIND_UDPv4;
    eprosima::fastrtps::rtps::IPLocator::setIPv4(meta, 127, 0, 0, 1);
    q.wire_protocol().builtin.metatrafficUnicastLocatorList.push_back(meta);
    q.wire_protocol().default_unicast_locator_list.push_back(meta);
    p.dp_ = fdds::DomainParticipantFactory::get_instance()->create_participant(
        static_cast<fdds::DomainId_t>(where.domain), q);
    if (!p.dp_) throw std::runtime_error("create_participant failed on domain " + std::to_string(where.domain));
    p.pub_ = p.dp_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    p.sub_ = p.dp_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    p.state = p.topic<typename T::HandStatePS>(where.topic("hand_state"));
    p.command = p.topic<typename T::HandCommandPS>(where.topic("hand_command"));
    p.hello = p.topic<typename T::HelloPS>(where.topic("hello"));
    p.session = p.topic<typename T::SessionPS>(where.topic("session"));
    p.events = p.topic<typename T::EventPS>(where.topic("events"));
    p.heartbeat = p.topic<typename T::HeartbeatPS>(where.topic("heartbeat"));
    return p;
  }
  Participant() = default;
  Participant(Participant&& o) noexcept { *this = std::move(o); }
  Participant& operator=(Participant&& o) noexcept {
    std::swap(dp_, o.dp_);
    pub_ = o.pub_;
    sub_ = o.sub_;
    state = o.state;
    command = o.command;
    hello = o.hello;
    session = o.session;
    events = o.events;
    heartbeat = o.heartbeat;
    return *this;
  }
  ~Participant() {
    if (dp_) {
      dp_->delete_contained_entities();
      fdds::DomainParticipantFactory::get_instance()->delete_participant(dp_);
    }
  }

  fdds::DataWriter* writer(fdds::Topic* t, const fdds::DataWriterQos& q) const {
    fdds::DataWriter* w = pub_->create_datawriter(t, q);
    if (!w) throw std::runtime_error("create_datawriter failed on " + t->get_name());
    return w;
  }
  fdds::DataReader* reader(fdds::Topic* t, const fdds::DataReaderQos& q, fdds::DataReaderListener* l) const {
    fdds::DataReader* r = sub_->create_datareader(t, q, l);
    if (!r) throw std::runtime_error("create_datareader failed on " + t->get_name());
    return r;
  }

  fdds::Topic *state = nullptr, *command = nullptr, *hello = nullptr, *session = nullptr, *events = nullptr,
              *heartbeat = nullptr;

 private:
  template <class PS>
  fdds::Topic* topic(const std::string& name) {
    fdds::TypeSupport ts(new PS());
    ts.register_type(dp_);
    fdds::Topic* t = dp_->create_topic(name, ts.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    if (!t) throw std::runtime_error("create_topic failed: " + name);
    return t;
  }
  fdds::DomainParticipant* dp_ = nullptr;
  fdds::Publisher* pub_ = nullptr;
  fdds::Subscriber* sub_ = nullptr;
};

// --- the QoS of docs/hil.md, "Topics and QoS" ---

// the streams: best effort, volatile, keep-last 1 (ROS 2 naming: 5)
template <class T>
fdds::DataReaderQos stream_reader_qos() {
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  q.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = T::kStreamDepth;
  return q;
}
template <class T>
fdds::DataWriterQos stream_writer_qos() {
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
  q.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = T::kStreamDepth;
  return q;
}
// Hellos, session messages, event records: reliable, transient-local (a late joiner gets
// what was said); keep-last `depth` (0: keep-all)
inline fdds::DataReaderQos latched_reader_qos(int depth) {
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
  q.history().kind = depth > 0 ? fdds::KEEP_LAST_HISTORY_QOS : fdds::KEEP_ALL_HISTORY_QOS;
  if (depth > 0) q.history().depth = depth;
  return q;
}
inline fdds::DataWriterQos latched_writer_qos(int depth) {
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
  q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = depth;
  return q;
}
// heartbeats: best effort, keep-last 1; the writer offers the 250 ms deadline the
// bridge's readers ask for (the reader here asks for none: it judges arrival times)
inline fdds::DataWriterQos heartbeat_writer_qos() {
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
  q.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = 1;
  q.deadline().period = eprosima::fastrtps::Duration_t(0, 250000000);
  return q;
}
inline fdds::DataReaderQos heartbeat_reader_qos() {
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  q.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = 1;
  return q;
}

// One "--key value" argument of Where's: 1 when it was one (into `w`), 0 when not, -1
// (and `bad` says why) when its value is wrong.
inline int where_arg(const std::string& k, const std::string& v, Where& w, std::string* bad) {
  if (k == "--domain") {
    char* end = nullptr;
    const long d = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || *end || d < 0 || d > 232) {
      *bad = "--domain: expected 0-232, got `" + v + "`";
      return -1;
    }
    w.domain = static_cast<int>(d);
  } else if (k == "--naming") {
    if (v != "dexphase" && v != "ros2") {
      *bad = "--naming: expected dexphase or ros2, got `" + v + "`";
      return -1;
    }
    w.naming = v;
  } else if (k == "--prefix") {
    w.prefix = v;
  } else if (k == "--namespace") {
    w.ros_namespace = v;
  } else {
    return 0;
  }
  return 1;
}

}  // namespace dexphase::fastdds_peer
