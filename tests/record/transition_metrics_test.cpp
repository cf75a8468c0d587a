// transition_metrics: the times of a Figure 5 transition from records, and the force
// measures from a synthetic trace whose answers are known.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <string>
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

TEST(MeasureTransition, ACommitBeforeContactIgnoresAContactLongBefore) {
  // the object rested on the table until 0.2 s (it was picked up from there), then the
  // commit at 0.450 s comes 50 ms before the contact: the transition's contact is the one after
  Trace tr;
  for (std::size_t i = 0; i < 200; ++i) tr.f[i] = 0.7;
  TransitionTimes times;
  times.commit_t = 0.450;
  const TransitionMeasures m = measure_transition({tr.t, tr.f, {}}, times, {});
  EXPECT_NEAR(m.contact_t, 0.500, 1e-12);
  EXPECT_EQ(m.contact_losses, 0.0);
}

TEST(MeasureTransition, NoBounceNoLossAndARampIsNoRipple) {
  // the synthetic trace: the impact pulse, then a straight ramp and a flat hold
  Trace tr;
  for (std::size_t i = 503; i < 650; ++i) tr.f[i] = 0.3 + (2.0 - 0.3) * static_cast<double>(i - 503) / 147.0;
  for (std::size_t i = 650; i < tr.f.size(); ++i) tr.f[i] = 2.0;
  TransitionTimes times;
  times.commit_t = 0.510;
  const TransitionMeasures m = measure_transition({tr.t, tr.f, {}}, times, {});
  EXPECT_EQ(m.contact_losses, 0.0);
  EXPECT_EQ(m.longest_contact_loss_s, 0.0);
  // from 0.520 s on: a straight ramp and a flat line, except the 50 ms around the corner at 0.650 s
  // the centred average of a ramp is the ramp; at the corner it lags by at most
  // slope x window / 8 = (1.7 / 0.147) x 0.05 / 8 ~ 0.072 N
  EXPECT_LT(m.force_ripple_n, 0.08);
  // a pure ramp, from 0.520 s to the end of the window: no ripple at all
  TransitionOptions o;
  o.end_t = 0.640;
  EXPECT_NEAR(measure_transition({tr.t, tr.f, {}}, times, o).force_ripple_n, 0.0, 1e-9);
}

// Two bounces after the first contact at 0.500 s: off for 27 samples from 0.515 s (back at
// 0.542 s) and for 4 from 0.600 s (back at 0.604 s); the first counts from its first sample
// out of contact to its first sample back in contact.
TEST(MeasureTransition, BouncesAreCountedWithTheirLongestDuration) {
  Trace tr;
  for (std::size_t i = 515; i < 542; ++i) tr.f[i] = 0.0;
  for (std::size_t i = 600; i < 604; ++i) tr.f[i] = 0.005;  // at or below contact_threshold_n: off
  TransitionTimes times;
  times.commit_t = 0.510;
  const TransitionMeasures m = measure_transition({tr.t, tr.f, {}}, times, {});
  EXPECT_NEAR(m.contact_t, 0.500, 1e-12);
  EXPECT_EQ(m.contact_losses, 2.0);
  EXPECT_NEAR(m.longest_contact_loss_s, 0.027, 1e-12);
  // a loss the window ends in lasts to the window's last sample
  TransitionOptions o;
  o.end_t = 0.530;
  const TransitionMeasures cut = measure_transition({tr.t, tr.f, {}}, times, o);
  EXPECT_EQ(cut.contact_losses, 1.0);
  EXPECT_NEAR(cut.longest_contact_loss_s, 0.015, 1e-12);
  // a bounce before the commit belongs to the contact: it is a loss after the first contact
  Trace early;
  for (std::size_t i = 480; i < 485; ++i) early.f[i] = 0.4;  // first touch at 0.480 s, off 0.485..0.499 s
  const TransitionMeasures e = measure_transition({early.t, early.f, {}}, times, {});
  EXPECT_NEAR(e.contact_t, 0.480, 1e-12);
  EXPECT_EQ(e.contact_losses, 1.0);
  EXPECT_NEAR(e.longest_contact_loss_s, 0.015, 1e-12);
}

// A ringing of known amplitude on the hold: 2 N + 0.1 N sin(2 pi 40 t) from 0.7 s on. The
// 50 ms average spans two periods, so it is the 2 N, and the ripple is the sine's 0.2 N
// peak to peak (sampled at 1 kHz: its extremes fall on samples).
TEST(MeasureTransition, RippleIsThePeakToPeakAboutTheMovingAverage) {
  Trace tr;
  const double kPi = 3.14159265358979323846;
  for (std::size_t i = 700; i < tr.f.size(); ++i) tr.f[i] = 2.0 + 0.1 * std::sin(2.0 * kPi * 40.0 * tr.t[i]);
  TransitionTimes times;
  times.commit_t = 0.510;
  TransitionOptions o;
  o.end_t = 1.2;
  // measured over the hold only: the ripple window starts impact_window_s after contact
  o.impact_window_s = 0.25;
  const TransitionMeasures m = measure_transition({tr.t, tr.f, {}}, times, o);
  EXPECT_NEAR(m.force_ripple_n, 0.2, 0.01);
  EXPECT_EQ(m.contact_losses, 0.0);
  // the same hold without the ringing
  Trace flat;
  for (std::size_t i = 700; i < flat.f.size(); ++i) flat.f[i] = 2.0;
  EXPECT_NEAR(measure_transition({flat.t, flat.f, {}}, times, o).force_ripple_n, 0.0, 1e-9);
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

TEST(TransitionMetricList, TheBounceAndRippleMetrics) {
  const Trace tr;
  TransitionTimes times;
  times.commit_t = 0.510;
  const auto list = transition_metric_list(times, measure_transition({tr.t, tr.f, {}}, times, {}), "figure5.");
  std::vector<std::string> names;
  for (const auto& kv : list) names.push_back(kv.first);
  for (const char* n : {"figure5.contact_losses", "figure5.longest_contact_loss_s", "figure5.force_ripple_n"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
}

}  // namespace
}  // namespace dexphase::control
