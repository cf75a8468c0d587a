// The figures of `dexphase plot` as gnuplot scripts (data inline, PNG output): the event
// confidences with their thresholds and the phase timeline (the paper's Figure 2), and the
// free motion -> contact transition of an object (Figure 5). docs/outputs.md shows them.
// Also what the command checks before it draws, and gnuplot run on a figure
// (plot_render.cpp).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "dexphase/record/run_reader.hpp"

namespace dexphase::apps {

// the run reader's types (dexphase::record), as the plots use them
using record::EventThresholds;
using record::PhaseSegment;
using record::read_run;
using record::Run;
using record::RunReadError;
using record::RunRecord;
using record::RunSummary;
using record::Signals;
using record::Transition;

// A gnuplot script that writes one PNG of width_px x height_px.
struct Figure {
  std::string script;
  int width_px = 0, height_px = 0;
  std::string description;  // one line for the terminal
};

// The events drawn in confidence.png: each conf.<event> column that is ever non-zero,
// except built-in binary sources (no preparatory threshold) that never committed; in the
// order their confidences first rise.
std::vector<std::string> plotted_events(const Run& run);

// confidence.png: one panel per plotted event (confidence, preparatory and commitment
// thresholds, alerts and commits marked, phase shifts as dotted lines), then one timeline
// row per phase column.
Figure confidence_figure(const Run& run, const std::string& png, int width_px);

// transition.png: object height, approach velocity and object/world force around the
// transition (0.3 s before the alert to 0.6 s after the commit, or to the startup end),
// alert / commit / startup end as vertical lines, then the whole run's height with the
// window shaded and the phase timeline.
// The force panel is labelled, and the description ends, with bounce_text(run).
Figure transition_figure(const Run& run, const Transition& tr, const std::string& object, const std::string& png,
                         int width_px);

// The bounce of summary.json's figure5.* metrics, e.g. "no contact loss, ripple 0.178 N" or
// "2 contact losses (longest 0.028 s), ripple 3.501 N"; "" when the run has neither metric.
std::string bounce_text(const Run& run);

// Why `dir` is not a folder to read a run from, or empty.
std::string not_a_run_dir(const std::string& dir);

// What transition.png of `object` draws from the run read from `dir`: the transition
// into `phase` (Run::find_transition), or why nothing.
struct TransitionChoice {
  std::optional<Transition> transition;  // set: draw it
  std::string skipped;                   // else why not
  bool no_object = false;                // the reason: signals.csv has no such object
};
TransitionChoice choose_transition(const Run& run, const std::string& dir, const std::string& object,
                                   const std::string& phase);

// gnuplot's path on PATH, or empty.
std::string find_gnuplot();
// Run `gnuplot` on the figure's script (a temporary file) to write `png`. Empty on
// success, else what went wrong (the script is then kept for a look).
std::string render_figure(const std::string& gnuplot, const Figure& figure, const std::string& png);

}  // namespace dexphase::apps
