// Mailbox<T>: the newest value handed from one thread to another, without locks or
// allocation (a triple buffer). The producer writes into back(), then publish(); the
// consumer calls fetch(), which returns true when a newer value was published since its
// last fetch, and reads front(). Values are overwritten, never queued: exactly what a
// state or command stream of keep-last-1 wants. T must be default-constructible; size it
// (e.g. presized Eigen vectors) through init() before use.
#pragma once

#include <atomic>
#include <cstdint>

namespace dexphase::hil {

template <class T>
class Mailbox {
 public:
  // Not realtime: make all three slots copies of `prototype`.
  void init(const T& prototype) {
    for (T& s : slots_) s = prototype;
  }

  // --- producer thread ---
  T& back() { return slots_[back_]; }
  void publish() {
    const std::uint8_t old = middle_.exchange(static_cast<std::uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = old & kIndex;
  }

  // --- consumer thread ---
  bool fetch() {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) return false;
    const std::uint8_t old = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = old & kIndex;
    return true;
  }
  const T& front() const { return slots_[front_]; }
  T& front() { return slots_[front_]; }

 private:
  static constexpr std::uint8_t kIndex = 3, kFresh = 4;
  T slots_[3];
  std::uint8_t back_ = 0;
  std::atomic<std::uint8_t> middle_{1};
  std::uint8_t front_ = 2;
};

}  // namespace dexphase::hil
