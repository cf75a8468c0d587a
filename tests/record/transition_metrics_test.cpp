// transition_metrics: the times of a Figure 5 transition from records, and the force
// measures from a synthetic trace whose answers are known.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <vector>

#include "dexphase/record/transition_metrics.hpp"

namespace dexphase::control {
namespace {

using namespace record;  // the transition metrics

using std::chrono::milliseconds;

Record at(RecordKind kind, int ms, int phase, int event = -1, int to = -1) {
  Record r;
  r.kind = kind;
  r.t = milliseconds(ms);
  r.phase = control::PhaseIndex(phase);
  r.event = control::EventIndex(event);
  r.phase_to = control::PhaseIndex(to);
  return r;
}

constexpr int kLower = 3, kPlace = 4, kContact = 7, kOther = 8;

TEST(TransitionTimes, TheLastCommitIntoThePhaseWithItsAlertAndStartupEnd) {
  const std::vector<Record> records = {
      at(RecordKind::kAlert, 100, kLower, kContact),         // an earlier visit of Lower
      at(RecordKind::kCommit, 150, kLower, kOther, 2),       // left Lower for phase 2
      at(RecordKind::kCommit, 300, 2, kOther, kLower),       // back into Lower
      at(RecordKind::kAlert, 400, kLower, kOther),           // another event's alert
      at(RecordKind::kAlert, 450, kLower, kContact),         // this one counts
      at(RecordKind::kCommit, 520, kLower, kContact, kPlace),
      at(RecordKind::kStartupEnd, 670, kPlace),
      at(RecordKind::kCommit, 1170, kPlace, kOther, -1),
      at(RecordKind::kTaskEnd, 1170, 0),
  };
  const TransitionTimes t = transition_times(records, kPlace);
  EXPECT_DOUBLE_EQ(t.alert_t, 0.45);
  EXPECT_DOUBLE_EQ(t.commit_t, 0.52);
  EXPECT_DOUBLE_EQ(t.startup_end_t, 0.67);
  EXPECT_DOUBLE_EQ(t.exit_t, 1.17);
  EXPECT_EQ(t.event, kContact);
  EXPECT_EQ(t.from_phase, kLower);
}

TEST(TransitionTimes, AnAlertFromAnEarlierVisitDoesNotCount) {
  const std::vector<Record> records = {
      at(RecordKind::kAlert, 100, kLower, kContact),
      at(RecordKind::kCommit, 150, kLower, kOther, 2),
      at(RecordKind::kCommit, 300, 2, kOther, kLower),
      at(RecordKind::kCommit, 520, kLower, kContact, kPlace),
  };
  const TransitionTimes t = transition_times(records, kPlace);
  EXPECT_DOUBLE_EQ(t.commit_t, 0.52);
  EXPECT_TRUE(std::isnan(t.alert_t));
  EXPECT_TRUE(std::isnan(t.startup_end_t));
  EXPECT_TRUE(std::isnan(t.exit_t));
}

TEST(TransitionTimes, NoCommitNoTimes) {
  const TransitionTimes t = transition_times({at(RecordKind::kAlert, 100, kLower, kContact)}, kPlace);
  EXPECT_TRUE(std::isnan(t.commit_t));
  EXPECT_TRUE(std::isnan(measure_transition({}, t, {}).contact_t));
}

// 1 kHz: free until 0.500 s, an impact pulse of 3 ms peaking at 0.9 N, then a ramp to
// 2.08 N at 0.650 s, then 2.0 N from 0.700 s on; the commit at 0.510 s.
struct Trace {
  std::vector<double> t, f, v;
  Trace() {
    for (int i = 0; i <= 1200; ++i) {
      const double ti = i * 1e-3;
      double fi = 0.0;
      if (i >= 500 && i < 503) fi = (i == 501) ? 0.9 : 0.5;
      else if (i >= 503 && i < 650) fi = 0.3 + (2.08 - 0.3) * (i - 503) / 147.0;
      else if (i >= 650 && i < 700) fi = 2.08;
      else if (i >= 700) fi = 2.0;
      t.push_back(ti);
      f.push_back(fi);
      v.push_back(i < 500 ? 0.005 : 0.0);
    }
  }
};

TEST(MeasureTransition, ContactImpactPeakOvershootAndSettling) {
  const Trace tr;
  TransitionTimes times;
  times.commit_t = 0.510;
  TransitionOptions o;
  o.target_force_n = 2.0;
  o.band = 0.05;
  const TransitionMeasures m = measure_transition({tr.t, tr.f, tr.v}, times, o);
  EXPECT_NEAR(m.contact_t, 0.500, 1e-12);
  EXPECT_NEAR(m.commit_latency_s, 0.010, 1e-12);
  EXPECT_NEAR(m.contact_speed_m_per_s, 0.005, 1e-12);
  EXPECT_NEAR(m.impact_force_n, 0.9, 1e-12);  // the ramp has not reached 0.9 N within 20 ms
  EXPECT_NEAR(m.peak_force_n, 2.08, 1e-12);
  EXPECT_NEAR(m.overshoot, 0.04, 1e-12);
  EXPECT_NEAR(m.final_force_n, 2.0, 1e-12);
  // within 1.9..2.1 from the first ramp sample >= 1.9 N on: i = 503 + ceil(1.6/1.78*147) = 636
  EXPECT_NEAR(m.settling_time_s, 0.636 - 0.510, 1e-9);
}

TEST(MeasureTransition, TheWindowEndsWhereThePhaseEnded) {
  Trace tr;
  for (std::size_t i = 1000; i < tr.f.size(); ++i) tr.f[i] = 5.0;  // after the phase: not measured
  TransitionTimes times;
  times.commit_t = 0.510;
  TransitionOptions o;
  o.end_t = 0.999;
  const TransitionMeasures m = measure_transition({tr.t, tr.f, {}}, times, o);
  EXPECT_NEAR(m.peak_force_n, 2.08, 1e-12);
  EXPECT_TRUE(std::isnan(m.contact_speed_m_per_s));
  o.end_t = 2.0;
  const TransitionMeasures all = measure_transition({tr.t, tr.f, {}}, times, o);
  EXPECT_NEAR(all.peak_force_n, 5.0, 1e-12);
  EXPECT_TRUE(std::isnan(all.settling_time_s));  // ends outside the band: never settled
}

TEST(MeasureTransition, ABounceBeforeTheCommitBelongsToTheSameContact) {
  Trace tr;
  for (int i = 480; i < 485; ++i) tr.f[static_cast<std::size_t>(i)] = 0.4;  // first touch at 0.480 s, then 15 ms off
  TransitionTimes times;
  times.commit_t = 0.510;
  EXPECT_NEAR(measure_transition({tr.t, tr.f, {}}, times, {}).contact_t, 0.480, 1e-12);
  // a touch 100 ms before is another contact
  Trace far;
  for (int i = 380; i < 385; ++i) far.f[static_cast<std::size_t>(i)] = 0.4;
  EXPECT_NEAR(measure_transition({far.t, far.f, {}}, times, {}).contact_t, 0.500, 1e-12);
}

TEST(MeasureTransition, ACommitBeforeContactFindsTheContactAfterIt) {
  const Trace tr;
  TransitionTimes times;
  times.commit_t = 0.450;  // committed 50 ms early
  const TransitionMeasures m = measure_transition({tr.t, tr.f, {}}, times, {});
  EXPECT_NEAR(m.contact_t, 0.500, 1e-12);
  EXPECT_NEAR(m.commit_latency_s, -0.050, 1e-12);
}

TEST(TransitionMetricList, NamesAndLeavesOutWhatIsUnknown) {
  TransitionTimes times;
  times.commit_t = 0.5;
  TransitionMeasures m;
  m.peak_force_n = 2.1;
  const auto list = transition_metric_list(times, m, "figure5.");
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].first, "figure5.commit_t");
  EXPECT_EQ(list[1].first, "figure5.peak_force_n");
}

}  // namespace
}  // namespace dexphase::control
