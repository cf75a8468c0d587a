// Internal: what DdsHand and DdsPlantLink share: the participant and its topics (the
// streams with the pooled sertype of stream_type.hpp), the QoS of each topic, the
// scheduling of Cyclone's threads, a sender thread for heartbeats and event records, and
// a queue for session traffic.
#pragma once

#include <semaphore.h>

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>

#include "dds/dds.h"
#include "dexphase/bridge/dds/dds_options.hpp"
#include "dexphase/hil/link.hpp"

// Cyclone DDS is not instrumented for ThreadSanitizer, so the order it guarantees between
// creating a reader (after its listener's object is built), calling that listener on its
// own thread, and deleting the participant (which waits for running listeners) is
// invisible to the sanitizer. Participant::reader marks the creation
// (DEXPHASE_LISTENER_READY), every listener runs inside DEXPHASE_LISTENER_SCOPE, and
// Participant::close marks the end (DEXPHASE_LISTENERS_DONE): the edges Cyclone provides,
// told to ThreadSanitizer; nothing in other builds.
#if defined(__SANITIZE_THREAD__)
extern "C" void __tsan_acquire(void* addr);
extern "C" void __tsan_release(void* addr);
namespace dexphase::bridge::dds::detail {
inline char listener_sync;
struct ListenerScope {
  ListenerScope() { __tsan_acquire(&listener_sync); }
  ~ListenerScope() { __tsan_release(&listener_sync); }
};
}  // namespace dexphase::bridge::dds::detail
#define DEXPHASE_LISTENER_READY() __tsan_release(&::dexphase::bridge::dds::detail::listener_sync)
#define DEXPHASE_LISTENERS_DONE() __tsan_acquire(&::dexphase::bridge::dds::detail::listener_sync)
#define DEXPHASE_LISTENER_SCOPE() const ::dexphase::bridge::dds::detail::ListenerScope dexphase_listener_scope_
#else
#define DEXPHASE_LISTENER_READY() static_cast<void>(0)
#define DEXPHASE_LISTENERS_DONE() static_cast<void>(0)
#define DEXPHASE_LISTENER_SCOPE() static_cast<void>(0)
#endif

namespace dexphase::bridge::dds::detail {

int effective_thread_priority_impl(const DdsOptions& options);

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
  // SCHED_FIFO priority given to Cyclone's threads (0: as created)
  int thread_priority() const { return priority_; }

  // QoS per topic (docs/hil.md); the caller owns the result (dds_delete_qos).
  // state, command: best-effort, keep-last 1, volatile, automatic liveliness (no deadline:
  // see participant.cpp), XCDR1 written, XCDR1/XCDR2 read
  dds_qos_t* stream_qos(bool writer) const;
  // reliable, transient-local; writers keep-last 1 per role, readers keep-last 16 (two
  // sides of one role writing at once are both seen: one owner per session)
  dds_qos_t* hello_qos(bool writer = true) const;
  // session and events: what a late joiner gets (docs/hil.md): the last kSessionDepth
  // session messages of each writer, the last kEventDepth event records
  static constexpr std::int32_t kSessionDepth = 16;
  static constexpr std::int32_t kEventDepth = 4096;
  // reliable, transient-local, keep-last 16; a writer keeps its last `late_joiner_depth`
  // for late joiners (the controller 16: a session's messages; a plant, which outlives
  // sessions, 1: its latest answer, not the accepts of sessions long gone)
  dds_qos_t* session_qos(std::int32_t late_joiner_depth = kSessionDepth) const;
  // reliable, transient-local; the writer keeps the last 4096 for late joiners, readers keep all
  dds_qos_t* events_qos(bool writer) const;
  // best-effort, keep-last 1, deadline liveliness_lease (no finite lease); readers ignore
  // their own participant
  dds_qos_t* heartbeat_qos(bool writer) const;

  dds_entity_t writer(dds_entity_t topic, dds_qos_t* qos) const;  // deletes qos
  dds_entity_t reader(dds_entity_t topic, dds_qos_t* qos, dds_listener_t* listener) const;  // deletes qos

 private:
  DdsOptions options_;
  int priority_ = 0;
  dds_entity_t participant_ = 0;
  Topics topics_;
};

// What a side knows of the other side's heartbeats: updated by a listener, read on the
// tick (atomics).
struct PeerHeartbeat {
  std::uint8_t peer_role = 0;           // whose heartbeats count
  std::atomic<bool> stale{false};       // its deadline was missed since the last heartbeat
  std::atomic<bool> seen{false};        // a heartbeat writer was alive once
  std::atomic<bool> alive{false};       // one is matched and alive now
  std::atomic<std::uint64_t> deadline_misses{0};
  std::atomic<std::uint64_t> commands_refused{0};  // the plant's count, from its heartbeats
  // false once heartbeats stopped (a peer without heartbeats is not judged by them)
  bool ok() const {
    return !stale.load(std::memory_order_acquire) &&
           (!seen.load(std::memory_order_acquire) || alive.load(std::memory_order_acquire));
  }
};

// Who wrote a sample: a digest of the participant GUID of the matched writer
// `publication` of `reader` (FNV-1a over its 16 bytes; 0 when unknown). Not realtime:
// Cyclone allocates the endpoint description; callers cache it per publication handle.
std::uint64_t writer_participant(dds_entity_t reader, dds_instance_handle_t publication);

// The sender of a sample a listener took, as writer_participant, cached for the last
// publication handle seen (one listener thread per reader: not shared).
struct SenderCache {
  dds_instance_handle_t handle = 0;
  std::uint64_t participant = 0;
  std::uint64_t of(dds_entity_t reader, dds_instance_handle_t publication) {
    if (publication != handle || participant == 0) {
      // a failed lookup (0) is not kept: the next sample of that writer asks again
      participant = writer_participant(reader, publication);
      handle = publication;
    }
    return participant;
  }
};

// Who wrote the last Hellos: key (a plant Hello's nonce, a controller Hello's session id)
// -> the writer's participant (writer_participant), for the last 16 Hellos. A Hello
// listener records; the session side looks up the peer it answers or accepts, which
// then becomes the only sender whose samples count (one owner per session). Not realtime.
class HelloSenders {
 public:
  void record(std::uint64_t key, std::uint64_t participant) {
    std::lock_guard<std::mutex> lock(mutex_);
    seen_[next_++ % seen_.size()] = {key, participant};
  }
  // 0 when no Hello with `key` was recorded (or its writer was unknown)
  std::uint64_t find(std::uint64_t key) const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::uint64_t who = 0;
    for (const auto& [k, participant] : seen_)
      if (k == key && participant != 0) who = participant;
    return who;
  }

 private:
  mutable std::mutex mutex_;
  std::array<std::pair<std::uint64_t, std::uint64_t>, 16> seen_{};
  std::size_t next_ = 0;
};

// A heartbeat reader on `p` whose listener keeps `hb` (not realtime; `hb` must outlive
// the participant's listeners).
dds_entity_t heartbeat_reader(const Participant& p, PeerHeartbeat& hb);

// A thread that runs `flush` whenever woken (wake() is realtime: sem_post) and `idle`
// every `idle_period` (heartbeats). The streams do not go through it (dds_write on the
// tick); event records (reliable, rare) do.
class Sender {
 public:
  Sender() { sem_init(&sem_, 0, 0); }
  ~Sender() { stop(); sem_destroy(&sem_); }
  // `priority` > 0: the thread runs SCHED_FIFO at it
  void start(std::function<void()> flush, std::function<void()> idle, std::chrono::milliseconds idle_period,
             int priority);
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

// A counter a listener bumps (lock-free: an atomic increment, and a futex wake only when
// someone waits) and a non-realtime caller can wait on.
class Signal {
 public:
  void bump();
  std::uint64_t count() const { return count_.load(std::memory_order_acquire); }
  bool wait_past(std::uint64_t seen, std::chrono::nanoseconds timeout);

 private:
  std::atomic<std::uint64_t> count_{0};
  std::atomic<std::uint32_t> word_{0};  // the futex: bumped with count_
  std::atomic<std::uint32_t> waiters_{0};
};

// What a side hears of the other side's handshake: its Hellos (each with the participant
// that wrote it, in `hello_senders`) and its session messages, kept by the listeners of
// the two readers handshake_readers makes. `peer_role` is whose traffic counts (0 the
// controller, 1 the plant); a plant Hello is keyed by its nonce, a controller Hello by
// its session id (what the answer or the accept names).
struct PeerHandshake {
  std::uint8_t peer_role = 0;
  Inbox<hil::Hello> hellos;
  Inbox<hil::SessionMessage> messages;
  HelloSenders hello_senders;
  dds_entity_t hello_reader = 0, session_reader = 0;
};

// A stream reader's liveliness listener: `Impl::alive` follows whether a matched writer
// of the stream is alive.
template <class Impl>
void on_writer_liveliness(dds_entity_t, const dds_liveliness_changed_status_t status, void* arg) {
  DEXPHASE_LISTENER_SCOPE();
  static_cast<Impl*>(arg)->alive.store(status.alive_count > 0, std::memory_order_release);
}

// Opens `hs`'s Hello and session readers on `p` (not realtime; `hs` must outlive the
// participant's listeners).
void handshake_readers(const Participant& p, PeerHandshake& hs);

}  // namespace dexphase::bridge::dds::detail
