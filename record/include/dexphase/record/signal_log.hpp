// SignalLog: a table of named double columns, one row per control tick, written to a
// file (CSV, or HDF5 with one dataset per column) by a writer thread, off the tick path.
//
// Set-up registers the columns (plain values, or index columns whose integer values
// name entries of a table, e.g. the active phase), then `open` writes the header and
// starts the writer. Per tick the producer sets values into the current row and
// `commit`s it into a preallocated single-producer/single-consumer ring: no allocation,
// no lock, no I/O. A full ring drops the row (counted in `dropped()`): the tick never
// waits for the disk. A producer that is not realtime (a simulation, which must lose no
// row) sets `wait_when_full`: commit() then wakes the writer when the ring is half full
// and waits for it when the ring is full.
//
// The writer drains the ring every `poll_period_s` and writes whole rows with write(2),
// at least every `flush_period_s` while rows arrive, so a killed process loses at most the
// rows of the last flush period and the file always ends with a complete row.
//
// CSV: a header line of the column names, then one line per row; numbers in the shortest
// form that holds 9 significant digits (`inf`, `-inf`, `nan` as such), index columns as
// integers. HDF5 (signal_h5.cpp): one rows x columns dataset stored by column, appended at every
// flush in SWMR mode, so that a killed process leaves a readable file. docs/outputs.md
// describes both files.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace dexphase::record {

enum class SignalFormat { kCsv, kHdf5 };

// "csv" or "h5" (the file extension, and the name the command line uses)
const char* signal_format_name(SignalFormat f);

struct SignalLogOptions {
  std::size_t capacity_rows = 1 << 14;  // ring size: rows the writer may lag behind
  double poll_period_s = 0.02;          // writer wake-up period
  double flush_period_s = 0.25;         // longest time a committed row waits for the file
  int significant_digits = 9;           // CSV only; HDF5 keeps every bit
  SignalFormat format = SignalFormat::kCsv;
  // commit() on a full ring waits for the writer instead of dropping the row (never on a
  // realtime path: for producers that must lose nothing and may wait, a simulation)
  bool wait_when_full = false;
};

// The ring rows a run of `duration_s` at `rate_hz` needs so that the writer never holds
// the producer up: the run's rows, at most `options.capacity_rows` (not the worst case:
// a short run does not pay for a long one's buffer).
std::size_t signal_ring_rows(double duration_s, double rate_hz, std::size_t most = SignalLogOptions{}.capacity_rows);

namespace detail {
class SignalSink;
template <class T>
class PageBuffer;
}

class SignalLog {
 public:
  explicit SignalLog(const SignalLogOptions& options = {});
  ~SignalLog();  // close()
  SignalLog(const SignalLog&) = delete;
  SignalLog& operator=(const SignalLog&) = delete;

  // --- set-up (before open; not realtime) ---
  // Add a column; returns its index. Throws std::invalid_argument on a duplicate or empty
  // name, a name with a comma, quote or newline, or after open().
  int add_column(const std::string& name);
  // An index column: its values are indices into `names` (-1: none).
  int add_index_column(const std::string& name, std::vector<std::string> names);
  int column(const std::string& name) const;  // -1 when absent
  const std::vector<std::string>& column_names() const { return names_; }
  bool is_index_column(int c) const { return index_[static_cast<std::size_t>(c)]; }
  const std::vector<std::string>& index_names(int c) const { return tables_[static_cast<std::size_t>(c)]; }
  std::size_t columns() const { return names_.size(); }

  // Create (truncate) `path` in the options' format, write the header (CSV) or create the
  // datasets (HDF5), start the writer thread. Throws std::runtime_error naming the file
  // and the OS or HDF5 error.
  void open(const std::string& path);
  bool is_open() const { return sink_ != nullptr; }
  const SignalLogOptions& options() const { return options_; }

  // --- realtime (one producer thread) ---
  // Values of the current row; columns not set keep their value from the last row
  // (0 in the first).
  void set(int column, double value) { row_[static_cast<std::size_t>(column)] = value; }
  double get(int column) const { return row_[static_cast<std::size_t>(column)]; }
  double* row() { return row_.data(); }
  // Append the current row; false (and counted) when the ring is full (with
  // wait_when_full: waits for room instead, and fails only when the log is not open).
  bool commit();

  // --- any thread ---
  std::uint64_t committed() const { return head_.load(std::memory_order_acquire); }
  std::uint64_t written() const { return written_.load(std::memory_order_acquire); }  // rows handed to write(2)
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

  // Drain every committed row, write it, stop the writer and close the file (not
  // realtime). Idempotent. Throws std::runtime_error when a write failed.
  void close();

 private:
  void writer_loop();
  // rows from the ring into the sink's buffer, counted in `rows`; true when it stopped
  // with rows left because the sink holds enough for a write
  bool drain(std::size_t& rows);

  SignalLogOptions options_;
  std::vector<std::string> names_;
  std::vector<std::vector<std::string>> tables_;
  std::vector<bool> index_;
  std::vector<double> row_;
  std::unique_ptr<detail::PageBuffer<double>> ring_;  // capacity_rows x columns, its pages present
  std::atomic<std::uint64_t> head_{0};  // rows committed (producer)
  std::atomic<std::uint64_t> tail_{0};  // rows consumed (writer)
  std::atomic<std::uint64_t> written_{0};
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<bool> stop_{false};
  std::atomic<bool> hurry_{false};  // a waiting producer asks the writer to drain now
  std::mutex wake_mutex_;  // writer and close() only: the producer never takes it
  std::condition_variable wake_;
  std::string path_;
  std::unique_ptr<detail::SignalSink> sink_;
  std::string error_;  // writer-side I/O error
  std::thread writer_;
};

}  // namespace dexphase::record
