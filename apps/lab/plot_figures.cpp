#include "lab/plot_figures.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "lab/run_report.hpp"

namespace dexphase::apps {
namespace {

// layout, in pixels
constexpr int kTitlePx = 46;
constexpr int kBottomPx = 50;
constexpr int kGapPx = 8;
constexpr int kEventPanelPx = 130;
constexpr int kTimelineRowPx = 24;
constexpr int kRightPx = 20;
constexpr double kCharPx = 7.0;  // width of a character of the 9 pt font, roughly

// pastel fills of the phase timeline, by phase index
const char* const kPhaseColors[] = {"#a6cee3", "#b2df8a", "#fdbf6f", "#cab2d6", "#fb9a99",
                                    "#ffff99", "#8dd3c7", "#bebada", "#fccde5", "#d9d9d9"};
constexpr const char* kAlertColor = "#e08000";
constexpr const char* kCommitColor = "#c00000";
constexpr const char* kStartupColor = "#2a9d3a";
constexpr const char* kLineColor = "#1f5fbf";

// a gnuplot single-quoted string: no escapes, no `command` substitution ('' is a quote)
std::string q(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += '\'';
    out += c;
  }
  return out + "'";
}

std::string num(double v) {
  if (!std::isfinite(v)) return "NaN";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// the pngcairo terminal when gnuplot has it, else libgd's png
std::string terminal(const std::string& png, int w, int h) {
  const std::string size = " size " + std::to_string(w) + "," + std::to_string(h);
  return "if (strstrt(GPVAL_TERMINALS, \"pngcairo\") > 0) {\n"
         "  set terminal pngcairo" + size + " noenhanced font \"DejaVu Sans,9\"\n"
         "} else {\n"
         "  set terminal png" + size + " noenhanced font \"DejaVu Sans,9\"\n"
         "}\n"
         "set output " + q(png) + "\n"
         "set encoding utf8\n";
}

// a panel's box, from pixel offsets from the image's top
std::string margins(int left_px, int top_px, int bottom_px, int w, int h) {
  std::ostringstream s;
  s << "set lmargin at screen " << num(static_cast<double>(left_px) / w) << "\n"
    << "set rmargin at screen " << num(1.0 - static_cast<double>(kRightPx) / w) << "\n"
    << "set tmargin at screen " << num(1.0 - static_cast<double>(top_px) / h) << "\n"
    << "set bmargin at screen " << num(1.0 - static_cast<double>(bottom_px) / h) << "\n";
  return s.str();
}

std::string reset_panel() {
  return "unset object\nunset label\nunset arrow\nunset xlabel\nunset ylabel\nunset key\nunset grid\n"
         "set autoscale\nset format x \"\"\nset xtics\nset ytics\n";
}

// rows worth drawing: the first, the last, and those next to a change of any column
std::vector<std::size_t> changing_rows(const std::vector<const std::vector<double>*>& cols, std::size_t begin,
                                       std::size_t end) {
  std::vector<std::size_t> rows;
  auto differs = [&](std::size_t a, std::size_t b) {
    for (const auto* c : cols) {
      const double x = (*c)[a], y = (*c)[b];
      if (!(x == y) && !(std::isnan(x) && std::isnan(y))) return true;
    }
    return false;
  };
  for (std::size_t r = begin; r < end; ++r)
    if (r == begin || r + 1 == end || differs(r, r - 1) || differs(r, r + 1)) rows.push_back(r);
  return rows;
}

// a datablock of the given columns, one line per row
std::string datablock(const std::string& name, const std::vector<std::vector<double>>& cols) {
  std::string s = "$" + name + " << EOD\n";
  const std::size_t n = cols.empty() ? 0 : cols[0].size();
  for (std::size_t r = 0; r < n; ++r) {
    for (std::size_t c = 0; c < cols.size(); ++c) {
      if (c) s += ' ';
      s += num(cols[c][r]);
    }
    s += '\n';
  }
  return s + "EOD\n";
}

// the phase timeline: one row per phase column, over [t0, t1], in the box given
struct TimelineRows {
  std::vector<std::string> labels;
  std::vector<std::vector<PhaseSegment>> segments;
};

TimelineRows timeline_rows(const Run& run) {
  TimelineRows rows;
  for (const std::string& c : run.phase_columns()) {
    rows.labels.push_back(c == "phase" ? "phase" : c.substr(6));
    rows.segments.push_back(run.phase_segments(c));
  }
  return rows;
}

int label_width_px(const TimelineRows& rows) {
  std::size_t longest = 10;  // "confidence"
  for (const std::string& l : rows.labels) longest = std::max(longest, l.size());
  return std::max(90, static_cast<int>(static_cast<double>(longest) * kCharPx) + 40);
}

std::string timeline_panel(const Run& run, const TimelineRows& rows, double t0, double t1, int left_px, int top_px,
                           int w, int h) {
  std::ostringstream s;
  const int n = static_cast<int>(rows.labels.size());
  s << reset_panel() << margins(left_px, top_px, top_px + n * kTimelineRowPx, w, h);
  s << "set xrange [" << num(t0) << ":" << num(t1) << "]\nset yrange [0:" << std::max(n, 1) << "]\n";
  s << "set format x \"%g\"\nset xlabel \"time (s)\"\nset ytics scale 0 (";
  for (int i = 0; i < n; ++i) s << (i ? ", " : "") << q(rows.labels[static_cast<std::size_t>(i)]) << " " << n - 1 - i << ".5";
  s << ")\n";
  const double px_per_s = (w - left_px - kRightPx) / std::max(t1 - t0, 1e-9);
  int object = 1;
  for (int i = 0; i < n; ++i) {
    const int y = n - 1 - i;
    for (const PhaseSegment& seg : rows.segments[static_cast<std::size_t>(i)]) {
      const double a = std::max(seg.t0, t0), b = std::min(seg.t1, t1);
      if (seg.phase < 0 || b <= a) continue;
      const char* color = kPhaseColors[static_cast<std::size_t>(seg.phase) % std::size(kPhaseColors)];
      s << "set object " << object++ << " rect from " << num(a) << "," << y << ".08 to " << num(b) << "," << y
        << ".92 fc rgb " << q(color) << " fs solid 1.0 border lc rgb \"#ffffff\" back\n";
      const std::string name = run.phase_name(seg.phase);
      if ((b - a) * px_per_s > static_cast<double>(name.size()) * kCharPx + 6.0)
        s << "set label " << q(name) << " at " << num(0.5 * (a + b)) << "," << y << ".5 center front\n";
    }
  }
  s << "plot -1 notitle\n";
  return s.str();
}

// a fixed y range around values that do not vary (gnuplot would warn about an empty range)
std::string flat_range(const std::vector<double>& v) {
  double lo = INFINITY, hi = -INFINITY;
  for (double x : v)
    if (std::isfinite(x)) lo = std::min(lo, x), hi = std::max(hi, x);
  if (!std::isfinite(lo)) return "set yrange [-1:1]\n";
  if (hi - lo > 1e-9 * std::max(1.0, std::abs(hi))) return "";
  return "set yrange [" + num(lo - 1.0) + ":" + num(hi + 1.0) + "]\n";
}

// a tick step giving about three ticks over the values' range
double nice_step(const std::vector<double>& v) {
  double lo = INFINITY, hi = -INFINITY;
  for (double x : v)
    if (std::isfinite(x)) lo = std::min(lo, x), hi = std::max(hi, x);
  const double r = hi > lo ? (hi - lo) / 3.0 : 1.0;
  const double p = std::pow(10.0, std::floor(std::log10(r)));
  for (double m : {1.0, 2.0, 5.0})
    if (m * p >= r) return m * p;
  return 10.0 * p;
}

std::string title(const Run& run, const std::string& what) {
  std::string t = run.summary.scene.empty() ? run.dir : run.summary.scene;
  if (!run.summary.outcome.empty()) t += " (" + run.summary.outcome + ")";
  return t + ": " + what;
}

}  // namespace

std::vector<std::string> plotted_events(const Run& run) {
  std::vector<std::string> out;
  for (const std::string& c : run.signals.names()) {
    if (c.rfind("conf.", 0) != 0) continue;
    const std::string name = c.substr(5);
    const std::vector<double>& v = run.signals.at(c);
    if (std::none_of(v.begin(), v.end(), [](double x) { return x != 0.0 && !std::isnan(x); })) continue;
    const EventThresholds* th = run.summary.event(name);
    if (th && th->builtin()) {
      const bool committed = std::any_of(run.records.begin(), run.records.end(), [&](const RunRecord& r) {
        return r.kind == "commit" && r.event == name;
      });
      if (!committed) continue;
    }
    out.push_back(name);
  }
  // in the order their confidences first rise
  auto first = [&](const std::string& name) {
    const std::vector<double>& v = run.signals.at("conf." + name);
    for (std::size_t r = 0; r < v.size(); ++r)
      if (v[r] != 0.0 && !std::isnan(v[r])) return r;
    return v.size();
  };
  std::stable_sort(out.begin(), out.end(), [&](const std::string& a, const std::string& b) { return first(a) < first(b); });
  return out;
}

Figure confidence_figure(const Run& run, const std::string& png, int w) {
  const std::vector<double>& t = run.signals.at("t");
  if (t.empty()) throw RunReadError(run.dir + "/signals.csv: no rows");
  const double t0 = t.front(), t1 = std::max(t.back(), t.front() + 1e-3);
  const std::vector<std::string> events = plotted_events(run);
  const TimelineRows rows = timeline_rows(run);
  const int n_events = static_cast<int>(events.size());
  const int n_rows = static_cast<int>(rows.labels.size());
  const int left = label_width_px(rows);

  Figure f;
  f.width_px = w;
  f.height_px = kTitlePx + std::max(n_events, 0) * (kEventPanelPx + kGapPx) + n_rows * kTimelineRowPx + kBottomPx;
  std::ostringstream s;
  s << terminal(png, w, f.height_px);

  // the confidences, decimated to the rows where one of them changes
  std::vector<const std::vector<double>*> cols;
  for (const std::string& e : events) cols.push_back(&run.signals.at("conf." + e));
  const std::vector<std::size_t> keep = changing_rows(cols, 0, t.size());
  std::vector<std::vector<double>> block(1 + events.size());
  for (std::size_t r : keep) {
    block[0].push_back(t[r]);
    for (std::size_t k = 0; k < cols.size(); ++k) block[k + 1].push_back((*cols[k])[r]);
  }
  s << datablock("C", block);
  std::vector<double> shifts;
  for (const RunRecord& r : run.records)
    if (r.kind == "commit") shifts.push_back(r.t);

  std::string heading = events.empty() ? "no event confidence is ever non-zero; phase timeline"
                                       : "event confidences, thresholds and phases";
  s << "set multiplot title " << q(title(run, heading)) << " font \",11\"\n";
  for (int k = 0; k < n_events; ++k) {
    const std::string& name = events[static_cast<std::size_t>(k)];
    const EventThresholds* th = run.summary.event(name);
    std::vector<std::vector<double>> alerts(2), commits(2);
    for (const RunRecord& r : run.records) {
      if (r.event != name) continue;
      auto& into = r.kind == "alert" ? alerts : (r.kind == "commit" ? commits : alerts);
      if (r.kind != "alert" && r.kind != "commit") continue;
      into[0].push_back(r.t);
      into[1].push_back(std::isnan(r.confidence) ? 1.0 : r.confidence);
    }
    const std::string id = std::to_string(k);
    if (!alerts[0].empty()) s << datablock("A" + id, alerts);
    if (!commits[0].empty()) s << datablock("K" + id, commits);

    const int top = kTitlePx + k * (kEventPanelPx + kGapPx);
    s << reset_panel() << margins(left, top, top + kEventPanelPx, w, f.height_px);
    s << "set xrange [" << num(t0) << ":" << num(t1) << "]\nset yrange [-0.05:1.3]\nset ytics 0, 0.5, 1\n"
      << "set grid ytics lc rgb \"#e4e4e4\"\nset ylabel \"confidence\"\n"
      << "set key top right horizontal maxrows 1 reverse Left samplen 3 width 2\n"
      << "set label 1 " << q(name) << " at graph 0.01, graph 0.9 left front font \",10\"\n";
    for (double x : shifts)
      s << "set arrow from " << num(x) << ", graph 0 to " << num(x) << ", graph 1 nohead lc rgb \"#aaaaaa\" dt 3 back\n";
    s << "plot $C using 1:" << k + 2 << " with lines lw 1.5 lc rgb " << q(kLineColor) << " title \"confidence\"";
    if (th && !th->builtin())
      s << ", " << num(th->preparatory) << " with lines dt 2 lw 1.2 lc rgb " << q(kAlertColor)
        << " title " << q("preparatory " + fixed(th->preparatory, 2));
    if (th)
      s << ", " << num(th->commitment) << " with lines dt 2 lw 1.2 lc rgb " << q(kCommitColor)
        << " title " << q("commitment " + fixed(th->commitment, 2));
    if (!alerts[0].empty())
      s << ", $A" << id << " using 1:2 with points pt 9 ps 1.6 lc rgb " << q(kAlertColor) << " title \"alert\"";
    if (!commits[0].empty())
      s << ", $K" << id << " using 1:2 with points pt 7 ps 1.3 lc rgb " << q(kCommitColor) << " title \"commit\"";
    s << "\n";
  }
  if (n_rows > 0)
    s << timeline_panel(run, rows, t0, t1, left, kTitlePx + n_events * (kEventPanelPx + kGapPx), w, f.height_px);
  s << "unset multiplot\nset output\n";
  f.script = s.str();
  f.description = std::to_string(n_events) + " event panel" + (n_events == 1 ? "" : "s") + ", " +
                  std::to_string(n_rows) + " phase row" + (n_rows == 1 ? "" : "s");
  return f;
}

std::string bounce_text(const Run& run) {
  const std::optional<double> losses = run.summary.metric("figure5.contact_losses");
  const std::optional<double> longest = run.summary.metric("figure5.longest_contact_loss_s");
  const std::optional<double> ripple = run.summary.metric("figure5.force_ripple_n");
  std::string s;
  if (losses) {
    const long n = std::lround(*losses);
    s = n == 0 ? "no contact loss" : std::to_string(n) + (n == 1 ? " contact loss" : " contact losses");
    if (n > 0 && longest) s += " (longest " + fixed(*longest, 3) + " s)";
  }
  if (ripple) s += (s.empty() ? "" : ", ") + std::string("ripple ") + fixed(*ripple, 3) + " N";
  return s;
}

Figure transition_figure(const Run& run, const Transition& tr, const std::string& object, const std::string& png,
                         int w) {
  const std::string prefix = "gt_object." + object + ".";
  const std::vector<double>& t = run.signals.at("t");
  const std::vector<double>& z = run.signals.at(prefix + "z");
  const std::vector<double>& vz = run.signals.at(prefix + "vz");
  const bool has_force = run.signals.has(prefix + "world_force");
  if (t.empty()) throw RunReadError(run.dir + "/signals.csv: no rows");

  // the window: 0.3 s before the alert (or the commit) to 0.6 s after the commit
  const double commit = *tr.commit_t;
  const double start = tr.alert_t ? std::min(*tr.alert_t, commit) : commit;
  double w1 = commit + 0.6;
  if (tr.startup_end_t) w1 = std::max(w1, *tr.startup_end_t + 0.2);
  const double w0 = std::max(t.front(), start - 0.3);
  w1 = std::min(w1, t.back());
  if (w1 <= w0) w1 = w0 + 1e-3;
  const double t0 = t.front(), t1 = std::max(t.back(), t.front() + 1e-3);

  const TimelineRows rows = timeline_rows(run);
  const int n_rows = static_cast<int>(rows.labels.size());
  const int left = label_width_px(rows);
  const int n_zoom = has_force ? 3 : 2;
  constexpr int kZoomPx = 170, kOverviewPx = 110, kMarkPx = 18;
  Figure f;
  f.width_px = w;
  f.height_px = kTitlePx + kMarkPx + n_zoom * (kZoomPx + kGapPx) + 44 + kOverviewPx + n_rows * kTimelineRowPx + kBottomPx;

  std::ostringstream s;
  s << terminal(png, w, f.height_px);
  // the window's rows, every one (the signals are continuous)
  std::vector<std::vector<double>> zoom(4);
  for (std::size_t r = 0; r < t.size(); ++r) {
    if (t[r] < w0 || t[r] > w1) continue;
    zoom[0].push_back(t[r]);
    zoom[1].push_back(z[r] * 1e3);
    zoom[2].push_back(vz[r] * 1e3);
    zoom[3].push_back(has_force ? run.signals.at(prefix + "world_force")[r] : 0.0);
  }
  s << datablock("Z", zoom);
  // the whole run's height, at most ~4000 points
  const std::size_t stride = std::max<std::size_t>(1, t.size() / 4000);
  std::vector<std::vector<double>> all(2);
  for (std::size_t r = 0; r < t.size(); r += stride) {
    all[0].push_back(t[r]);
    all[1].push_back(z[r] * 1e3);
  }
  s << datablock("O", all);

  struct Mark {
    std::optional<double> t;
    std::string label;
    const char* color;
  };
  const Mark marks[] = {{tr.alert_t, "1 alert", kAlertColor},
                        {tr.commit_t, "2 commit", kCommitColor},
                        {tr.startup_end_t, "3 startup end", kStartupColor}};
  auto mark_lines = [&](bool labelled) {
    std::ostringstream m;
    for (const Mark& k : marks) {
      if (!k.t) continue;
      m << "set arrow from " << num(*k.t) << ", graph 0 to " << num(*k.t) << ", graph 1 nohead lw 1.5 lc rgb "
        << q(k.color) << " dt 2 front\n";
      if (labelled)
        m << "set label " << q(k.label + " " + fixed(*k.t, 3) + " s") << " at " << num(*k.t)
          << ", graph 1 offset 0.3, 0.7 left tc rgb " << q(k.color) << " front\n";
    }
    return m.str();
  };

  const std::string bounce = bounce_text(run);  // summary.json figure5.* (docs/outputs.md)
  std::string what = "object '" + object + "', " + (tr.event.empty() ? "" : tr.event + " ") + "transition" +
                     (tr.phase.empty() ? "" : " into " + tr.phase);
  s << "set multiplot title " << q(title(run, what)) << " font \",11\"\n";
  struct Panel {
    int column;
    const char* ylabel;
    const char* key;
  };
  std::vector<Panel> panels = {{2, "height z (mm)", "object height"}, {3, "velocity v_z (mm/s)", "object velocity"}};
  if (has_force) panels.push_back({4, "object/world force (N)", "object/world force"});
  for (std::size_t i = 0; i < panels.size(); ++i) {
    const int top = kTitlePx + kMarkPx + static_cast<int>(i) * (kZoomPx + kGapPx);
    s << reset_panel() << margins(left, top, top + kZoomPx, w, f.height_px);
    s << "set xrange [" << num(w0) << ":" << num(w1) << "]\nset ylabel " << q(panels[i].ylabel) << "\n"
      << "set grid lc rgb \"#e4e4e4\"\nset key top right reverse Left samplen 3\nset offsets 0, 0, graph 0.08, graph 0.08\n";
    s << flat_range(zoom[static_cast<std::size_t>(panels[i].column - 1)]);
    if (i + 1 == panels.size()) s << "set format x \"%g\"\nset xlabel \"time (s)\"\n";
    s << mark_lines(i == 0);
    if (panels[i].column == 4 && !bounce.empty())
      s << "set label " << q(bounce) << " at graph 0.01, graph 0.93 left front\n";
    s << "plot $Z using 1:" << panels[i].column << " with lines lw 1.6 lc rgb " << q(kLineColor) << " title "
      << q(panels[i].key) << "\n";
  }
  // the whole run: the window shaded
  const int overview_top = kTitlePx + kMarkPx + n_zoom * (kZoomPx + kGapPx) + 44;
  s << reset_panel() << "set offsets 0, 0, 0, 0\n" << margins(left, overview_top, overview_top + kOverviewPx, w, f.height_px);
  s << "set xrange [" << num(t0) << ":" << num(t1) << "]\nset ylabel \"z (mm)\"\nset grid lc rgb \"#e4e4e4\"\n"
    << "set key top right reverse Left samplen 3\n"
    << "set object 1 rect from " << num(w0) << ", graph 0 to " << num(w1)
    << ", graph 1 fc rgb \"#fff2cc\" fs solid 1.0 noborder back\n"
    << "set ytics " << num(nice_step(all[1])) << "\n" << flat_range(all[1]);
  s << mark_lines(false);
  if (n_rows == 0) s << "set format x \"%g\"\nset xlabel \"time (s)\"\n";
  s << "plot $O using 1:2 with lines lw 1.2 lc rgb " << q(kLineColor)
    << " title \"object height, whole run (shaded: the window above)\"\n";
  if (n_rows > 0) s << timeline_panel(run, rows, t0, t1, left, overview_top + kOverviewPx, w, f.height_px);
  s << "unset multiplot\nset output\n";
  f.script = s.str();

  std::ostringstream d;
  d << (tr.phase.empty() ? std::string("transition") : "into " + tr.phase);
  if (tr.alert_t) d << ", alert " << fixed(*tr.alert_t, 3) << " s";
  d << ", commit " << fixed(commit, 3) << " s";
  if (tr.startup_end_t) d << ", startup end " << fixed(*tr.startup_end_t, 3) << " s";
  if (!bounce.empty()) d << "; " << bounce;
  if (tr.from_metrics) d << " (summary.json figure5.*)";
  if (!has_force) d << "; no " << prefix << "world_force column";
  f.description = d.str();
  return f;
}

namespace fs = std::filesystem;

std::string not_a_run_dir(const std::string& dir) {
  std::error_code ec;
  const fs::file_status st = fs::status(dir, ec);
  if (!fs::exists(st)) return dir + ": does not exist (expected a run folder written by `dexphase run --out`)";
  if (fs::is_regular_file(st))
    return dir + ": is a file, not a run folder (give the folder that holds signals.csv, summary.json, events.jsonl)";
  if (!fs::is_directory(st)) return dir + ": is not a folder (expected a run folder written by `dexphase run --out`)";
  return {};
}

TransitionChoice choose_transition(const Run& run, const std::string& dir, const std::string& object,
                                   const std::string& phase) {
  const std::string z = "gt_object." + object + ".z", vz = "gt_object." + object + ".vz";
  TransitionChoice choice;
  choice.transition = run.find_transition(phase);
  if (!run.signals.has(z) || !run.signals.has(vz)) {
    std::string objects;
    for (const std::string& n : run.signals.names())
      if (n.rfind("gt_object.", 0) == 0 && n.size() > 12 && n.compare(n.size() - 2, 2, ".z") == 0)
        objects += (objects.empty() ? "" : ", ") + n.substr(10, n.size() - 12);
    choice.skipped = "no object `" + object + "` in " + dir + "/signals.csv (no " + z + " column; objects: " +
                     (objects.empty() ? "none" : objects) + ")";
    choice.no_object = true;
    choice.transition.reset();
  } else if (!choice.transition) {
    choice.skipped = phase.empty()
                         ? "the run has no transition (no alert followed by a startup end, no figure5.* metrics)"
                         : "the run has no commit into " + phase;
  }
  return choice;
}

}  // namespace dexphase::apps
