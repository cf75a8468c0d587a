// TaskSignals: the standard columns of a run's signal log, filled from an executive once
// per tick. Names (docs/outputs.md):
//
//   t                              tick time (s)
//   phase                          index column: the first active action phase, depth
//                                  first from the root (the safe phase once entered);
//                                  its name table is Task::phases() by name; -1: none
//   phase.<Manager>.<chain>        index column per chain of a manager with several
//                                  chains: that chain's active phase (-1: none)
//   conf.<event>                   per event name: the largest confidence among the
//                                  active phases that monitor it, or the confidence of
//                                  its commit in this tick (0 when none)
//   q.<joint> qd.<joint> tau.<joint>                    measured joint signals
//   cmd.tau_ff.<joint> cmd.q_des.<joint> cmd.qd_des.<joint> cmd.kp.<joint> cmd.kd.<joint>
//   tip_force.<finger>.x|y|z       fingertip force, tip frame (N)
//   skin_peak.<finger>             largest |skin acceleration| of the tick (m/s^2)
//   stress_rate.<finger>           (kPa/s)
//   feature.<name>                 every feature of the task
//   clearance.<link>, clearance.min  with a geometry attached: link clearances (m)
//
// A runner adds its own columns (e.g. ground truth, `gt_` prefixed) to the same log.
#pragma once

#include <chrono>
#include <vector>

#include "dexphase/control/core/executive.hpp"
#include "dexphase/record/event_confidences.hpp"
#include "dexphase/record/signal_log.hpp"

namespace dexphase::record {

using control::Chain;
using control::Executive;
using control::Phase;


// Which of the columns above a log holds: all of them, or the task's view alone (t, the
// phase columns, conf.*, feature.*, clearance.*: what the task's logic decided on, without
// the hand's joint, command and sensor columns).
enum class SignalColumns { kAll, kTask };

class TaskSignals {
 public:
  // Register the columns in `log` (before log.open()); `exec` must outlive this object.
  // The clearance columns exist when a geometry is attached to exec's data manager at
  // this point. Throws std::invalid_argument when a column name is taken.
  TaskSignals(const Executive& exec, SignalLog& log, SignalColumns columns = SignalColumns::kAll);

  // Write this tick's values into the log's current row (realtime; after exec.tick and
  // before log.commit()). `t` is the tick time.
  void sample(std::chrono::nanoseconds t);

 private:
  struct ChainColumn {
    const Chain* chain;
    int column;
  };
  const Phase* first_active_action(const Phase& p) const;

  const Executive& exec_;
  SignalLog& log_;
  int t_ = -1, phase_ = -1;
  std::vector<ChainColumn> chains_;
  bool hand_columns_ = true;
  int conf0_ = -1, q0_ = -1, cmd0_ = -1, force0_ = -1, skin0_ = -1, stress0_ = -1, feature0_ = -1;
  std::vector<int> clearance_links_;
  int clearance0_ = -1, clearance_min_ = -1;
  EventConfidences conf_;
};

}  // namespace dexphase::record
