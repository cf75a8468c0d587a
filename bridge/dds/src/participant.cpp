#include "participant.hpp"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

#include "dexphase_hand.h"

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
  if (!config.empty()) {
    const dds_entity_t d = dds_create_domain(static_cast<dds_domainid_t>(options.domain), config.c_str());
    if (d < 0 && d != DDS_RETCODE_PRECONDITION_NOT_MET) check(d, "dds_create_domain");
  }
  participant_ = check(dds_create_participant(static_cast<dds_domainid_t>(options.domain), nullptr, nullptr),
                       "dds_create_participant");
  const std::string p = options.prefix + "/";
  topics_.state = check(dds_create_topic(participant_, &dexphase_msg_HandState_desc, (p + "hand_state").c_str(), nullptr, nullptr), "topic hand_state");
  topics_.command = check(dds_create_topic(participant_, &dexphase_msg_HandCommand_desc, (p + "hand_command").c_str(), nullptr, nullptr), "topic hand_command");
  topics_.hello = check(dds_create_topic(participant_, &dexphase_msg_Hello_desc, (p + "hello").c_str(), nullptr, nullptr), "topic hello");
  topics_.session = check(dds_create_topic(participant_, &dexphase_msg_Session_desc, (p + "session").c_str(), nullptr, nullptr), "topic session");
  topics_.events = check(dds_create_topic(participant_, &dexphase_msg_Event_desc, (p + "events").c_str(), nullptr, nullptr), "topic events");
  topics_.heartbeat = check(dds_create_topic(participant_, &dexphase_msg_Heartbeat_desc, (p + "heartbeat").c_str(), nullptr, nullptr), "topic heartbeat");
}

void Participant::close() {
  if (participant_ > 0) dds_delete(participant_);
  participant_ = 0;
}

dds_qos_t* Participant::stream_qos(bool writer) const {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  dds_qset_deadline(q, ns(writer ? std::min(options_.writer_deadline, options_.stream_deadline) : options_.stream_deadline));
  dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, ns(options_.liveliness_lease));
  return q;
}

dds_qos_t* Participant::hello_qos() const {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
  return q;
}

dds_qos_t* Participant::session_qos() const {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 16);
  // a reader that matches late still gets what was said (stale sessions are filtered by id)
  dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
  return q;
}

dds_qos_t* Participant::events_qos() const {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 256);
  return q;
}

dds_qos_t* Participant::heartbeat_qos() const {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, ns(options_.liveliness_lease));
  return q;
}

dds_entity_t Participant::writer(dds_entity_t topic, dds_qos_t* qos) const {
  const dds_entity_t w = dds_create_writer(participant_, topic, qos, nullptr);
  dds_delete_qos(qos);
  return check(w, "dds_create_writer");
}

dds_entity_t Participant::reader(dds_entity_t topic, dds_qos_t* qos, dds_listener_t* listener) const {
  const dds_entity_t r = dds_create_reader(participant_, topic, qos, listener);
  dds_delete_qos(qos);
  return check(r, "dds_create_reader");
}

void Sender::start(std::function<void()> flush, std::function<void()> idle, std::chrono::milliseconds idle_period) {
  stop_ = false;
  thread_ = std::thread([this, flush = std::move(flush), idle = std::move(idle), idle_period] {
    auto next_idle = std::chrono::steady_clock::now();
    while (!stop_.load(std::memory_order_acquire)) {
      timespec ts{};
      clock_gettime(CLOCK_REALTIME, &ts);
      ts.tv_nsec += 20 * 1000 * 1000;
      if (ts.tv_nsec >= 1000000000) {
        ts.tv_nsec -= 1000000000;
        ++ts.tv_sec;
      }
      const bool woken = sem_timedwait(&sem_, &ts) == 0;
      if (stop_.load(std::memory_order_acquire)) break;
      if (woken && flush) flush();
      const auto now = std::chrono::steady_clock::now();
      if (idle && now >= next_idle) {
        idle();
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

}  // namespace dexphase::bridge::dds::detail
