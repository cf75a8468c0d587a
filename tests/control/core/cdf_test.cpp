// Confidence distribution functions: shapes, clamping, and input checks.
#include "dexphase/control/core/cdf.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace dexphase::control {
namespace {

TEST(Cdf, StepRisesAtThreshold) {
  const Cdf c = Cdf::step(0.5);
  EXPECT_EQ(c(0.49), 0.0);
  EXPECT_EQ(c(0.5), 1.0);
  EXPECT_EQ(c(2.0), 1.0);
  const Cdf f = Cdf::step(0.5, /*rising=*/false);
  EXPECT_EQ(f(0.49), 1.0);
  EXPECT_EQ(f(0.5), 0.0);
}

TEST(Cdf, RampIsLinearAndClamped) {
  const Cdf c = Cdf::ramp(1.0, 3.0);
  EXPECT_DOUBLE_EQ(c(0.0), 0.0);
  EXPECT_DOUBLE_EQ(c(2.0), 0.5);
  EXPECT_DOUBLE_EQ(c(2.5), 0.75);
  EXPECT_DOUBLE_EQ(c(9.0), 1.0);
  const Cdf falling = Cdf::ramp(3.0, 1.0);
  EXPECT_DOUBLE_EQ(falling(2.5), 0.25);
  EXPECT_DOUBLE_EQ(falling(0.0), 1.0);
}

TEST(Cdf, TrapezoidHasPlateau) {
  const Cdf c = Cdf::trapezoid(0.0, 1.0, 2.0, 4.0);
  EXPECT_DOUBLE_EQ(c(-1.0), 0.0);
  EXPECT_DOUBLE_EQ(c(0.5), 0.5);
  EXPECT_DOUBLE_EQ(c(1.5), 1.0);
  EXPECT_DOUBLE_EQ(c(3.0), 0.5);
  EXPECT_DOUBLE_EQ(c(4.5), 0.0);
}

TEST(Cdf, SigmoidCentreIsHalf) {
  const Cdf c = Cdf::sigmoid(2.0, 0.1);
  EXPECT_DOUBLE_EQ(c(2.0), 0.5);
  EXPECT_GT(c(3.0), 0.9999);
  EXPECT_LT(c(1.0), 1e-4);
  const Cdf f = Cdf::sigmoid(2.0, -0.1);
  EXPECT_GT(f(1.0), 0.9999);
}

TEST(Cdf, PiecewiseLinearInterpolatesAndHolds) {
  const double xs[] = {0.0, 1.0, 3.0};
  const double ys[] = {0.2, 1.0, 0.0};
  const Cdf c = Cdf::piecewise_linear(xs, ys, 3);
  EXPECT_DOUBLE_EQ(c(-5.0), 0.2);
  EXPECT_DOUBLE_EQ(c(0.5), 0.6);
  EXPECT_DOUBLE_EQ(c(2.0), 0.5);
  EXPECT_DOUBLE_EQ(c(10.0), 0.0);
}

TEST(Cdf, NanSupportsNoEvent) {
  EXPECT_EQ(Cdf::ramp(0, 1)(std::nan("")), 0.0);
  EXPECT_EQ(Cdf::one()(std::nan("")), 0.0);
  EXPECT_EQ(Cdf::one()(-1e300), 1.0);
}

TEST(Cdf, RejectsBadParameters) {
  EXPECT_THROW(Cdf::ramp(1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(Cdf::trapezoid(0, 2, 1, 3), std::invalid_argument);
  EXPECT_THROW(Cdf::sigmoid(0, 0), std::invalid_argument);
  const double xs[] = {0.0, 0.0};
  const double ys[] = {0.0, 1.0};
  EXPECT_THROW(Cdf::piecewise_linear(xs, ys, 2), std::invalid_argument);
  const double ys_bad[] = {0.0, 1.5};
  const double xs_ok[] = {0.0, 1.0};
  EXPECT_THROW(Cdf::piecewise_linear(xs_ok, ys_bad, 2), std::invalid_argument);
  EXPECT_THROW(Cdf::piecewise_linear(xs_ok, ys, 1), std::invalid_argument);
}

}  // namespace
}  // namespace dexphase::control
