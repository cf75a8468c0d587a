// Metrics of a free-motion -> contact transition (the paper's Figure 5): an object carried
// toward the world is slowed by an alert action, the contact phase is committed, and its
// startup action ramps the object/world force to a desired value.
//
// Pure functions over what a run recorded: the executive's records give the times of the
// alert, the commitment and the end of the startup; a force trace (from simulation ground
// truth, or a force plate on a real bench) gives the rest. Not realtime.
#pragma once

#include <limits>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "dexphase/control/core/recorder.hpp"

namespace dexphase::control {
class Task;
}  // namespace dexphase::control

namespace dexphase::record {

using control::Record;
using control::Task;

// When the transition into `phase` happened (s; NaN when it did not). The last commit into
// `phase` is the transition; its alert is the last alert of the committed event in the phase
// left, before the commit; the startup end is the first startup_end of `phase` after it;
// the exit is the first commit out of `phase` (or the task's end, or the safe phase) after it.
struct TransitionTimes {
  static constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
  double alert_t = kNone;
  double commit_t = kNone;
  double startup_end_t = kNone;
  double exit_t = kNone;  // when `phase` was left (or the task ended) after the commit
  int event = -1;       // the committed event
  int from_phase = -1;  // the phase left
};
TransitionTimes transition_times(const std::vector<Record>& records, int phase);

// What the force trace says about the transition.
struct TransitionMeasures {
  static constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
  double contact_t = kNone;          // first sample of the contact episode (bounces included) of the commit
  double contact_speed_m_per_s = kNone;  // |object velocity| at contact (when a velocity trace is given)
  double impact_force_n = kNone;     // peak force within impact_window_s after contact: the impact transient
  double peak_force_n = kNone;       // peak force from contact to the end of the trace window
  double overshoot = kNone;          // (peak - target) / target, 0 when the peak stays below the target
  double settling_time_s = kNone;    // from the commit until the force stays within band x target; NaN: never
  double final_force_n = kNone;      // the force at the end of the window
  double commit_latency_s = kNone;   // commit - contact
  // a bounce: the losses of contact after the first contact, up to the end of the window
  // (runs of samples at or below contact_threshold_n), and the longest of them, from its
  // first sample out of contact to the first sample back in contact (or to the window's
  // last sample when it does not come back); 0 and 0 without a loss
  double contact_losses = kNone;
  double longest_contact_loss_s = kNone;
  // ringing: the peak-to-peak of the force about its centred moving average over
  // ripple_window_s (a ramp is not ripple), over the span from impact_window_s after
  // contact to the end of the window, at every sample whose whole centred window lies in
  // that span. NaN when the span is shorter than ripple_window_s.
  double force_ripple_n = kNone;
};

struct TransitionTrace {
  std::span<const double> t_s;        // sample times, increasing
  std::span<const double> force_n;    // object/world force magnitude
  std::span<const double> speed_m_per_s;  // object speed (may be empty)
};

struct TransitionOptions {
  double target_force_n = 2.0;
  double band = 0.05;                  // settled within band x target
  double contact_threshold_n = 0.01;   // a force above it is contact
  double bounce_gap_s = 0.05;          // shorter losses of contact are bounces of one contact
  double impact_window_s = 0.02;       // the impact transient
  double ripple_window_s = 0.05;       // the moving average the ripple is measured about
  double end_t = std::numeric_limits<double>::infinity();  // measure up to here (e.g. the contact phase's exit)
};

TransitionMeasures measure_transition(const TransitionTrace& trace, const TransitionTimes& times,
                                      const TransitionOptions& options);

// Both as named metrics (`<prefix>alert_t`, ...), NaN entries left out.
std::vector<std::pair<std::string, double>> transition_metric_list(const TransitionTimes& times,
                                                                   const TransitionMeasures& m,
                                                                   const std::string& prefix);

}  // namespace dexphase::record
