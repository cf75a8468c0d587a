#include "dexphase/control/core/cdf.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace dexphase::control {
namespace {
double clamp01(double v) { return v < 0.0 ? 0.0 : (v > 1.0 ? 1.0 : v); }
void require_finite(double v, const char* what) {
  if (!std::isfinite(v)) throw std::invalid_argument(std::string(what) + " must be a finite number");
}
}  // namespace

Cdf Cdf::step(double x0, bool rising) {
  require_finite(x0, "x0");
  Cdf c;
  c.family_ = Family::kStep;
  c.rising_ = rising;
  c.x_[0] = x0;
  c.n_ = 1;
  return c;
}

Cdf Cdf::ramp(double x0, double x1) {
  require_finite(x0, "x0");
  require_finite(x1, "x1");
  if (x0 == x1) throw std::invalid_argument("x0 and x1 must differ (use a step for a jump)");
  Cdf c;
  c.family_ = Family::kRamp;
  c.x_[0] = x0;
  c.x_[1] = x1;
  c.n_ = 2;
  return c;
}

Cdf Cdf::trapezoid(double a, double b, double c, double d) {
  require_finite(a, "a");
  require_finite(b, "b");
  require_finite(c, "c");
  require_finite(d, "d");
  if (!(a <= b && b <= c && c <= d)) throw std::invalid_argument("expected a <= b <= c <= d");
  Cdf out;
  out.family_ = Family::kTrapezoid;
  out.x_ = {a, b, c, d};
  out.n_ = 4;
  return out;
}

Cdf Cdf::sigmoid(double center, double scale) {
  require_finite(center, "center");
  require_finite(scale, "scale");
  if (scale == 0.0) throw std::invalid_argument("scale must be non-zero (negative for a falling sigmoid)");
  Cdf c;
  c.family_ = Family::kSigmoid;
  c.x_[0] = center;
  c.x_[1] = scale;
  c.n_ = 2;
  return c;
}

Cdf Cdf::piecewise_linear(const double* xs, const double* ys, int n) {
  if (n < 2 || n > kMaxPoints)
    throw std::invalid_argument("expected 2 to " + std::to_string(kMaxPoints) + " points, got " +
                                std::to_string(n));
  Cdf c;
  c.family_ = Family::kPiecewiseLinear;
  c.n_ = n;
  for (int i = 0; i < n; ++i) {
    require_finite(xs[i], "x");
    require_finite(ys[i], "y");
    if (ys[i] < 0.0 || ys[i] > 1.0) throw std::invalid_argument("every y must lie in [0, 1]");
    if (i > 0 && !(xs[i] > xs[i - 1])) throw std::invalid_argument("x must be strictly increasing");
    c.x_[static_cast<std::size_t>(i)] = xs[i];
    c.y_[static_cast<std::size_t>(i)] = ys[i];
  }
  return c;
}

Cdf Cdf::one() {
  Cdf c;
  c.family_ = Family::kStep;
  c.rising_ = true;
  c.x_[0] = -INFINITY;
  c.n_ = 1;
  return c;
}

double Cdf::operator()(double x) const {
  if (std::isnan(x)) return 0.0;
  switch (family_) {
    case Family::kStep:
      return (x >= x_[0]) == rising_ ? 1.0 : 0.0;
    case Family::kRamp:
      return clamp01((x - x_[0]) / (x_[1] - x_[0]));
    case Family::kTrapezoid: {
      const double a = x_[0], b = x_[1], c = x_[2], d = x_[3];
      if (x < a || x > d) return 0.0;
      if (x < b) return (x - a) / (b - a);
      if (x <= c) return 1.0;
      return d > c ? (d - x) / (d - c) : 0.0;
    }
    case Family::kSigmoid:
      return 1.0 / (1.0 + std::exp(-(x - x_[0]) / x_[1]));
    case Family::kPiecewiseLinear: {
      if (x <= x_[0]) return y_[0];
      for (int i = 1; i < n_; ++i) {
        const auto k = static_cast<std::size_t>(i);
        if (x <= x_[k]) {
          const double s = (x - x_[k - 1]) / (x_[k] - x_[k - 1]);
          return y_[k - 1] + s * (y_[k] - y_[k - 1]);
        }
      }
      return y_[static_cast<std::size_t>(n_ - 1)];
    }
  }
  return 0.0;
}

const char* Cdf::family_name(Family f) {
  switch (f) {
    case Family::kStep: return "step";
    case Family::kRamp: return "ramp";
    case Family::kTrapezoid: return "trapezoid";
    case Family::kSigmoid: return "sigmoid";
    case Family::kPiecewiseLinear: return "piecewise_linear";
  }
  return "?";
}

std::string Cdf::describe() const {
  std::ostringstream os;
  os << family_name(family_) << "(";
  switch (family_) {
    case Family::kStep: os << (rising_ ? ">= " : "< ") << x_[0]; break;
    case Family::kRamp: os << x_[0] << " -> " << x_[1]; break;
    case Family::kTrapezoid: os << x_[0] << ", " << x_[1] << ", " << x_[2] << ", " << x_[3]; break;
    case Family::kSigmoid: os << "center " << x_[0] << ", scale " << x_[1]; break;
    case Family::kPiecewiseLinear:
      for (int i = 0; i < n_; ++i) {
        const auto k = static_cast<std::size_t>(i);
        os << (i ? ", " : "") << "(" << x_[k] << ", " << y_[k] << ")";
      }
      break;
  }
  os << ")";
  return os.str();
}

}  // namespace dexphase::control
