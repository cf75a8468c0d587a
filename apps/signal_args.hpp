// `dexphase run`'s recording options, whichever backend runs the task:
//   --signals all|task|none   which columns the signal log holds (record::SignalColumns;
//                             none: no signal file at all)
//   --signal-format csv|h5    signals.csv, or signals.h5 (HDF5, one dataset per column)
// docs/outputs.md describes both files.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "dexphase/record/signal_log.hpp"
#include "dexphase/record/task_signals.hpp"

namespace dexphase::apps {

struct SignalArgs {
  std::string columns = "all";
  std::string format = "csv";

  bool enabled() const { return columns != "none"; }
  record::SignalColumns signal_columns() const {
    return columns == "task" ? record::SignalColumns::kTask : record::SignalColumns::kAll;
  }
  record::SignalFormat signal_format() const {
    return format == "h5" ? record::SignalFormat::kHdf5 : record::SignalFormat::kCsv;
  }
  // signals.csv or signals.h5 (the name even when disabled: the file this run does not keep)
  std::string file_name() const { return std::string("signals.") + record::signal_format_name(signal_format()); }
};

inline void add_signal_options(CLI::App& sub, SignalArgs& args) {
  sub.add_option("--signals", args.columns,
                 "Which columns the signal log holds: all (default), task (t, phases, event confidences, features "
                 "and clearances: the task's view, without the hand's joint, command and sensor columns or the "
                 "ground truth) or none (no signal file)")
      ->check(CLI::IsMember({"all", "task", "none"}));
  sub.add_option("--signal-format", args.format,
                 "The signal log's file: csv (signals.csv, default) or h5 (signals.h5: HDF5, one dataset per "
                 "column, every bit of every value; docs/outputs.md)")
      ->check(CLI::IsMember({"csv", "h5"}));
}

}  // namespace dexphase::apps
