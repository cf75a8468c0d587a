// Internal: what DdsHand and DdsPlantLink share: the participant and its topics, the QoS
// of each topic, a sender thread woken from the tick path, and a queue for session
// traffic.
#pragma once

#include <semaphore.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "dds/dds.h"
#include "dexphase/bridge/dds/dds_options.hpp"

namespace dexphase::bridge::dds::detail {

// Throws std::runtime_error "what: Cyclone's message" when rc < 0.
dds_entity_t check(dds_entity_t rc, const char* what);

struct Topics {
  dds_entity_t state = 0, command = 0, hello = 0, session = 0, events = 0, heartbeat = 0;
};

class Participant {
 public:
  explicit Participant(const DdsOptions& options);
  ~Participant() { close(); }
  // Delete the participant and everything in it; waits for running listeners (not realtime).
  void close();
  dds_entity_t handle() const { return participant_; }
  const Topics& topics() const { return topics_; }
  const DdsOptions& options() const { return options_; }

  // QoS per topic (docs/hil.md); the caller owns the result (dds_delete_qos).
  // state, command: best-effort, keep-last 1, deadline (requested by readers: stream_deadline,
  // offered by writers: writer_deadline), automatic liveliness
  dds_qos_t* stream_qos(bool writer) const;
  dds_qos_t* hello_qos() const;     // reliable, transient-local, keep-last 1 per role
  dds_qos_t* session_qos() const;   // reliable, transient-local, keep-last 16
  dds_qos_t* events_qos() const;    // reliable, keep-last 256
  dds_qos_t* heartbeat_qos() const; // best-effort, keep-last 1, liveliness

  dds_entity_t writer(dds_entity_t topic, dds_qos_t* qos) const;  // deletes qos
  dds_entity_t reader(dds_entity_t topic, dds_qos_t* qos, dds_listener_t* listener) const;  // deletes qos

 private:
  DdsOptions options_;
  dds_entity_t participant_ = 0;
  Topics topics_;
};

// A thread that runs `flush` whenever woken (wake() is realtime: sem_post) and `idle`
// every `idle_period` (heartbeats).
class Sender {
 public:
  Sender() { sem_init(&sem_, 0, 0); }
  ~Sender() { stop(); sem_destroy(&sem_); }
  void start(std::function<void()> flush, std::function<void()> idle, std::chrono::milliseconds idle_period);
  void wake() { sem_post(&sem_); }
  void stop();

 private:
  sem_t sem_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// Session traffic from a listener to the session logic (rare; not realtime except
// pending(), an atomic load).
template <class T>
class Inbox {
 public:
  void push(T v) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      items_.push_back(std::move(v));
      pending_.store(true, std::memory_order_release);
    }
    cv_.notify_all();
  }
  bool pending() const { return pending_.load(std::memory_order_acquire); }
  std::optional<T> pop() {
    if (!pending()) return std::nullopt;
    std::lock_guard<std::mutex> lock(mutex_);
    return pop_locked();
  }
  // the first item `match` accepts (others are dropped), waiting up to `timeout`
  template <class Pred>
  std::optional<T> wait(std::chrono::nanoseconds timeout, Pred match) {
    std::unique_lock<std::mutex> lock(mutex_);
    const auto until = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      while (!items_.empty()) {
        std::optional<T> v = pop_locked();
        if (v && match(*v)) return v;
      }
      if (cv_.wait_until(lock, until) == std::cv_status::timeout && items_.empty()) return std::nullopt;
    }
  }
  void clear() {
    std::lock_guard<std::mutex> lock(mutex_);
    items_.clear();
    pending_.store(false);
  }

 private:
  std::optional<T> pop_locked() {
    if (items_.empty()) return std::nullopt;
    T v = std::move(items_.front());
    items_.pop_front();
    pending_.store(!items_.empty(), std::memory_order_release);
    return v;
  }
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<T> items_;
  std::atomic<bool> pending_{false};
};

// A counter a listener bumps and a non-realtime caller can wait on.
class Signal {
 public:
  void bump() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++count_;
    }
    cv_.notify_all();
  }
  std::uint64_t count() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return count_;
  }
  bool wait_past(std::uint64_t seen, std::chrono::nanoseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return count_ > seen; });
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::uint64_t count_ = 0;
};

}  // namespace dexphase::bridge::dds::detail
