#include "dexphase/hil/session_log.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "dexphase/control/core/task.hpp"

namespace dexphase::hil {

namespace {

double seconds(std::chrono::nanoseconds t) { return static_cast<double>(t.count()) * 1e-9; }

std::chrono::nanoseconds wall_now() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return std::chrono::seconds(ts.tv_sec) + std::chrono::nanoseconds(ts.tv_nsec);
}

std::string quoted(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    switch (c) {
      case '"': o += "\\\""; break;
      case '\\': o += "\\\\"; break;
      case '\n': o += "\\n"; break;
      case '\t': o += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char b[8];
          std::snprintf(b, sizeof b, "\\u%04x", c);
          o += b;
        } else {
          o += c;
        }
    }
  }
  return o + "\"";
}

std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

// seconds since the epoch, to the microsecond
std::string wall(std::chrono::nanoseconds t) {
  char b[40];
  std::snprintf(b, sizeof b, "%.6f", seconds(t));
  return b;
}

}  // namespace

SessionLog::SessionLog(const SessionLogOptions& options) : options_(options) { ring_.resize(options.capacity); }

SessionLog::~SessionLog() {
  try {
    close("");
  } catch (...) {
  }
}

void SessionLog::set_task(const control::Task* task) { task_ = task; }

void SessionLog::open(const std::string& path) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error("cannot create " + path + ": " + std::strerror(errno));
  stop_ = false;
  writer_ = std::thread([this] { writer_loop(); });
}

bool SessionLog::push(const LogEntry& e) {
  const std::uint64_t head = head_.load(std::memory_order_relaxed);
  if (head - tail_.load(std::memory_order_acquire) >= ring_.size()) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  LogEntry& slot = ring_[head % ring_.size()];
  slot = e;
  if (slot.wall.count() == 0) slot.wall = wall_now();
  head_.store(head + 1, std::memory_order_release);
  return true;
}

void SessionLog::session(std::chrono::nanoseconds t, const char* state, const char* reason) {
  LogEntry e;
  e.kind = LogEntry::Kind::kSession;
  e.t = t;
  e.text = state;
  e.reason = reason;
  push(e);
}

void SessionLog::watchdog(std::chrono::nanoseconds t, const char* reason, double age_s) {
  LogEntry e;
  e.kind = LogEntry::Kind::kWatchdog;
  e.t = t;
  e.text = reason;
  e.a = age_s;
  push(e);
}

void SessionLog::record(const control::Record& r) {
  LogEntry e;
  e.kind = LogEntry::Kind::kRecord;
  e.t = r.t;
  e.record = r;
  push(e);
}

void SessionLog::note(const std::string& kind, std::chrono::nanoseconds t, const std::string& text) {
  std::string line = "{\"kind\":" + quoted(kind) + ",\"t\":" + num(seconds(t)) + ",\"wall\":" +
                     wall(wall_now()) + ",\"text\":" + quoted(text) + "}\n";
  {
    std::lock_guard<std::mutex> lock(notes_mutex_);
    notes_.push_back(std::move(line));
  }
  wake_.notify_one();
}

std::string SessionLog::format(const LogEntry& e) const {
  std::string s = "{\"kind\":";
  const std::string times = ",\"t\":" + num(seconds(e.t)) + ",\"wall\":" + wall(e.wall);
  switch (e.kind) {
    case LogEntry::Kind::kSession:
      s += "\"session\"" + times + ",\"state\":" + quoted(e.text ? e.text : "") +
           ",\"reason\":" + (e.reason ? quoted(e.reason) : std::string("null"));
      break;
    case LogEntry::Kind::kWatchdog:
      s += "\"watchdog\"" + times + ",\"reason\":" + quoted(e.text ? e.text : "") + ",\"age_s\":" + num(e.a);
      break;
    case LogEntry::Kind::kTiming:
      s += "\"timing\"" + times + ",\"cycles\":" + num(e.a) + ",\"missed\":" + num(e.b) +
           ",\"wake_max_us\":" + num(e.c) + ",\"compute_max_us\":" + num(e.d) + ",\"rtt_max_us\":" + num(e.e);
      break;
    case LogEntry::Kind::kCommandRefused: {
      // a NaN or an infinity is no JSON number: written as a string
      const std::string value = e.has_n              ? std::to_string(e.n)
                                : std::isfinite(e.b) ? num(e.b)
                                                     : quoted(std::isnan(e.b) ? "nan" : e.b > 0 ? "inf" : "-inf");
      s += "\"command_refused\"" + times + ",\"reason\":" + quoted(e.text ? e.text : "") +
           ",\"field\":" + quoted(e.reason ? e.reason : "") + ",\"dof\":" + num(e.a) + ",\"value\":" + value +
           ",\"limit\":" + (std::isfinite(e.c) ? num(e.c) : std::string("null")) + ",\"count\":" + num(e.d);
      break;
    }
    case LogEntry::Kind::kCommandsRefused:
      s += "\"commands_refused\"" + times + ",\"wrong_session\":" + num(e.a) + ",\"stale_sequence\":" + num(e.b) +
           ",\"size_mismatch\":" + num(e.c) + ",\"non_finite\":" + num(e.d) + ",\"out_of_range\":" + num(e.e) + ",\"wrong_sender\":" + std::to_string(e.n);
      break;
    case LogEntry::Kind::kRecord: {
      const control::Record& r = e.record;
      auto phase = [&](int i) -> std::string {
        if (i < 0) return "null";
        if (task_ && i < static_cast<int>(task_->phases().size()))
          return quoted(task_->phases()[static_cast<std::size_t>(i)]->name());
        return std::to_string(i);
      };
      auto event = [&](control::EventIndex i) -> std::string {
        if (!i.is_valid()) return "null";
        if (task_ && i < static_cast<int>(task_->event_names().size())) return quoted(task_->event_name(i));
        return std::to_string(i);
      };
      s += quoted(control::to_string(r.kind)) + ",\"t\":" + num(seconds(r.t)) + ",\"wall\":" + wall(e.wall);
      s += ",\"phase\":" + phase(r.phase);
      switch (r.kind) {
        case control::RecordKind::kCommit:
        case control::RecordKind::kAlert:
        case control::RecordKind::kAlertCancel:
        case control::RecordKind::kBudgetSpent:
          s += ",\"event\":" + event(r.event) + ",\"confidence\":" + num(r.confidence);
          if (r.kind == control::RecordKind::kCommit) {
            std::string to = phase(r.phase_to);
            if (r.phase_to < 0 && task_ && r.outcome >= 0) to = quoted("outcome:" + task_->outcome_name(r.outcome));
            s += ",\"to\":" + to;
          }
          break;
        case control::RecordKind::kViolation:
          s += ",\"constraint\":" + std::to_string(r.constraint) + ",\"value\":" + num(r.value) +
               ",\"limit\":" + num(r.limit) + ",\"limit_kind\":" + (r.hard ? "\"hard\"" : "\"soft\"");
          break;
        case control::RecordKind::kTaskEnd:
          s += ",\"outcome\":" + (task_ && r.outcome >= 0 ? quoted(task_->outcome_name(r.outcome)) : std::string("null"));
          break;
        case control::RecordKind::kSafePhase:
        case control::RecordKind::kStartupEnd: break;
      }
      break;
    }
  }
  return s + "}\n";
}

void SessionLog::drain(std::string& buf) {
  {
    std::lock_guard<std::mutex> lock(notes_mutex_);
    for (std::string& n : notes_) buf += n;
    lines_.fetch_add(notes_.size(), std::memory_order_relaxed);
    notes_.clear();
  }
  const std::uint64_t head = head_.load(std::memory_order_acquire);
  std::uint64_t tail = tail_.load(std::memory_order_relaxed);
  for (; tail < head; ++tail) {
    buf += format(ring_[tail % ring_.size()]);
    lines_.fetch_add(1, std::memory_order_relaxed);
  }
  tail_.store(tail, std::memory_order_release);
}

void SessionLog::write_all(const std::string& buf) {
  std::lock_guard<std::mutex> lock(write_mutex_);
  std::size_t off = 0;
  while (off < buf.size() && fd_ >= 0) {
    const ssize_t n = ::write(fd_, buf.data() + off, buf.size() - off);
    if (n < 0) {
      if (errno == EINTR) continue;
      return;
    }
    off += static_cast<std::size_t>(n);
  }
}

void SessionLog::writer_loop() {
  std::string buf;
  auto last_flush = std::chrono::steady_clock::now();
  while (!stop_.load()) {
    {
      std::unique_lock<std::mutex> lock(wake_mutex_);
      wake_.wait_for(lock, std::chrono::duration<double>(options_.poll_period_s));
    }
    drain(buf);
    const auto now = std::chrono::steady_clock::now();
    if (!buf.empty() && (now - last_flush >= std::chrono::duration<double>(options_.flush_period_s) || buf.size() > 65536)) {
      write_all(buf);
      buf.clear();
      last_flush = now;
    }
  }
  drain(buf);
  write_all(buf);
}

void SessionLog::close(const std::string& reason, const std::string& extra) {
  if (fd_ < 0) return;
  // the writer drains every entry first; the end line is the last one
  stop_ = true;
  wake_.notify_one();
  if (writer_.joinable()) writer_.join();
  if (!reason.empty() || !extra.empty()) {
    std::string line = "{\"kind\":\"end\",\"wall\":" + wall(wall_now()) + ",\"reason\":" + quoted(reason);
    if (!extra.empty()) line += "," + extra;
    line += "}\n";
    write_all(line);
    lines_.fetch_add(1, std::memory_order_relaxed);
  }
  std::lock_guard<std::mutex> lock(write_mutex_);
  ::close(fd_);
  fd_ = -1;
}

}  // namespace dexphase::hil
