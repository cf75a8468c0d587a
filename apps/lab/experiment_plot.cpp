#include "lab/experiment.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>

namespace dexphase::apps::experiment {

namespace fs = std::filesystem;

bool plot(const fs::path& out, const std::string& stem, const std::vector<const RunResult*>& panels,
          const std::map<std::string, std::pair<double, double>>& thresholds, std::string& error) {
  const fs::path dat_dir = out / "traces";
  fs::create_directories(dat_dir);
  std::ostringstream gp;
  gp << "set terminal pngcairo size 1400,900 font 'Sans,10' noenhanced\n"
     << "set output '" << (out / (stem + ".png")).string() << "'\n"
     << "set multiplot layout 2,3 title '" << stem << ": event confidences, the true event at 50 ms'\n"
     << "set xrange [0:" << (kLead + kTail) * 1e3 << "]\nset yrange [0:1.05]\n"
     << "set xlabel 'time (ms)'\nset ylabel 'confidence'\nset key bottom right font ',8'\n"
     << "set arrow 1 from 50,0 to 50,1.05 nohead dt 3 lc 'gray'\n";
  const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd"};
  for (const RunResult* r : panels) {
    const fs::path dat = dat_dir / (r->spec.id() + ".dat");
    std::ofstream f(dat);
    const double t0 = r->true_t - kLead;
    for (const Sample& s : r->trace) {
      const double tw = s.t - t0;
      if (tw < -1e-9 || tw > kLead + kTail + 1e-9) continue;
      f << tw * 1e3;
      for (double c : s.conf) f << " " << c;
      f << "\n";
    }
    if (!f) {
      error = "cannot write " + dat.string();
      return false;
    }
    std::string title = "true: " + r->spec.event + "  committed: " + (r->committed.empty() ? "none" : r->committed);
    if (!r->committed.empty()) {
      char buf[64];
      std::snprintf(buf, sizeof buf, " (%+.1f ms)", (r->commit_sim_t - r->true_t) * 1e3);
      title += buf;
    }
    gp << "set title \"" << title << "\" font ',9'\nplot ";
    for (std::size_t k = 0; k < kEvents.size(); ++k) {
      gp << "'" << dat.string() << "' using 1:" << k + 2 << " with lines lw 2 lc '" << colours[k] << "' title '"
         << kEvents[k] << "', ";
      const auto th = thresholds.at(kEvents[k]);
      gp << th.second << " with lines dt 2 lc '" << colours[k] << "' notitle, ";
    }
    gp << "\n";
  }
  gp << "unset multiplot\n";
  const fs::path script = dat_dir / (stem + ".gp");
  {
    std::ofstream f(script);
    f << gp.str();
  }
  const std::string cmd = "gnuplot '" + script.string() + "' 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) {
    error = "cannot run gnuplot";
    return false;
  }
  std::string msg;
  char buf[256];
  while (std::fgets(buf, sizeof buf, p)) msg += buf;
  const int rc = pclose(p);
  if (rc != 0) {
    error = "gnuplot failed on " + script.string() + ": " + msg;
    return false;
  }
  return true;
}

}  // namespace dexphase::apps::experiment
