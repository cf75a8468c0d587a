#include "dexphase/record/signal_log.hpp"

#include <dlfcn.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "csv_number.hpp"
#include "signal_sink.hpp"

namespace dexphase::record {

const char* signal_format_name(SignalFormat f) { return f == SignalFormat::kHdf5 ? "h5" : "csv"; }

std::size_t signal_ring_rows(double duration_s, double rate_hz, std::size_t most) {
  if (!(duration_s > 0.0) || !(rate_hz > 0.0) || !std::isfinite(duration_s * rate_hz)) return most;
  const double rows = std::ceil(duration_s * rate_hz) + 2.0;  // the first and last tick
  return rows < static_cast<double>(most) ? std::max<std::size_t>(static_cast<std::size_t>(rows), 1) : most;
}

namespace detail {
namespace {

// CSV: a header line, then one line per row; see signal_log.hpp. A column's text is
// kept with the bits of its value: a value that repeats (a gain, a phase, a flag) is
// copied, not formatted again.
class CsvSink final : public SignalSink {
 public:
  CsvSink(const std::string& path, const SinkColumns& columns, int digits)
      : index_(columns.index->begin(), columns.index->end()), digits_(digits), last_(columns.names->size()) {
    // a row's longest text: every number at its longest and its separator, and room for
    // the fixed-size copies of add_row
    row_room_ = index_.size() * (kTextRoom + 1) + 64;
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd_ < 0) throw std::runtime_error(path + ": cannot create: " + std::strerror(errno));
    std::string header;
    const std::vector<std::string>& names = *columns.names;
    for (std::size_t i = 0; i < names.size(); ++i) header += (i ? "," : "") + names[i];
    header += "\n";
    reserve(std::max<std::size_t>(header.size(), kFlushBytes + row_room_));
    std::memcpy(buf_.get(), header.data(), header.size());
    size_ = header.size();
    std::string error;
    if (!flush(error)) {
      ::close(fd_);
      fd_ = -1;
      throw std::runtime_error(path + ": " + error);
    }
    for (Text& t : last_) t.text[0] = '0';  // +0.0 (bits 0) reads "0" in either kind of column
  }
  ~CsvSink() override {
    if (fd_ >= 0) ::close(fd_);
  }

  void add_row(const double* r) override {
    if (size_ + row_room_ > capacity_) reserve(std::max(2 * capacity_, size_ + row_room_));
    char* out = buf_.get() + size_;
    const std::size_t n = index_.size();
    for (std::size_t c = 0; c < n; ++c) {
      Text& t = last_[c];
      const std::uint64_t bits = std::bit_cast<std::uint64_t>(r[c]);
      if (bits != t.bits) {
        t.bits = bits;
        t.size = static_cast<std::uint32_t>(format(r[c], index_[c] != 0, t.text) - t.text);
      }
      std::memcpy(out, t.text, kTextRoom);  // the text and what follows it, overwritten next
      out += t.size;
      *out++ = ',';
    }
    out[-1] = '\n';
    size_ = static_cast<std::size_t>(out - buf_.get());
  }

  std::size_t pending_bytes() const override { return size_; }

  bool flush(std::string& error) override {
    std::size_t off = 0;
    bool ok = true;
    while (off < size_) {
      const ssize_t w = ::write(fd_, buf_.get() + off, size_ - off);
      if (w < 0) {
        if (errno == EINTR) continue;
        error = std::string("write failed: ") + std::strerror(errno);
        ok = false;
        break;
      }
      off += static_cast<std::size_t>(w);
    }
    size_ = 0;
    return ok;
  }

  bool close(std::string& error) override {
    const int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0) {
      error = std::string("close failed: ") + std::strerror(errno);
      return false;
    }
    return true;
  }

 private:
  // a number's text is at most 24 characters ("-1.2345678901234567e-308"); add_row copies
  // this many, whatever the length
  static constexpr std::size_t kTextRoom = 32;
  struct Text {
    std::uint64_t bits = 0;
    std::uint32_t size = 1;
    char text[kNumberChars];  // format_general's room
  };

  // index columns as integers; `nan`, `inf`, `-inf` as such
  char* format(double v, bool index, char* out) const {
    if (std::isnan(v)) return copy(out, "nan");
    if (std::isinf(v)) return v > 0 ? copy(out, "inf") : copy(out, "-inf");
    if (index) return std::to_chars(out, out + kNumberChars, static_cast<long long>(v)).ptr;
    return format_general(v, digits_, out);
  }
  static char* copy(char* out, const char* s) {
    const std::size_t n = std::strlen(s);
    std::memcpy(out, s, n);
    return out + n;
  }

  void reserve(std::size_t capacity) {
    PageBuffer<char> grown(capacity);
    if (size_) std::memcpy(grown.get(), buf_.get(), size_);
    buf_ = std::move(grown);
    capacity_ = capacity;
  }

  std::vector<char> index_;  // per column: an index column (bytes, not std::vector<bool>'s bits)
  int digits_;
  int fd_ = -1;
  std::vector<Text> last_;  // per column: the last value and its text
  std::size_t row_room_ = 0;
  PageBuffer<char> buf_;
  std::size_t size_ = 0, capacity_ = 0;
};

}  // namespace

std::unique_ptr<SignalSink> make_csv_sink(const std::string& path, const SinkColumns& columns, int significant_digits) {
  return std::make_unique<CsvSink>(path, columns, significant_digits);
}

namespace {

// The HDF5 module, loaded once per process (never unloaded): the entry point, or why not.
// Looked for at $DEXPHASE_RECORD_H5_MODULE when set, else beside the executable
// (../lib/dexphase/) and in the installed library folder.
struct H5Module {
  MakeSinkFn make = nullptr;
  ReadTableFn read = nullptr;
  std::string error;
};

const H5Module& h5_module() {
  static const H5Module module = [] {
    H5Module m;
    std::vector<std::string> tried;
    std::vector<std::string> candidates;
    std::error_code ec;
    if (const char* env = std::getenv("DEXPHASE_RECORD_H5_MODULE"); env && *env) {
      candidates.emplace_back(env);  // the user's choice, and nothing else
    } else {
      const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
      if (!ec) candidates.push_back((exe.parent_path().parent_path() / "lib/dexphase/libdexphase_record_h5.so").string());
      candidates.emplace_back(DEXPHASE_RECORD_H5_MODULE_INSTALLED);
    }
    for (const std::string& c : candidates) {
      if (!std::filesystem::exists(c, ec)) {
        tried.push_back(c + " (absent)");
        continue;
      }
      void* handle = ::dlopen(c.c_str(), RTLD_LAZY | RTLD_LOCAL);
      if (!handle) {
        const char* e = ::dlerror();
        tried.push_back(c + " (" + (e ? e : "dlopen failed") + ")");
        continue;
      }
      m.make = reinterpret_cast<MakeSinkFn>(::dlsym(handle, DEXPHASE_RECORD_H5_ENTRY));
      m.read = reinterpret_cast<ReadTableFn>(::dlsym(handle, DEXPHASE_RECORD_H5_READ_ENTRY));
      if (m.make && m.read) return m;
      m.make = nullptr;
      m.read = nullptr;
      tried.push_back(c + " (no entry points " DEXPHASE_RECORD_H5_ENTRY ", " DEXPHASE_RECORD_H5_READ_ENTRY
                          ": another version of dexphase)");
    }
    m.error = "HDF5 signal files need the module libdexphase_record_h5.so; tried";
    for (std::size_t i = 0; i < tried.size(); ++i) m.error += (i ? ", " : " ") + tried[i];
    return m;
  }();
  return module;
}

}  // namespace

std::unique_ptr<SignalSink> make_h5_sink(const std::string& path, const SinkColumns& columns) {
  const H5Module& m = h5_module();
  if (!m.make) throw std::runtime_error(path + ": " + m.error);
  return std::unique_ptr<SignalSink>(m.make(path, columns));
}

void read_h5_table(const std::string& path, std::vector<std::string>& names, std::vector<std::vector<double>>& columns) {
  const H5Module& m = h5_module();
  if (!m.read) throw std::runtime_error(path + ": " + m.error);
  m.read(path, names, columns);
}

}  // namespace detail

SignalLog::SignalLog(const SignalLogOptions& options) : options_(options) {
  if (options.capacity_rows == 0) throw std::invalid_argument("SignalLog: capacity_rows must be > 0");
  if (!(options.flush_period_s > 0.0) || !(options.poll_period_s > 0.0))
    throw std::invalid_argument("SignalLog: poll_period_s and flush_period_s must be > 0");
  if (options.significant_digits < 1 || options.significant_digits > 17)
    throw std::invalid_argument("SignalLog: significant_digits must be in [1, 17]");
}

SignalLog::~SignalLog() {
  try {
    close();
  } catch (const std::exception&) {
    // a destructor cannot report; close() explicitly to see write errors
  }
}

int SignalLog::add_column(const std::string& name) {
  if (is_open()) throw std::invalid_argument("SignalLog: column `" + name + "` added after open()");
  if (name.empty()) throw std::invalid_argument("SignalLog: empty column name");
  if (name.find_first_of(",\"\n\r") != std::string::npos)
    throw std::invalid_argument("SignalLog: column name `" + name + "` holds a comma, quote or newline");
  if (column(name) >= 0) throw std::invalid_argument("SignalLog: duplicate column `" + name + "`");
  names_.push_back(name);
  tables_.emplace_back();
  index_.push_back(false);
  row_.push_back(0.0);
  return static_cast<int>(names_.size()) - 1;
}

int SignalLog::add_index_column(const std::string& name, std::vector<std::string> names) {
  const int c = add_column(name);
  tables_[static_cast<std::size_t>(c)] = std::move(names);
  index_[static_cast<std::size_t>(c)] = true;
  row_[static_cast<std::size_t>(c)] = -1.0;
  return c;
}

int SignalLog::column(const std::string& name) const {
  for (std::size_t i = 0; i < names_.size(); ++i)
    if (names_[i] == name) return static_cast<int>(i);
  return -1;
}

void SignalLog::open(const std::string& path) {
  if (is_open()) throw std::runtime_error("SignalLog: already open (" + path_ + ")");
  const detail::SinkColumns columns{&names_, &index_, &tables_};
  sink_ = options_.format == SignalFormat::kHdf5 ? detail::make_h5_sink(path, columns)
                                                 : detail::make_csv_sink(path, columns, options_.significant_digits);
  path_ = path;
  // every page present before the first row (signal_sink.hpp)
  ring_ = std::make_unique<detail::PageBuffer<double>>(options_.capacity_rows * names_.size());
  stop_.store(false);
  writer_ = std::thread([this] { writer_loop(); });
}

bool SignalLog::commit() {
  const std::uint64_t head = head_.load(std::memory_order_relaxed);
  std::uint64_t tail = tail_.load(std::memory_order_acquire);
  if (!sink_) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  if (head - tail >= options_.capacity_rows) {
    if (!options_.wait_when_full) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    // not realtime: ask the writer to drain now, and wait for a slot
    while (head - tail >= options_.capacity_rows) {
      hurry_.store(true, std::memory_order_release);
      wake_.notify_one();
      std::this_thread::sleep_for(std::chrono::microseconds(200));
      tail = tail_.load(std::memory_order_acquire);
    }
  }
  const std::size_t n = names_.size();
  std::memcpy(&(*ring_)[(head % options_.capacity_rows) * n], row_.data(), n * sizeof(double));
  head_.store(head + 1, std::memory_order_release);
  // a producer that may wait may also wake the writer: at half a ring, so that the ring
  // need not hold what comes in a whole poll period (and its pages cost less)
  if (options_.wait_when_full && head + 1 - tail == (options_.capacity_rows + 1) / 2) {
    hurry_.store(true, std::memory_order_release);
    wake_.notify_one();
  }
  return true;
}

bool SignalLog::drain(std::size_t& rows) {
  const std::uint64_t head = head_.load(std::memory_order_acquire);
  std::uint64_t tail = tail_.load(std::memory_order_relaxed);
  const std::size_t n = names_.size();
  while (tail < head) {
    sink_->add_row(&(*ring_)[(tail % options_.capacity_rows) * n]);
    ++rows;
    // hand the slot back at once, so a long drain does not fill the ring
    tail_.store(++tail, std::memory_order_release);
    if (sink_->pending_bytes() >= detail::kFlushBytes) return tail < head;
  }
  return false;
}

void SignalLog::writer_loop() {
  using clock = std::chrono::steady_clock;
  const auto poll = std::chrono::duration<double>(options_.poll_period_s);
  const auto flush = std::chrono::duration<double>(options_.flush_period_s);
  std::size_t pending = 0;
  auto last_write = clock::now();
  for (;;) {
    const bool stopping = stop_.load(std::memory_order_acquire);
    hurry_.store(false, std::memory_order_relaxed);
    const bool more = drain(pending);  // the sink holds kFlushBytes and rows wait
    // whole rows only, at least every flush period, and whenever kFlushBytes wait
    const auto now = clock::now();
    if (pending > 0 &&
        (stopping || more || now - last_write >= flush || sink_->pending_bytes() >= detail::kFlushBytes)) {
      std::string error;
      if (!sink_->flush(error) && error_.empty()) error_ = error;  // keep draining: the producer must not stall
      written_.fetch_add(error_.empty() ? pending : 0, std::memory_order_release);
      pending = 0;
      last_write = now;
    }
    if (more) continue;
    if (stopping) break;
    std::unique_lock<std::mutex> lock(wake_mutex_);
    wake_.wait_for(lock, poll, [this] {
      return stop_.load(std::memory_order_acquire) || hurry_.load(std::memory_order_acquire);
    });
  }
}

void SignalLog::close() {
  if (!sink_) return;
  {
    std::lock_guard<std::mutex> lock(wake_mutex_);
    stop_.store(true, std::memory_order_release);
  }
  wake_.notify_all();
  if (writer_.joinable()) writer_.join();
  std::string error;
  if (!sink_->close(error) && error_.empty()) error_ = error;
  sink_.reset();
  if (!error_.empty()) throw std::runtime_error(path_ + ": " + error_);
}

}  // namespace dexphase::record
