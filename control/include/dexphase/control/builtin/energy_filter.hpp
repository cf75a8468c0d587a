// The pieces of the short-time energy features (`force_energy`, `skin_accel_energy`,
// docs/event-detection.md): a second-order Butterworth high-pass and a sliding window of
// per-tick sums of squares. Realtime once built: no allocation, no branches on the heap.
#pragma once

#include <cstddef>
#include <vector>

namespace dexphase::control {

// Second-order Butterworth high-pass, bilinear transform pre-warped at the cut-off:
//   |H(f)|^2 = r^4 / (1 + r^4),  r = tan(pi f dt) / tan(pi f_c dt)
// (0 at DC, 1/2 at f_c, 1 at Nyquist). The first sample primes the state as if it had
// always been the input, so a constant signal gives 0 from the start.
class HighPass2 {
 public:
  void design(double cutoff_hz, double dt_s);  // also resets
  void reset() { primed_ = false; }
  double step(double x);
  // |H(f)| of this filter design (for tests and tuning)
  static double gain(double f_hz, double cutoff_hz, double dt_s);

 private:
  double b0_ = 1.0, b1_ = 0.0, b2_ = 0.0, a1_ = 0.0, a2_ = 0.0;
  double x1_ = 0.0, x2_ = 0.0, y1_ = 0.0, y2_ = 0.0;
  bool primed_ = false;
};

// The last `window_ticks` ticks' sums of squares and sample counts; mean() is their
// total over the total count (0 before any sample): the mean square over the window.
class WindowEnergy {
 public:
  explicit WindowEnergy(int window_ticks);
  void reset();
  void push(double sum_sq, int count);
  double mean() const;
  int window_ticks() const { return static_cast<int>(sums_.size()); }

 private:
  std::vector<double> sums_;
  std::vector<int> counts_;
  std::size_t head_ = 0;
};

}  // namespace dexphase::control
