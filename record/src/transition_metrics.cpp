#include "dexphase/record/transition_metrics.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

namespace dexphase::record {

using namespace control;  // the framework's types, whose runs this records
namespace {

double seconds(std::chrono::nanoseconds t) { return std::chrono::duration<double>(t).count(); }

// The losses of contact after sample `c` (the first contact) up to `last`, and the ripple
// from impact_window_s after contact on (TransitionMeasures).
void measure_bounce(const TransitionTrace& trace, std::size_t c, std::size_t last, const TransitionOptions& o,
                    TransitionMeasures& m) {
  const std::span<const double> t = trace.t_s, f = trace.force_n;
  int losses = 0;
  double longest = 0.0;
  for (std::size_t i = c + 1; i <= last; ++i) {
    if (f[i] > o.contact_threshold_n) continue;
    std::size_t j = i;
    while (j < last && f[j + 1] <= o.contact_threshold_n) ++j;
    const double back = j < last ? t[j + 1] : t[j];
    ++losses;
    longest = std::max(longest, back - t[i]);
    i = j;
  }
  m.contact_losses = losses;
  m.longest_contact_loss_s = longest;

  // the ripple's span: from impact_window_s after contact to `last`; each sample whose
  // whole centred window lies in it
  std::size_t a = c;
  while (a <= last && t[a] < t[c] + o.impact_window_s - 1e-12) ++a;
  if (a > last) return;
  const double half = 0.5 * o.ripple_window_s + 1e-12;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  std::size_t lo_j = a, hi_j = a;  // the window [lo_j, hi_j) of the sample i
  double sum = 0.0;
  for (std::size_t i = a; i <= last; ++i) {
    if (t[i] - t[a] < half - 2e-12 || t[last] - t[i] < half - 2e-12) continue;
    while (hi_j <= last && t[hi_j] - t[i] <= half) sum += f[hi_j++];
    while (t[i] - t[lo_j] > half) sum -= f[lo_j++];
    const double r = f[i] - sum / static_cast<double>(hi_j - lo_j);
    lo = std::min(lo, r);
    hi = std::max(hi, r);
  }
  if (lo > hi) return;  // the span is shorter than the window
  m.force_ripple_n = hi - lo;
}

}  // namespace

TransitionTimes transition_times(const std::vector<Record>& records, int phase) {
  TransitionTimes out;
  // the last commit into the phase
  int commit = -1;
  for (int i = static_cast<int>(records.size()) - 1; i >= 0; --i) {
    const Record& r = records[static_cast<std::size_t>(i)];
    if (r.kind == RecordKind::kCommit && r.phase_to == phase) {
      commit = i;
      break;
    }
  }
  if (commit < 0) return out;
  const Record& c = records[static_cast<std::size_t>(commit)];
  out.commit_t = seconds(c.t);
  out.event = c.event;
  out.from_phase = c.phase;
  // its alert: the last alert of that event in the phase left, before the commit, and after
  // the phase left was last entered
  for (int i = commit - 1; i >= 0; --i) {
    const Record& r = records[static_cast<std::size_t>(i)];
    if (r.kind == RecordKind::kCommit && r.phase_to == c.phase) break;
    if (r.kind == RecordKind::kAlert && r.event == c.event && r.phase == c.phase) {
      out.alert_t = seconds(r.t);
      break;
    }
  }
  // the end of the new phase's startup, and its exit
  for (std::size_t i = static_cast<std::size_t>(commit) + 1; i < records.size(); ++i) {
    const Record& r = records[i];
    if (r.kind == RecordKind::kStartupEnd && r.phase == phase && std::isnan(out.startup_end_t))
      out.startup_end_t = seconds(r.t);
    if ((r.kind == RecordKind::kCommit && r.phase == phase) || r.kind == RecordKind::kTaskEnd ||
        r.kind == RecordKind::kSafePhase) {
      out.exit_t = seconds(r.t);
      break;
    }
  }
  return out;
}

TransitionMeasures measure_transition(const TransitionTrace& trace, const TransitionTimes& times,
                                      const TransitionOptions& o) {
  TransitionMeasures m;
  const std::size_t n = std::min(trace.t_s.size(), trace.force_n.size());
  if (n == 0 || std::isnan(times.commit_t)) return m;
  // the sample of the commit (the last one at or before it)
  std::size_t k = 0;
  while (k + 1 < n && trace.t_s[k + 1] <= times.commit_t + 1e-12) ++k;
  // the contact episode: back from the commit over contact samples and bounces (gaps of
  // at most bounce_gap_s out of contact, the commit's own sample included); forward to the
  // first contact when there was none within bounce_gap_s before the commit
  std::size_t c = k;
  const bool touching = trace.force_n[k] > o.contact_threshold_n;
  std::size_t first = k;
  bool found = touching;
  for (std::size_t i = k + 1; i-- > 0;) {
    if (trace.force_n[i] > o.contact_threshold_n) {
      first = i;
      found = true;
    } else if (trace.t_s[first] - trace.t_s[i] > o.bounce_gap_s) {
      break;
    }
  }
  if (found) {
    c = first;
  } else {
    while (c < n && trace.force_n[c] <= o.contact_threshold_n) ++c;
    if (c == n) return m;  // no contact after the commit
  }
  m.contact_t = trace.t_s[c];
  m.commit_latency_s = times.commit_t - m.contact_t;
  if (c < trace.speed_m_per_s.size()) m.contact_speed_m_per_s = trace.speed_m_per_s[c > 0 ? c - 1 : c];
  // peaks up to the end of the window
  double impact = 0.0, peak = 0.0;
  std::size_t last = c;
  for (std::size_t i = c; i < n && trace.t_s[i] <= o.end_t; ++i) {
    const double f = trace.force_n[i];
    if (trace.t_s[i] <= m.contact_t + o.impact_window_s) impact = std::max(impact, f);
    peak = std::max(peak, f);
    last = i;
  }
  measure_bounce(trace, c, last, o, m);
  m.impact_force_n = impact;
  m.peak_force_n = peak;
  m.final_force_n = trace.force_n[last];
  m.overshoot = peak > o.target_force_n ? (peak - o.target_force_n) / o.target_force_n : 0.0;
  // settled: the last sample outside the band, then inside it to the end
  const double tol = o.band * o.target_force_n;
  std::size_t start = k;
  while (start < n && trace.t_s[start] < times.commit_t) ++start;
  if (start <= last && std::abs(trace.force_n[last] - o.target_force_n) <= tol) {
    std::size_t s = last;
    while (s > start && std::abs(trace.force_n[s - 1] - o.target_force_n) <= tol) --s;
    m.settling_time_s = std::max(0.0, trace.t_s[s] - times.commit_t);
  }
  return m;
}

std::vector<std::pair<std::string, double>> transition_metric_list(const TransitionTimes& times,
                                                                   const TransitionMeasures& m,
                                                                   const std::string& prefix) {
  std::vector<std::pair<std::string, double>> out;
  auto add = [&](const char* name, double v) {
    if (!std::isnan(v)) out.emplace_back(prefix + name, v);
  };
  add("alert_t", times.alert_t);
  add("commit_t", times.commit_t);
  add("startup_end_t", times.startup_end_t);
  add("exit_t", times.exit_t);
  add("contact_t", m.contact_t);
  add("commit_latency_s", m.commit_latency_s);
  add("contact_speed_m_per_s", m.contact_speed_m_per_s);
  add("impact_force_n", m.impact_force_n);
  add("peak_force_n", m.peak_force_n);
  add("overshoot", m.overshoot);
  add("settling_time_s", m.settling_time_s);
  add("final_force_n", m.final_force_n);
  add("contact_losses", m.contact_losses);
  add("longest_contact_loss_s", m.longest_contact_loss_s);
  add("force_ripple_n", m.force_ripple_n);
  return out;
}

}  // namespace dexphase::record
