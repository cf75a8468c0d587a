#include "dexphase/hil/timing.hpp"

#include <algorithm>
#include <cstdio>

namespace dexphase::hil {

namespace {

double us(std::chrono::nanoseconds d) { return static_cast<double>(d.count()) * 1e-3; }

Percentiles percentiles(std::vector<float> v, double max, std::uint64_t n) {
  Percentiles p;
  p.n = n;
  p.max = max;
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  auto at = [&](double q) {
    const auto i = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
    return static_cast<double>(v[std::min(i, v.size() - 1)]);
  };
  p.p50 = at(0.50);
  p.p99 = at(0.99);
  double sum = 0;
  for (float x : v) sum += x;
  p.mean = sum / static_cast<double>(v.size());
  return p;
}

}  // namespace

TimingStats::TimingStats(std::chrono::nanoseconds period, std::size_t capacity) : period_(period) {
  wake_.reserve(capacity);
  period_err_.reserve(capacity);
  compute_.reserve(capacity);
  rtt_.reserve(capacity);
}

void TimingStats::record(const CycleTiming& c) {
  ++cycles_;
  const double wake = us(c.woke - c.deadline);
  const double compute = us(c.done - c.woke);
  last_wake_us_ = wake;
  last_compute_us_ = compute;
  max_wake_ = std::max(max_wake_, wake);
  max_compute_ = std::max(max_compute_, compute);
  if (deadlines_ && c.done > c.deadline + period_) ++missed_;
  if (wake_.size() < wake_.capacity()) {
    wake_.push_back(static_cast<float>(wake));
    compute_.push_back(static_cast<float>(compute));
  }
  if (prev_woke_.count() >= 0) {
    const double err = us(c.woke - prev_woke_ - period_);
    max_period_ = std::max(max_period_, std::abs(err));
    if (period_err_.size() < period_err_.capacity()) period_err_.push_back(static_cast<float>(std::abs(err)));
  }
  prev_woke_ = c.woke;
  if (c.round_trip.count() >= 0) {
    last_rtt_us_ = us(c.round_trip);
    max_rtt_ = std::max(max_rtt_, last_rtt_us_);
    if (rtt_.size() < rtt_.capacity()) rtt_.push_back(static_cast<float>(last_rtt_us_));
  }
}

TimingSummary TimingStats::summary() const {
  TimingSummary s;
  s.period_us = us(period_);
  s.cycles = cycles_;
  s.skipped = skipped_;
  s.missed = missed_ + skipped_;
  const double all = static_cast<double>(cycles_ + skipped_);
  s.on_time_share = all > 0 ? static_cast<double>(cycles_ - std::min(cycles_, missed_)) / all : 1.0;
  s.wake_latency = percentiles(wake_, max_wake_, cycles_);
  s.period_error = percentiles(period_err_, max_period_, cycles_ > 0 ? cycles_ - 1 : 0);
  s.compute = percentiles(compute_, max_compute_, cycles_);
  s.round_trip = percentiles(rtt_, max_rtt_, rtt_.size());
  return s;
}

std::vector<std::pair<std::string, double>> TimingSummary::metrics() const {
  std::vector<std::pair<std::string, double>> m = {
      {"timing.period_us", period_us},
      {"timing.cycles", static_cast<double>(cycles)},
      {"timing.missed_deadlines", static_cast<double>(missed)},
      {"timing.skipped_deadlines", static_cast<double>(skipped)},
      {"timing.on_time_share", on_time_share},
  };
  auto add = [&](const char* name, const Percentiles& p) {
    m.push_back({std::string("timing.") + name + "_p50_us", p.p50});
    m.push_back({std::string("timing.") + name + "_p99_us", p.p99});
    m.push_back({std::string("timing.") + name + "_max_us", p.max});
  };
  add("wake_latency", wake_latency);
  add("period_jitter", period_error);
  add("compute", compute);
  add("round_trip", round_trip);
  m.push_back({"timing.round_trips", static_cast<double>(round_trip.n)});
  return m;
}

std::string TimingSummary::table() const {
  char buf[1024];
  std::string out;
  std::snprintf(buf, sizeof buf, "cycles %llu at %.0f us, on time %.3f %% (missed %llu, skipped %llu)\n",
                static_cast<unsigned long long>(cycles), period_us, 100.0 * on_time_share,
                static_cast<unsigned long long>(missed), static_cast<unsigned long long>(skipped));
  out += buf;
  std::snprintf(buf, sizeof buf, "%-26s %10s %10s %10s\n", "(us)", "p50", "p99", "max");
  out += buf;
  auto row = [&](const char* name, const Percentiles& p) {
    std::snprintf(buf, sizeof buf, "%-26s %10.1f %10.1f %10.1f\n", name, p.p50, p.p99, p.max);
    out += buf;
  };
  row("wake latency (vs deadline)", wake_latency);
  row("period jitter |dT - T|", period_error);
  row("compute", compute);
  row("command->state round trip", round_trip);
  return out;
}

}  // namespace dexphase::hil
