// `dexphase plot RUN_DIR [--figure fig2|fig5|all] [--phase NAME] [--object NAME]`: PNG
// figures of a run written by `dexphase run` (plot_figures.hpp), rendered by gnuplot,
// written into RUN_DIR.
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <memory>

#include "command.hpp"
#include "lab/plot_figures.hpp"
#include "dexphase/record/run_reader.hpp"

namespace dexphase::apps {
namespace {

namespace fs = std::filesystem;

struct PlotArgs {
  std::string dir;
  std::string figure = "all";
  std::string phase;
  std::string object = "object";
  bool object_given = false;
  int width_px = 1000;
};

int plot(const PlotArgs& args) {
  if (const std::string why = not_a_run_dir(args.dir); !why.empty()) {
    std::cerr << "dexphase plot: error: " << why << "\n";
    return kExitBadInput;
  }
  Run run;
  try {
    run = read_run(args.dir);
  } catch (const RunReadError& e) {
    std::cerr << "dexphase plot: error: " << e.what() << "\n";
    return kExitBadInput;
  }
  if (!args.phase.empty() && run.has_summary) {
    const auto& p = run.summary.phases;
    if (std::find(p.begin(), p.end(), args.phase) == p.end()) {
      std::string names;
      for (const std::string& n : p) names += (names.empty() ? "" : ", ") + n;
      std::cerr << "dexphase plot: error: --phase " << args.phase << ": no such phase; the run's phases are " << names
                << "\n";
      return kExitBadInput;
    }
  }
  const std::string gnuplot = find_gnuplot();
  if (gnuplot.empty()) {
    std::cerr << "dexphase plot: error: gnuplot was not found on PATH: install gnuplot-nox (scripts/setup.sh)\n";
    return kExitFailure;
  }

  const bool fig2 = args.figure == "fig2" || args.figure == "all";
  const bool fig5 = args.figure == "fig5" || args.figure == "all";
  // render one figure and say so; false once the error is printed
  auto draw = [&](const Figure& f, const std::string& png) {
    const std::string failure = render_figure(gnuplot, f, png);
    if (!failure.empty()) {
      std::cerr << "dexphase plot: error: " << failure << "\n";
      return false;
    }
    std::cout << "wrote " << png << " (" << f.width_px << "x" << f.height_px << ": " << f.description << ")\n";
    return true;
  };
  try {
    if (fig2) {
      const std::string png = (fs::path(args.dir) / "confidence.png").string();
      if (!draw(confidence_figure(run, png, args.width_px), png)) return kExitFailure;
    }
    if (fig5) {
      const std::string png = (fs::path(args.dir) / "transition.png").string();
      const TransitionChoice choice = choose_transition(run, args.dir, args.object, args.phase);
      const std::string& skipped = choice.skipped;
      if (choice.no_object && (args.object_given || args.figure == "fig5")) {
        std::cerr << "dexphase plot: error: " << skipped << "\n";
        return kExitBadInput;
      }
      if (!skipped.empty()) {
        if (args.figure == "fig5") {
          std::cerr << "dexphase plot: error: transition.png not written: " << skipped << "\n";
          return kExitFailure;
        }
        std::cout << "skipped " << png << ": " << skipped << "\n";
      } else {
        const Figure f = transition_figure(run, *choice.transition, args.object, png, args.width_px);
        if (!draw(f, png)) return kExitFailure;
      }
    }
  } catch (const RunReadError& e) {
    std::cerr << "dexphase plot: error: " << e.what() << "\n";
    return kExitBadInput;
  }
  return kExitOk;
}

}  // namespace

Command add_plot_command(CLI::App& app) {
  auto args = std::make_shared<PlotArgs>();
  CLI::App* sub = app.add_subcommand(
      "plot", "Draw a run folder's figures as PNGs into it: confidence.png (event confidences, thresholds, phase "
              "timeline; the paper's Figure 2) and transition.png (object height, velocity, object/world force "
              "around a free motion -> contact transition; Figure 5). Needs gnuplot");
  sub->add_option("RUN_DIR", args->dir, "A folder written by `dexphase run` (signals.csv, summary.json, events.jsonl)")
      ->required();
  sub->add_option("--figure", args->figure, "Which figures: fig2 (confidence.png), fig5 (transition.png) or all")
      ->check(CLI::IsMember({"fig2", "fig5", "all"}))
      ->default_val("all");
  sub->add_option("--phase", args->phase,
                  "fig5: the transition is the last commit into this phase (default: figure5.* metrics of "
                  "summary.json, else the phase of the first startup end after the last alert)");
  CLI::Option* object = sub->add_option("--object", args->object, "fig5: the object drawn")->default_val("object");
  sub->add_option("--width", args->width_px, "Image width in pixels")->check(CLI::Range(400, 4000))->default_val(1000);
  return {sub, [args, object]() {
            args->object_given = object->count() > 0;
            return plot(*args);
          }};
}

}  // namespace dexphase::apps
