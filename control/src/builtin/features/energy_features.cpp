// Short-time energy features (the paper's section 5: "maximum short-time energies of
// force and skin acceleration sensors"). A signal goes through a second-order
// Butterworth high-pass at `cutoff_hz` (bilinear transform, pre-warped so that the gain
// at the cut-off is exactly 1/sqrt(2)); the feature is the mean of its square over the
// last `window_s` seconds, the largest over the chosen fingers. Slow changes (the carry
// itself, gravity, a steady squeeze) fall below the cut-off; impacts, jolts and texture
// vibration pass. Everything is sized at construction: the tick path allocates nothing.
//
//   force_energy       fingertip force (the chosen tip-frame axes, summed), sampled once
//                      per control tick; N^2
//   skin_accel_energy  skin accelerometer, every sample of the tick (its own rate); (m/s^2)^2
//
// And velocity_deficit: how much of the commanded fingertip velocity (a Cartesian or
// object law's, CommandContext) the tips fail to achieve: a carry that stalls.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "builtin/builtins.hpp"
#include "dexphase/control/core/data_manager.hpp"
#include "dexphase/control/builtin/energy_filter.hpp"

namespace dexphase::control {

void HighPass2::design(double cutoff_hz, double dt_s) {
  const double k = std::tan(M_PI * cutoff_hz * dt_s);
  const double norm = 1.0 / (1.0 + M_SQRT2 * k + k * k);
  b0_ = norm;
  b1_ = -2.0 * norm;
  b2_ = norm;
  a1_ = 2.0 * (k * k - 1.0) * norm;
  a2_ = (1.0 - M_SQRT2 * k + k * k) * norm;
  primed_ = false;
}

double HighPass2::step(double x) {
  if (!primed_) {  // as if x had always been the input: no start-up transient
    x1_ = x2_ = x;
    y1_ = y2_ = 0.0;
    primed_ = true;
  }
  const double y = b0_ * x + b1_ * x1_ + b2_ * x2_ - a1_ * y1_ - a2_ * y2_;
  x2_ = x1_;
  x1_ = x;
  y2_ = y1_;
  y1_ = y;
  return y;
}

double HighPass2::gain(double f_hz, double cutoff_hz, double dt_s) {
  const double r = std::tan(M_PI * f_hz * dt_s) / std::tan(M_PI * cutoff_hz * dt_s);
  const double r4 = r * r * r * r;
  return std::sqrt(r4 / (1.0 + r4));
}

WindowEnergy::WindowEnergy(int window_ticks)
    : sums_(static_cast<std::size_t>(std::max(1, window_ticks)), 0.0),
      counts_(static_cast<std::size_t>(std::max(1, window_ticks)), 0) {}

void WindowEnergy::reset() {
  std::fill(sums_.begin(), sums_.end(), 0.0);
  std::fill(counts_.begin(), counts_.end(), 0);
  head_ = 0;
}

void WindowEnergy::push(double sum_sq, int count) {
  sums_[head_] = sum_sq;
  counts_[head_] = count;
  head_ = (head_ + 1) % sums_.size();
}

double WindowEnergy::mean() const {
  double s = 0.0;
  long n = 0;
  for (std::size_t i = 0; i < sums_.size(); ++i) {
    s += sums_[i];
    n += counts_[i];
  }
  return n > 0 ? s / static_cast<double>(n) : 0.0;
}

namespace builtin {
namespace {

int window_ticks(double window_s, double period_s) { return std::max(1, static_cast<int>(std::lround(window_s / period_s))); }

// max over fingers of the windowed mean square of the high-passed tip force
class ForceEnergy final : public Feature {
 public:
  ForceEnergy(std::vector<int> fingers, std::vector<int> axes, double window_s, double cutoff_hz, double period_s)
      : fingers_(std::move(fingers)), axes_(std::move(axes)) {
    filters_.resize(fingers_.size() * 3);
    for (HighPass2& h : filters_) h.design(cutoff_hz, period_s);
    windows_.assign(fingers_.size(), WindowEnergy(window_ticks(window_s, period_s)));
  }
  void reset() override {
    for (HighPass2& h : filters_) h.reset();
    for (WindowEnergy& w : windows_) w.reset();
  }
  double update(const DataManager& dm) override {
    const auto& f = dm.sensors().tip_force;
    double best = 0.0;
    for (std::size_t i = 0; i < fingers_.size(); ++i) {
      double sq = 0.0;
      for (int a : axes_) {
        const double y = filters_[3 * i + static_cast<std::size_t>(a)].step(f(a, fingers_[i]));
        sq += y * y;
      }
      windows_[i].push(sq, 1);
      best = std::max(best, windows_[i].mean());
    }
    return best;
  }

 private:
  std::vector<int> fingers_, axes_;
  std::vector<HighPass2> filters_;
  std::vector<WindowEnergy> windows_;
};

// max over fingers of the windowed mean square of the high-passed skin stress rate
// (SensorFrame::stress_rate, kPa/s), sampled once per tick
class StressRateEnergy final : public Feature {
 public:
  StressRateEnergy(std::vector<int> fingers, double window_s, double cutoff_hz, double period_s)
      : fingers_(std::move(fingers)) {
    filters_.resize(fingers_.size());
    for (HighPass2& h : filters_) h.design(cutoff_hz, period_s);
    windows_.assign(fingers_.size(), WindowEnergy(window_ticks(window_s, period_s)));
  }
  void reset() override {
    for (HighPass2& h : filters_) h.reset();
    for (WindowEnergy& w : windows_) w.reset();
  }
  double update(const DataManager& dm) override {
    const auto& sr = dm.sensors().stress_rate;
    double best = 0.0;
    for (std::size_t i = 0; i < fingers_.size(); ++i) {
      const double y = filters_[i].step(sr[fingers_[i]]);
      windows_[i].push(y * y, 1);
      best = std::max(best, windows_[i].mean());
    }
    return best;
  }

 private:
  std::vector<int> fingers_;
  std::vector<HighPass2> filters_;
  std::vector<WindowEnergy> windows_;
};

// max over fingers of the windowed mean square of the high-passed skin acceleration; the
// filter runs at the accelerometer's own rate (samples per tick / control period),
// designed on the first tick that brings samples
class SkinEnergy final : public Feature {
 public:
  SkinEnergy(std::vector<int> fingers, double window_s, double cutoff_hz, double period_s)
      : fingers_(std::move(fingers)), cutoff_hz_(cutoff_hz), period_s_(period_s) {
    filters_.resize(fingers_.size());
    windows_.assign(fingers_.size(), WindowEnergy(window_ticks(window_s, period_s)));
  }
  void reset() override {
    samples_ = 0;
    for (WindowEnergy& w : windows_) w.reset();
  }
  double update(const DataManager& dm) override {
    const auto& a = dm.sensors().skin_accel;
    const int n = static_cast<int>(a.cols());
    if (n == 0) return 0.0;
    if (n != samples_) {
      samples_ = n;
      for (HighPass2& h : filters_) h.design(cutoff_hz_, period_s_ / n);
    }
    double best = 0.0;
    for (std::size_t i = 0; i < fingers_.size(); ++i) {
      double sq = 0.0;
      for (int j = 0; j < n; ++j) {
        const double y = filters_[i].step(a(fingers_[i], j));
        sq += y * y;
      }
      windows_[i].push(sq, n);
      best = std::max(best, windows_[i].mean());
    }
    return best;
  }

 private:
  std::vector<int> fingers_;
  double cutoff_hz_, period_s_;
  int samples_ = 0;
  std::vector<HighPass2> filters_;
  std::vector<WindowEnergy> windows_;
};

// The part of the commanded fingertip velocity not achieved along its direction,
// 1 - v . v_c / |v_c|^2 (0: on track, 1: stalled, > 1: going back), the largest over the
// fingers; 0 while a finger is commanded slower than min_speed or no law commands it.
class VelocityDeficit final : public Feature {
 public:
  VelocityDeficit(std::vector<int> fingers, double min_speed) : fingers_(std::move(fingers)), min_speed_(min_speed) {}
  double update(const DataManager& dm) override {
    const CommandContext& cc = dm.command_context();
    double best = 0.0;
    for (int f : fingers_) {
      const auto fi = static_cast<std::size_t>(f);
      if (fi >= cc.tip_tick.size() || !CommandContext::fresh(cc.tip_tick[fi], dm.tick_count())) continue;
      const Eigen::Vector3d vc = cc.tip_velocity_B.col(f);
      const double v2 = vc.squaredNorm();
      if (v2 < min_speed_ * min_speed_) continue;
      best = std::max(best, 1.0 - dm.tip_velocity_B(f).dot(vc) / v2);
    }
    return best;
  }

 private:
  std::vector<int> fingers_;
  double min_speed_;
};

// `finger: NAME` or `fingers: [NAME, ...]`; neither: every finger of the hand
std::vector<int> read_fingers(YamlReader& r, const HandModel& hand, bool& ok) {
  std::vector<int> out;
  ok = true;
  if (r.has("finger") && r.has("fingers")) {
    r.error("fingers", "give `finger` or `fingers`, not both");
    r.accept("finger");
    r.accept("fingers");
    ok = false;
    return out;
  }
  if (r.has("finger")) {
    const int f = read_finger(r, "finger", hand);
    if (f < 0) ok = false;
    out.push_back(f);
    return out;
  }
  if (r.has("fingers")) {
    for (const std::string& name : r.strings("fingers")) {
      const int f = hand.finger_index(name);
      if (f < 0) {
        std::string names;
        for (const auto& fi : hand.fingers()) names += (names.empty() ? "" : ", ") + fi.name;
        r.error("fingers", "unknown finger `" + name + "`; the hand's fingers are " + names);
        ok = false;
      }
      out.push_back(f);
    }
    if (out.empty()) {
      r.error("fingers", "expected at least one finger name");
      ok = false;
    }
    return out;
  }
  for (int f = 0; f < static_cast<int>(hand.fingers().size()); ++f) out.push_back(f);
  return out;
}

// the longest window: its ring holds window_s / period_s entries per finger
constexpr double kMaxWindowS = 10.0;

struct Common {
  std::vector<int> fingers;
  double window_s = 0.005, cutoff_hz = 20.0;
  bool ok = true;
};

Common read_common(YamlReader& r, const BuildContext& ctx, double default_cutoff_hz) {
  Common c;
  c.fingers = read_fingers(r, ctx.hand, c.ok);
  c.window_s = r.number("window_s", 0.005, Range::positive_at_most(kMaxWindowS));
  c.cutoff_hz = r.number("cutoff_hz", default_cutoff_hz, rate_range());
  if (c.window_s < ctx.control_period_s) {
    r.error("window_s", "the window must hold at least one control period (" + std::to_string(ctx.control_period_s) +
                            " s)");
    c.ok = false;
  }
  return c;
}

}  // namespace

static Manifest energy_manifest(const std::string& cutoff_hz, bool axes) {
  Manifest m{{param::value("finger", "finger", "", "", "one finger of the hand (or `fingers`)"),
                   param::value("fingers", "list of fingers", "", "all", "fingers of the hand (or `finger`)")},
             true};
  if (axes) m.params.push_back(param::value("axes", "string", "", "xyz", "tip-frame axes among x, y, z, each once"));
  m.params.push_back(param::number("window_s", "s", Range::positive_at_most(kMaxWindowS), "0.005", "the energy's window"));
  m.params.push_back(param::number("cutoff_hz", "Hz", rate_range(), cutoff_hz,
                                   "the high-pass cut-off, below the sampling rate's Nyquist frequency"));
  return m;
}

void register_energy_features(Registry& r) {
  r.add_feature(
      "force_energy",
      {FeatureKind::kSensor,
       [](YamlReader& rd, const BuildContext& ctx) -> std::unique_ptr<Feature> {
         Common c = read_common(rd, ctx, 20.0);
         const std::string axes = rd.string("axes", "xyz");
         std::vector<int> ax;
         for (char ch : axes) {
           if (ch < 'x' || ch > 'z' || std::find(ax.begin(), ax.end(), ch - 'x') != ax.end()) {
             rd.error("axes", "expected tip-frame axes among x, y, z, each at most once (e.g. `xyz`, `x`, `yz`)");
             return nullptr;
           }
           ax.push_back(ch - 'x');
         }
         if (ax.empty()) {
           rd.error("axes", "expected at least one axis");
           return nullptr;
         }
         const double nyquist = 0.5 / ctx.control_period_s;
         if (c.cutoff_hz >= nyquist) {
           rd.error("cutoff_hz", "the cut-off must lie below the control rate's Nyquist frequency (" +
                                     std::to_string(nyquist) + " Hz)");
           return nullptr;
         }
         if (!c.ok) return nullptr;
         return std::make_unique<ForceEnergy>(c.fingers, ax, c.window_s, c.cutoff_hz, ctx.control_period_s);
       },
       "short-time energy of the high-passed fingertip force, max over fingers (N^2). params: finger or fingers "
       "(default all), axes (tip frame, default xyz), window_s (s, default 0.005), cutoff_hz (Hz, default 20)",
       energy_manifest("20", true)});
  r.add_feature("velocity_deficit",
                {FeatureKind::kSensor,
                 [](YamlReader& rd, const BuildContext& ctx) -> std::unique_ptr<Feature> {
                   bool ok = true;
                   std::vector<int> fingers = read_fingers(rd, ctx.hand, ok);
                   const double min_speed = rd.number("min_speed", 0.002, Range::positive_only());
                   if (!ok) return nullptr;
                   return std::make_unique<VelocityDeficit>(std::move(fingers), min_speed);
                 },
                 "part of the commanded fingertip velocity not achieved, 1 - v.v_c/|v_c|^2, max over fingers (0 on "
                 "track, 1 stalled). params: finger or fingers (default all), min_speed (m/s, default 0.002)",
                 Manifest{{param::value("finger", "finger", "", "", "one finger of the hand (or `fingers`)"),
                   param::value("fingers", "list of fingers", "", "all", "fingers of the hand (or `finger`)"),
                           param::number("min_speed", "m/s", Range::positive_only(), "0.002",
                                         "commanded speeds below it count as not moving")},
                          true}});
  r.add_feature(
      "stress_rate_energy",
      {FeatureKind::kSensor,
       [](YamlReader& rd, const BuildContext& ctx) -> std::unique_ptr<Feature> {
         Common c = read_common(rd, ctx, 5.0);
         const double nyquist = 0.5 / ctx.control_period_s;
         if (c.cutoff_hz >= nyquist) {
           rd.error("cutoff_hz", "the cut-off must lie below the control rate's Nyquist frequency (" +
                                     std::to_string(nyquist) + " Hz)");
           return nullptr;
         }
         if (!c.ok) return nullptr;
         return std::make_unique<StressRateEnergy>(c.fingers, c.window_s, c.cutoff_hz, ctx.control_period_s);
       },
       "short-time energy of the high-passed skin stress rate, max over fingers ((kPa/s)^2). params: finger or "
       "fingers (default all), window_s (s, default 0.005), cutoff_hz (Hz, default 5)",
       energy_manifest("5", false)});
  r.add_feature(
      "skin_accel_energy",
      {FeatureKind::kSensor,
       [](YamlReader& rd, const BuildContext& ctx) -> std::unique_ptr<Feature> {
         Common c = read_common(rd, ctx, 30.0);
         if (!c.ok) return nullptr;
         return std::make_unique<SkinEnergy>(c.fingers, c.window_s, c.cutoff_hz, ctx.control_period_s);
       },
       "short-time energy of the high-passed skin acceleration, max over fingers ((m/s^2)^2). params: finger or "
       "fingers (default all), window_s (s, default 0.005), cutoff_hz (Hz, default 30; below the skin rate's "
       "Nyquist frequency)",
       energy_manifest("30", false)});
}

}  // namespace builtin
}  // namespace dexphase::control
