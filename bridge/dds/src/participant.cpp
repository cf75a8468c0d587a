#include "participant.hpp"

#include <linux/futex.h>
#include <pthread.h>
#include <sched.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

#include "dexphase/bridge/dds/codec.hpp"
#include "dexphase/bridge/dds/stream_type.hpp"
#include "dexphase_hand.h"
#include "dexphase_msgs.h"
#include "security.hpp"

namespace dexphase::bridge::dds::detail {

dds_entity_t check(dds_entity_t rc, const char* what) {
  if (rc < 0) throw std::runtime_error(std::string(what) + ": " + dds_strretcode(rc));
  return rc;
}

namespace {

dds_duration_t ns(std::chrono::nanoseconds d) { return static_cast<dds_duration_t>(d.count()); }

}  // namespace

Participant::Participant(const DdsOptions& options) : options_(options) {
  // the configuration: explicit, else CYCLONEDDS_URI, else the shipped loopback one; a
  // domain created once per process stays for the process (participants come and go)
  std::string config = options.config;
  const char* env = std::getenv("CYCLONEDDS_URI");
  if (config.empty() && !(env && *env)) config = loopback_config();
  // Cyclone starts its threads (receive, delivery, timed events, gc) with the domain; they
  // inherit the scheduling of the thread that starts it. With a priority, that thread is a
  // helper running SCHED_FIFO one step below the real-time loop.
  priority_ = effective_thread_priority(options);
  // DDS Security: the identity's files as participant QoS properties, checked before any
  // entity exists (the domain's configuration, shipped or the user's, may have none)
  dds_qos_t* qos = nullptr;
  if (!options.security_dir.empty()) {
    qos = dds_create_qos();
    try {
      set_security(qos, options);
    } catch (...) {
      dds_delete_qos(qos);
      throw;
    }
  }
  dds_entity_t domain_rc = 0;
  auto start = [&] {
    if (!config.empty()) domain_rc = dds_create_domain(static_cast<dds_domainid_t>(options.domain), config.c_str());
    if (domain_rc >= 0 || domain_rc == DDS_RETCODE_PRECONDITION_NOT_MET)
      participant_ = dds_create_participant(static_cast<dds_domainid_t>(options.domain), qos, nullptr);
  };
  if (priority_ > 0) {
    std::thread helper([&] {
      sched_param sp{};
      sp.sched_priority = priority_;
      pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
      start();
    });
    helper.join();
  } else {
    start();
  }
  if (qos) dds_delete_qos(qos);
  if (domain_rc < 0 && domain_rc != DDS_RETCODE_PRECONDITION_NOT_MET) check(domain_rc, "dds_create_domain");
  check(participant_, "dds_create_participant");
  // with security from either place (the QoS or the configuration's <Security>) Cyclone's
  // threads must end before OpenSSL's exit handler runs
  delete_dds_at_exit();
  // the topics under the naming's names (DdsOptions::naming): the same C structs either
  // way (naming.cpp checks that the ROS 2 types lay out as the bridge's own)
  const bool ros = options.naming == Naming::kRos2;
  if (ros) {
    const std::string problem = ros_namespace_problem(options.ros_namespace);
    if (!problem.empty()) throw std::runtime_error("ROS 2 namespace \"" + options.ros_namespace + "\": " + problem);
  }
  auto name = [&](const char* n) { return topic_name(options, n); };
  auto topic = [&](const dds_topic_descriptor_t& mine, const dds_topic_descriptor_t& ros2, const char* n) {
    const std::string full = name(n);
    return check(dds_create_topic(participant_, ros ? &ros2 : &mine, full.c_str(), nullptr, nullptr),
                 ("topic " + full).c_str());
  };
  // the streams: pooled serdata, written from the tick thread without allocating
  topics_.state = create_stream_topic(participant_, StreamKind::kState, name("hand_state").c_str(),
                                      ros ? dexphase_msgs_msg_dds__HandState__desc.m_typename : nullptr);
  topics_.command = create_stream_topic(participant_, StreamKind::kCommand, name("hand_command").c_str(),
                                        ros ? dexphase_msgs_msg_dds__HandCommand__desc.m_typename : nullptr);
  topics_.hello = topic(dexphase_msg_Hello_desc, dexphase_msgs_msg_dds__Hello__desc, "hello");
  topics_.session = topic(dexphase_msg_Session_desc, dexphase_msgs_msg_dds__Session__desc, "session");
  topics_.events = topic(dexphase_msg_Event_desc, dexphase_msgs_msg_dds__Event__desc, "events");
  topics_.heartbeat = topic(dexphase_msg_Heartbeat_desc, dexphase_msgs_msg_dds__Heartbeat__desc, "heartbeat");
}

void Participant::close() {
  if (participant_ > 0) dds_delete(participant_);
  participant_ = 0;
  DEXPHASE_LISTENERS_DONE();
}

dds_qos_t* Participant::stream_qos(bool writer) const {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  // ROS 2 naming: rmw's sensor-data profile (best effort, volatile, keep-last 5); the
  // depth is no request-offered QoS (any depth matches), the listeners take every sample
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, options_.naming == Naming::kRos2 ? 5 : 1);
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  // no deadline and no finite liveliness lease here: with either, Cyclone 0.10 does timed-
  // event work for every sample (futex wake-ups and lock contention with its timed-event
  // thread, measured per round trip); the sessions' watchdogs judge staleness from arrival
  // times, and the 10 Hz heartbeat topic carries a 250 ms deadline.
  // Liveliness stays automatic with an infinite lease: the writer is alive while matched.
  set_stream_representation(q, writer);
  return q;
}

std::uint64_t writer_participant(dds_entity_t reader, dds_instance_handle_t publication) {
  dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader, publication);
  if (!ep) return 0;
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char b : ep->participant_key.v) {
    h ^= b;
    h *= 1099511628211ull;
  }
  dds_builtintopic_free_endpoint(ep);
  return h == 0 ? 1 : h;
}

dds_qos_t* Participant::hello_qos(bool writer) const {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, writer ? 1 : 16);
  dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
  return q;
}

namespace {

// transient-local keeping the last `depth` samples for late joiners: in Cyclone what a
// writer keeps for them is its durability-service history (default keep-last 1), not its
// history
void transient_local(dds_qos_t* q, std::int32_t depth) {
  dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_durability_service(q, 0, DDS_HISTORY_KEEP_LAST, depth, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED,
                              DDS_LENGTH_UNLIMITED);
}

}  // namespace

dds_qos_t* Participant::session_qos(std::int32_t late_joiner_depth) const {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, kSessionDepth);
  // a reader that matches late still gets what was said (stale sessions are filtered by id)
  transient_local(q, late_joiner_depth);
  return q;
}

dds_qos_t* Participant::events_qos(bool writer) const {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  if (writer) {
    // a reader that joins during the session gets the records written before it (up to
    // the last kEventDepth); one matched before gets every record (reliable)
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, kEventDepth);
    transient_local(q, kEventDepth);
  } else {
    // the listener takes each record as it comes; keep-all so that none is pushed out
    // while a late joiner's history arrives at once
    dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
    dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
  }
  return q;
}

dds_qos_t* Participant::heartbeat_qos(bool writer) const {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  // 10 Hz heartbeats, deadline one liveliness lease (offered = requested): a side whose
  // heartbeats stop for that long is lost. No finite liveliness lease: Cyclone renews a
  // participant's automatic lease on every message it receives from it, streams included
  // (measured: about 0.26 futex calls per round trip); automatic with an infinite lease.
  // A reader hears the other side only, not its own participant's heartbeat.
  dds_qset_deadline(q, ns(options_.liveliness_lease));
  if (!writer) dds_qset_ignorelocal(q, DDS_IGNORELOCAL_PARTICIPANT);
  return q;
}

dds_entity_t Participant::writer(dds_entity_t topic, dds_qos_t* qos) const {
  const dds_entity_t w = dds_create_writer(participant_, topic, qos, nullptr);
  dds_delete_qos(qos);
  return check(w, "dds_create_writer");
}

dds_entity_t Participant::reader(dds_entity_t topic, dds_qos_t* qos, dds_listener_t* listener) const {
  DEXPHASE_LISTENER_READY();
  const dds_entity_t r = dds_create_reader(participant_, topic, qos, listener);
  dds_delete_qos(qos);
  return check(r, "dds_create_reader");
}

int effective_thread_priority_impl(const DdsOptions& options) {
  if (options.thread_priority >= 0) return options.thread_priority;
  int policy = 0;
  sched_param sp{};
  if (pthread_getschedparam(pthread_self(), &policy, &sp) != 0) return 0;
  if (policy != SCHED_FIFO && policy != SCHED_RR) return 0;
  return std::max(1, sp.sched_priority - 1);
}

namespace {

void on_heartbeat(dds_entity_t rd, void* arg) {
  DEXPHASE_LISTENER_SCOPE();
  auto* hb = static_cast<PeerHeartbeat*>(arg);
  dexphase_msg_Heartbeat h{};
  void* buf[1] = {&h};
  dds_sample_info_t info;
  while (dds_take(rd, buf, &info, 1, 1) > 0)
    if (info.valid_data && h.role == hb->peer_role) {
      hb->stale.store(false, std::memory_order_release);
      hb->commands_refused.store(h.commands_refused, std::memory_order_relaxed);
    }
}

void on_heartbeat_deadline(dds_entity_t, const dds_requested_deadline_missed_status_t, void* arg) {
  DEXPHASE_LISTENER_SCOPE();
  auto* hb = static_cast<PeerHeartbeat*>(arg);
  hb->deadline_misses.fetch_add(1);
  hb->stale.store(true, std::memory_order_release);
}

void on_heartbeat_liveliness(dds_entity_t, const dds_liveliness_changed_status_t status, void* arg) {
  DEXPHASE_LISTENER_SCOPE();
  auto* hb = static_cast<PeerHeartbeat*>(arg);
  if (status.alive_count > 0) hb->seen.store(true, std::memory_order_release);
  hb->alive.store(status.alive_count > 0, std::memory_order_release);
}

void on_hello(dds_entity_t rd, void* arg) {
  DEXPHASE_LISTENER_SCOPE();
  auto* hs = static_cast<PeerHandshake*>(arg);
  dexphase_msg_Hello m{};
  void* buf[1] = {&m};
  dds_sample_info_t info;
  while (dds_take(rd, buf, &info, 1, 1) > 0) {
    if (!info.valid_data || m.role != hs->peer_role) continue;
    hs->hello_senders.record(hs->peer_role == 1 ? m.nonce : m.session_id,
                             writer_participant(rd, info.publication_handle));
    hs->hellos.push(decode_hello(m));
  }
}

void on_session(dds_entity_t rd, void* arg) {
  DEXPHASE_LISTENER_SCOPE();
  auto* hs = static_cast<PeerHandshake*>(arg);
  dexphase_msg_Session m{};
  void* buf[1] = {&m};
  dds_sample_info_t info;
  while (dds_take(rd, buf, &info, 1, 1) > 0)
    if (info.valid_data && m.from == hs->peer_role) hs->messages.push(decode_session(m));
}

}  // namespace

void handshake_readers(const Participant& p, PeerHandshake& hs) {
  dds_listener_t* l = dds_create_listener(&hs);
  dds_lset_data_available(l, on_hello);
  hs.hello_reader = p.reader(p.topics().hello, p.hello_qos(false), l);
  dds_delete_listener(l);
  l = dds_create_listener(&hs);
  dds_lset_data_available(l, on_session);
  hs.session_reader = p.reader(p.topics().session, p.session_qos(), l);
  dds_delete_listener(l);
}

dds_entity_t heartbeat_reader(const Participant& p, PeerHeartbeat& hb) {
  dds_listener_t* l = dds_create_listener(&hb);
  dds_lset_data_available(l, on_heartbeat);
  dds_lset_requested_deadline_missed(l, on_heartbeat_deadline);
  dds_lset_liveliness_changed(l, on_heartbeat_liveliness);
  const dds_entity_t r = p.reader(p.topics().heartbeat, p.heartbeat_qos(false), l);
  dds_delete_listener(l);
  return r;
}

void Sender::start(std::function<void()> flush, std::function<void()> idle, std::chrono::milliseconds idle_period,
                   int priority) {
  stop_ = false;
  thread_ = std::thread([this, flush = std::move(flush), idle = std::move(idle), idle_period, priority] {
    if (priority > 0) {
      sched_param sp{};
      sp.sched_priority = priority;
      pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    }
    // asleep until woken or the next idle time (steady_clock is CLOCK_MONOTONIC)
    auto next_idle = std::chrono::steady_clock::now();
    while (!stop_.load(std::memory_order_acquire)) {
      const auto at = std::chrono::duration_cast<std::chrono::nanoseconds>(next_idle.time_since_epoch()).count();
      const timespec ts{static_cast<time_t>(at / 1000000000), static_cast<long>(at % 1000000000)};
      const bool woken = sem_clockwait(&sem_, CLOCK_MONOTONIC, &ts) == 0;
      if (stop_.load(std::memory_order_acquire)) break;
      if (woken && flush) flush();
      const auto now = std::chrono::steady_clock::now();
      if (now >= next_idle) {
        if (idle) idle();
        next_idle = now + idle_period;
      }
    }
  });
}

void Sender::stop() {
  stop_ = true;
  sem_post(&sem_);
  if (thread_.joinable()) thread_.join();
}

void Signal::bump() {
  count_.fetch_add(1);  // seq_cst throughout: the waiter count and the word pair up
  word_.fetch_add(1);
  if (waiters_.load() != 0)
    syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word_), FUTEX_WAKE_PRIVATE, INT32_MAX, nullptr, nullptr, 0);
}

bool Signal::wait_past(std::uint64_t seen, std::chrono::nanoseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  waiters_.fetch_add(1);
  bool past = false;
  for (;;) {
    const std::uint32_t w = word_.load();
    if ((past = count() > seen)) break;
    const auto left = until - std::chrono::steady_clock::now();
    if (left <= std::chrono::nanoseconds(0)) break;
    const auto ns_left = std::chrono::duration_cast<std::chrono::nanoseconds>(left).count();
    timespec ts{static_cast<time_t>(ns_left / 1000000000), static_cast<long>(ns_left % 1000000000)};
    syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word_), FUTEX_WAIT_PRIVATE, w, &ts, nullptr, 0);
  }
  waiters_.fetch_sub(1);
  return past;
}

}  // namespace dexphase::bridge::dds::detail

namespace dexphase::bridge::dds {
int effective_thread_priority(const DdsOptions& options) { return detail::effective_thread_priority_impl(options); }
}  // namespace dexphase::bridge::dds
