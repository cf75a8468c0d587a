// `dexphase plot RUN_DIR [--figure fig2|fig5|all] [--phase NAME] [--object NAME]`: PNG
// figures of a run written by `dexphase run` (plot_figures.hpp), rendered by gnuplot,
// written into RUN_DIR.
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include "command.hpp"
#include "lab/plot_figures.hpp"
#include "dexphase/record/run_reader.hpp"

extern char** environ;

namespace dexphase::apps {
namespace {

namespace fs = std::filesystem;

// gnuplot's path on PATH, or empty
std::string find_gnuplot() {
  const char* path = std::getenv("PATH");
  if (!path) return {};
  std::string dirs = path;
  std::size_t start = 0;
  while (start <= dirs.size()) {
    const std::size_t colon = dirs.find(':', start);
    std::string dir = dirs.substr(start, colon == std::string::npos ? std::string::npos : colon - start);
    if (dir.empty()) dir = ".";
    const std::string candidate = dir + "/gnuplot";
    struct stat st {};
    if (::stat(candidate.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(candidate.c_str(), X_OK) == 0)
      return candidate;
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  return {};
}

// Run `gnuplot SCRIPT` on the figure's script. Returns an empty string on success, else
// what went wrong (the script is then kept for a look).
std::string render(const std::string& gnuplot, const Figure& figure, const std::string& png) {
  const fs::path script =
      fs::temp_directory_path() / ("dexphase-plot-" + std::to_string(::getpid()) + "-" + fs::path(png).stem().string() + ".gp");
  {
    std::ofstream f(script, std::ios::binary | std::ios::trunc);
    f << figure.script;
    if (!f) return script.string() + ": cannot write the gnuplot script: " + std::strerror(errno);
  }
  std::string arg0 = "gnuplot", arg1 = script.string();
  char* argv[] = {arg0.data(), arg1.data(), nullptr};
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, gnuplot.c_str(), nullptr, nullptr, argv, environ);
  if (spawned != 0) return "cannot run " + gnuplot + ": " + std::strerror(spawned);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return std::string("waitpid: ") + std::strerror(errno);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    return "gnuplot failed on " + script.string() +
           (WIFEXITED(status) ? " (exit " + std::to_string(WEXITSTATUS(status)) + ")"
                              : " (signal " + std::to_string(WTERMSIG(status)) + ")");
  std::error_code ec;
  if (!fs::exists(png, ec) || fs::file_size(png, ec) == 0) return "gnuplot wrote no " + png + " (script " + script.string() + ")";
  fs::remove(script, ec);
  return {};
}

struct PlotArgs {
  std::string dir;
  std::string figure = "all";
  std::string phase;
  std::string object = "object";
  bool object_given = false;
  int width_px = 1000;
};

// Why `dir` is not a folder to read a run from, or empty.
std::string not_a_run_dir(const std::string& dir) {
  std::error_code ec;
  const fs::file_status st = fs::status(dir, ec);
  if (!fs::exists(st)) return dir + ": does not exist (expected a run folder written by `dexphase run --out`)";
  if (fs::is_regular_file(st))
    return dir + ": is a file, not a run folder (give the folder that holds signals.csv, summary.json, events.jsonl)";
  if (!fs::is_directory(st)) return dir + ": is not a folder (expected a run folder written by `dexphase run --out`)";
  return {};
}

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
  int result = kExitOk;
  try {
    if (fig2) {
      const std::string png = (fs::path(args.dir) / "confidence.png").string();
      const Figure f = confidence_figure(run, png, args.width_px);
      const std::string failure = render(gnuplot, f, png);
      if (!failure.empty()) {
        std::cerr << "dexphase plot: error: " << failure << "\n";
        return kExitFailure;
      }
      std::cout << "wrote " << png << " (" << f.width_px << "x" << f.height_px << ": " << f.description << ")\n";
    }
    if (fig5) {
      const std::string png = (fs::path(args.dir) / "transition.png").string();
      const std::string z = "gt_object." + args.object + ".z", vz = "gt_object." + args.object + ".vz";
      const std::optional<Transition> tr = run.find_transition(args.phase);
      std::string skipped;
      if (!run.signals.has(z) || !run.signals.has(vz)) {
        std::string objects;
        for (const std::string& n : run.signals.names())
          if (n.rfind("gt_object.", 0) == 0 && n.size() > 12 && n.compare(n.size() - 2, 2, ".z") == 0)
            objects += (objects.empty() ? "" : ", ") + n.substr(10, n.size() - 12);
        skipped = "no object `" + args.object + "` in " + args.dir + "/signals.csv (no " + z + " column; objects: " +
                  (objects.empty() ? "none" : objects) + ")";
        if (args.object_given || args.figure == "fig5") {
          std::cerr << "dexphase plot: error: " << skipped << "\n";
          return kExitBadInput;
        }
      } else if (!tr) {
        skipped = args.phase.empty()
                      ? "the run has no transition (no alert followed by a startup end, no figure5.* metrics)"
                      : "the run has no commit into " + args.phase;
      }
      if (!skipped.empty()) {
        if (args.figure == "fig5") {
          std::cerr << "dexphase plot: error: transition.png not written: " << skipped << "\n";
          return kExitFailure;
        }
        std::cout << "skipped " << png << ": " << skipped << "\n";
      } else {
        const Figure f = transition_figure(run, *tr, args.object, png, args.width_px);
        const std::string failure = render(gnuplot, f, png);
        if (!failure.empty()) {
          std::cerr << "dexphase plot: error: " << failure << "\n";
          return kExitFailure;
        }
        std::cout << "wrote " << png << " (" << f.width_px << "x" << f.height_px << ": " << f.description << ")\n";
      }
    }
  } catch (const RunReadError& e) {
    std::cerr << "dexphase plot: error: " << e.what() << "\n";
    return kExitBadInput;
  }
  return result;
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
