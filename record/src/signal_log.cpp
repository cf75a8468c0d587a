#include "dexphase/record/signal_log.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace dexphase::record {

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

void SignalLog::open(const std::string& csv_path) {
  if (is_open()) throw std::runtime_error("SignalLog: already open (" + path_ + ")");
  const int fd = ::open(csv_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(csv_path + ": cannot create: " + std::strerror(errno));
  fd_ = fd;
  path_ = csv_path;
  ring_.assign(options_.capacity_rows * names_.size(), 0.0);
  std::string header;
  for (std::size_t i = 0; i < names_.size(); ++i) header += (i ? "," : "") + names_[i];
  header += "\n";
  if (!write_all(header)) {
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error(csv_path + ": " + error_);
  }
  stop_.store(false);
  writer_ = std::thread([this] { writer_loop(); });
}

bool SignalLog::commit() {
  const std::uint64_t head = head_.load(std::memory_order_relaxed);
  const std::uint64_t tail = tail_.load(std::memory_order_acquire);
  if (fd_ < 0 || head - tail >= options_.capacity_rows) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  const std::size_t n = names_.size();
  std::memcpy(&ring_[(head % options_.capacity_rows) * n], row_.data(), n * sizeof(double));
  head_.store(head + 1, std::memory_order_release);
  return true;
}

std::size_t SignalLog::drain(std::string& buf) {
  const std::uint64_t head = head_.load(std::memory_order_acquire);
  std::uint64_t tail = tail_.load(std::memory_order_relaxed);
  const std::size_t n = names_.size();
  const std::size_t start = tail;
  char num[64];
  for (; tail < head; ++tail) {
    const double* r = &ring_[(tail % options_.capacity_rows) * n];
    for (std::size_t c = 0; c < n; ++c) {
      if (c) buf += ',';
      const double v = r[c];
      if (index_[c] && std::isfinite(v)) {
        const auto res = std::to_chars(num, num + sizeof num, static_cast<long long>(v));
        buf.append(num, res.ptr);
      } else if (std::isnan(v)) {
        buf += "nan";
      } else if (std::isinf(v)) {
        buf += v > 0 ? "inf" : "-inf";
      } else {
        const auto res = std::to_chars(num, num + sizeof num, v, std::chars_format::general, options_.significant_digits);
        buf.append(num, res.ptr);
      }
    }
    buf += '\n';
    // hand the slot back at once, so a long drain does not fill the ring
    tail_.store(tail + 1, std::memory_order_release);
  }
  return static_cast<std::size_t>(tail - start);
}

bool SignalLog::write_all(const std::string& buf) {
  std::size_t off = 0;
  while (off < buf.size()) {
    const ssize_t w = ::write(fd_, buf.data() + off, buf.size() - off);
    if (w < 0) {
      if (errno == EINTR) continue;
      error_ = std::string("write failed: ") + std::strerror(errno);
      return false;
    }
    off += static_cast<std::size_t>(w);
  }
  return true;
}

void SignalLog::writer_loop() {
  using clock = std::chrono::steady_clock;
  const auto poll = std::chrono::duration<double>(options_.poll_period_s);
  const auto flush = std::chrono::duration<double>(options_.flush_period_s);
  std::string buf;
  buf.reserve(1 << 20);
  std::size_t pending = 0;
  auto last_write = clock::now();
  for (;;) {
    const bool stopping = stop_.load(std::memory_order_acquire);
    pending += drain(buf);
    // whole rows only, at least every flush period, and whenever 1 MB is waiting
    const auto now = clock::now();
    if (!buf.empty() && (stopping || now - last_write >= flush || buf.size() >= (1u << 20))) {
      if (error_.empty() && !write_all(buf)) {
        // keep draining (the producer must not stall), but stop writing
      }
      written_.fetch_add(pending, std::memory_order_release);
      pending = 0;
      buf.clear();
      last_write = now;
    }
    if (stopping) break;
    std::unique_lock<std::mutex> lock(wake_mutex_);
    wake_.wait_for(lock, poll, [this] { return stop_.load(std::memory_order_acquire); });
  }
}

void SignalLog::close() {
  if (fd_ < 0) return;
  {
    std::lock_guard<std::mutex> lock(wake_mutex_);
    stop_.store(true, std::memory_order_release);
  }
  wake_.notify_all();
  if (writer_.joinable()) writer_.join();
  const bool failed = !error_.empty();
  if (::close(fd_) != 0 && !failed) error_ = std::string("close failed: ") + std::strerror(errno);
  fd_ = -1;
  if (!error_.empty()) throw std::runtime_error(path_ + ": " + error_);
}

}  // namespace dexphase::record
