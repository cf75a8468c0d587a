// Where a SignalLog's writer thread puts its rows: a CSV file (signal_log.cpp) or an HDF5
// file (signal_h5.cpp). Private to dexphase::record. Every call comes from one thread at a
// time (the opener, then the writer thread, then close()); none is realtime.
#pragma once

#include <sys/mman.h>

#include <algorithm>
#include <cstddef>
#include <memory>
#include <new>
#include <string>
#include <vector>

namespace dexphase::record::detail {

struct SinkColumns {
  const std::vector<std::string>* names;
  const std::vector<bool>* index;                      // index columns: integers, -1 none
  const std::vector<std::vector<std::string>>* tables;  // an index column's name table
};

// Memory for the log's buffers, its pages all present from the start: one mmap with
// MAP_POPULATE costs about half of the page faults a first pass through them would take
// one by one (page faults are dear in a virtual machine: 8 us each on the one the figures
// of docs/outputs.md come from), and a realtime producer meets none. Not zeroed by the
// caller: the kernel's pages are.
template <class T>
class PageBuffer {
 public:
  PageBuffer() = default;
  explicit PageBuffer(std::size_t count) : bytes_(std::max<std::size_t>(count, 1) * sizeof(T)) {
    void* p = ::mmap(nullptr, bytes_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_POPULATE, -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
    data_ = static_cast<T*>(p);
  }
  PageBuffer(PageBuffer&& o) noexcept : data_(o.data_), bytes_(o.bytes_) { o.data_ = nullptr; }
  PageBuffer& operator=(PageBuffer&& o) noexcept {
    if (this != &o) {
      release();
      data_ = o.data_;
      bytes_ = o.bytes_;
      o.data_ = nullptr;
    }
    return *this;
  }
  ~PageBuffer() { release(); }
  T* get() const { return data_; }
  T& operator[](std::size_t i) const { return data_[i]; }

 private:
  void release() {
    if (data_) ::munmap(data_, bytes_);
    data_ = nullptr;
  }
  T* data_ = nullptr;
  std::size_t bytes_ = 0;
};

// the writer flushes whenever a sink holds this much, and a drain stops there
constexpr std::size_t kFlushBytes = std::size_t{256} << 10;

class SignalSink {
 public:
  virtual ~SignalSink() = default;
  // One row (columns() doubles) into the pending buffer.
  virtual void add_row(const double* row) = 0;
  // What waits for flush(), in bytes.
  virtual std::size_t pending_bytes() const = 0;
  // Write every pending row to the file; false (and `error` set) when it could not. The
  // pending rows are dropped either way: the writer must keep draining the ring.
  virtual bool flush(std::string& error) = 0;
  // Release the file; false (and `error` set) when closing failed.
  virtual bool close(std::string& error) = 0;
};

// Both throw std::runtime_error naming `path` and what went wrong. The HDF5 sink lives in
// the module libdexphase_record_h5.so (signal_h5.cpp), loaded at the first call.
std::unique_ptr<SignalSink> make_csv_sink(const std::string& path, const SinkColumns& columns, int significant_digits);
std::unique_ptr<SignalSink> make_h5_sink(const std::string& path, const SinkColumns& columns);

// The module's entry points: a new sink (the caller owns it) or a throw as above; and a
// signals.h5 read back whole (its column names, and per column its values), or a throw
// naming the file and what is wrong with it.
using MakeSinkFn = SignalSink* (*)(const std::string& path, const SinkColumns& columns);
using ReadTableFn = void (*)(const std::string& path, std::vector<std::string>& names,
                             std::vector<std::vector<double>>& columns);
#define DEXPHASE_RECORD_H5_ENTRY "dexphase_record_make_h5_sink_v1"
#define DEXPHASE_RECORD_H5_READ_ENTRY "dexphase_record_read_h5_v1"

// The module's reader (loaded as make_h5_sink loads it); throws std::runtime_error.
void read_h5_table(const std::string& path, std::vector<std::string>& names, std::vector<std::vector<double>>& columns);


}  // namespace dexphase::record::detail
