// Confidence distribution functions: Psi(f): F -> [0, 1].
//
// A c.d.f. says how strongly one feature value supports one event (Hyde, Tremblay and
// Cutkosky 1995, section 4). The same feature has a different c.d.f. for each event.
// Values are clamped to [0, 1]; every family is monotone or unimodal and cheap to
// evaluate (no allocation, no branches on the heap).
#pragma once

#include <array>
#include <string>

namespace dexphase::control {

class Cdf {
 public:
  enum class Family {
    kStep,             // 0 below x0, 1 at and above (or the reverse when falling)
    kRamp,             // 0 at x0, 1 at x1, linear between; x1 < x0 gives a falling ramp
    kTrapezoid,        // 0 below a, rising to 1 at b, 1 until c, falling to 0 at d
    kSigmoid,          // 1 / (1 + exp(-(x - center) / scale)); scale < 0 falls
    kPiecewiseLinear,  // through (x_i, y_i), x strictly increasing, held flat outside
  };
  static constexpr int kMaxPoints = 16;

  // Builders; they throw std::invalid_argument with a message naming the parameter.
  static Cdf step(double x0, bool rising = true);
  static Cdf ramp(double x0, double x1);
  static Cdf trapezoid(double a, double b, double c, double d);
  static Cdf sigmoid(double center, double scale);
  static Cdf piecewise_linear(const double* xs, const double* ys, int n);
  // A constant 1 (the c.d.f. of "no opinion").
  static Cdf one();

  // Psi(x), in [0, 1]. NaN input gives 0: a broken sensor supports no event.
  double operator()(double x) const;

  Family family() const { return family_; }
  // Short human description, e.g. "ramp(0.05 -> 0.3)".
  std::string describe() const;
  // Name of a family as written in task files ("step", "ramp", ...).
  static const char* family_name(Family f);

 private:
  Family family_ = Family::kStep;
  bool rising_ = true;
  int n_ = 0;
  std::array<double, kMaxPoints> x_{};
  std::array<double, kMaxPoints> y_{};
};

}  // namespace dexphase::control
