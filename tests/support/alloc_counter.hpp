// Test support: counts heap allocations made by this thread while armed, by
// interposing malloc and friends (Eigen allocates through malloc, std containers
// through operator new, which calls malloc). Include in exactly one test source.
// AddressSanitizer and ThreadSanitizer own malloc: there the counter is unavailable
// (available() false).
#pragma once

#include <cstddef>
#include <cstdint>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define DEXPHASE_ALLOC_COUNTER 0
#else
#define DEXPHASE_ALLOC_COUNTER 1
#endif

namespace dexphase::testing {

struct AllocCounter {
  static inline thread_local bool armed = false;
  static inline thread_local std::uint64_t count = 0;
  static constexpr bool available() { return DEXPHASE_ALLOC_COUNTER != 0; }
};

// Counts allocations made in its scope.
class CountAllocations {
 public:
  CountAllocations() {
    AllocCounter::count = 0;
    AllocCounter::armed = true;
  }
  ~CountAllocations() { AllocCounter::armed = false; }
  std::uint64_t count() const { return AllocCounter::count; }
};

}  // namespace dexphase::testing

#if DEXPHASE_ALLOC_COUNTER
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);

void* malloc(std::size_t n) {
  if (dexphase::testing::AllocCounter::armed) ++dexphase::testing::AllocCounter::count;
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t s) {
  if (dexphase::testing::AllocCounter::armed) ++dexphase::testing::AllocCounter::count;
  return __libc_calloc(n, s);
}
void* realloc(void* p, std::size_t n) {
  if (dexphase::testing::AllocCounter::armed) ++dexphase::testing::AllocCounter::count;
  return __libc_realloc(p, n);
}
int posix_memalign(void** out, std::size_t align, std::size_t n) {
  if (dexphase::testing::AllocCounter::armed) ++dexphase::testing::AllocCounter::count;
  *out = __libc_memalign(align, n);
  return *out ? 0 : 12;  // ENOMEM
}
void* aligned_alloc(std::size_t align, std::size_t n) {
  if (dexphase::testing::AllocCounter::armed) ++dexphase::testing::AllocCounter::count;
  return __libc_memalign(align, n);
}
}
#endif
