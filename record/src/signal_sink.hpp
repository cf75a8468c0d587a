// Where a SignalLog's writer thread puts its rows: a CSV file (signal_log.cpp) or an HDF5
// file (signal_h5.cpp). Private to dexphase::record. Every call comes from one thread at a
// time (the opener, then the writer thread, then close()); none is realtime.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace dexphase::record::detail {

struct SinkColumns {
  const std::vector<std::string>* names;
  const std::vector<bool>* index;                      // index columns: integers, -1 none
  const std::vector<std::vector<std::string>>* tables;  // an index column's name table
};

// the writer flushes whenever a sink holds this much, and a drain stops there
constexpr std::size_t kFlushBytes = std::size_t{1} << 20;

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
