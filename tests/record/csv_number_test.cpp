// signals.csv's numbers (record/src/csv_number.hpp): format_general writes exactly what
// std::to_chars(general, digits) writes, for every kind of double: random bit patterns
// over the whole range, the values a run records, values next to a halfway point between
// two roundings (where the fast path must hand over), integers, powers of ten and their
// neighbours, zeros, subnormals, inf and nan.
#include "csv_number.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>

namespace {

using dexphase::record::detail::format_general;
using dexphase::record::detail::kNumberChars;

std::string reference(double v, int digits) {
  char buf[64];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, digits).ptr);
}

std::string fast(double v, int digits) {
  char buf[kNumberChars];
  return std::string(buf, format_general(v, digits, buf));
}

// counts the mismatches and names the first few
class Checker {
 public:
  void check(double v, int digits) {
    ++checked_;
    const std::string want = reference(v, digits), got = fast(v, digits);
    if (want == got) return;
    if (++failures_ <= 10)
      ADD_FAILURE() << "digits " << digits << ", bits 0x" << std::hex << std::bit_cast<std::uint64_t>(v) << std::dec
                    << ": to_chars `" << want << "`, format_general `" << got << "`";
  }
  ~Checker() { EXPECT_EQ(failures_, 0) << "of " << checked_ << " values"; }

 private:
  long checked_ = 0;
  long failures_ = 0;
};

TEST(CsvNumber, RandomBitPatternsOverTheWholeRange) {
  std::mt19937_64 rng(20261222);
  Checker c;
  for (int i = 0; i < 400000; ++i) {
    const double v = std::bit_cast<double>(rng());
    for (int digits : {9, 1, 6, 15, 17}) c.check(v, digits);
  }
}

TEST(CsvNumber, ValuesOfTheSizeARunRecords) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> exponent(-25.0, 12.0), sign(-1.0, 1.0);
  Checker c;
  for (int i = 0; i < 1000000; ++i) {
    const double v = std::copysign(std::pow(10.0, exponent(rng)), sign(rng));
    c.check(v, 9);
    if (i % 8 == 0)
      for (int digits = 1; digits <= 17; ++digits) c.check(v, digits);
  }
}

// d-digit decimals followed by a 5: the exact halfway points, and the doubles on either
// side of where each lands
TEST(CsvNumber, NextToHalfwayBetweenTwoRoundings) {
  std::mt19937_64 rng(11);
  Checker c;
  for (int digits : {1, 3, 9, 12, 15}) {
    std::uniform_int_distribution<long long> mantissa(static_cast<long long>(std::pow(10.0, digits - 1)),
                                                      static_cast<long long>(std::pow(10.0, digits)) - 1);
    std::uniform_int_distribution<int> exponent(-30, 30);
    for (int i = 0; i < 50000; ++i) {
      const std::string text = std::to_string(mantissa(rng)) + "5e" + std::to_string(exponent(rng));
      double v = 0.0;
      std::from_chars(text.data(), text.data() + text.size(), v);
      double below = v, above = v;
      for (int step = 0; step < 3; ++step) {
        c.check(below, digits);
        c.check(above, digits);
        c.check(-above, digits);
        below = std::nextafter(below, 0.0);
        above = std::nextafter(above, std::numeric_limits<double>::infinity());
      }
    }
  }
  // halfway points that are doubles exactly (ties: to_chars decides them)
  for (double v : {0.5, 2.5, 1.25, 0.125, 1234567885.0, 123456788.5, 9999999995.0, 99999999.5, 0.0009765625})
    for (int digits = 1; digits <= 17; ++digits) c.check(v, digits);
}

TEST(CsvNumber, IntegersPowersOfTenAndTheirNeighbours) {
  Checker c;
  for (long long i = -20000; i <= 20000; ++i) c.check(static_cast<double>(i), 9);
  for (int e = -330; e <= 310; ++e) {
    const double p = std::pow(10.0, e);
    double lo = p, hi = p;
    for (int step = 0; step < 4; ++step) {
      for (int digits : {1, 2, 8, 9, 10, 15, 16}) {
        c.check(lo, digits);
        c.check(hi, digits);
      }
      lo = std::nextafter(lo, 0.0);
      hi = std::nextafter(hi, std::numeric_limits<double>::infinity());
    }
  }
  // 9.99999999x and friends: the rounding carries into a new first digit
  for (double v : {9.9999999949, 9.999999995, 9.9999999951, 0.00099999999951, 99999999.96, 999999999.6, 1e-5,
                   0.0001, 0.000099999999996, 123456789.0, 100000000.0, 1e9})
    for (int digits = 1; digits <= 17; ++digits) c.check(v, digits);
}

TEST(CsvNumber, ZerosSubnormalsInfinitiesAndNan) {
  Checker c;
  const double inf = std::numeric_limits<double>::infinity();
  for (double v : {0.0, -0.0, inf, -inf, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::min(),
                   std::numeric_limits<double>::max(), std::numeric_limits<double>::denorm_min(),
                   -std::numeric_limits<double>::denorm_min(), std::nextafter(std::numeric_limits<double>::min(), 0.0),
                   std::numeric_limits<double>::epsilon()})
    for (int digits = 1; digits <= 17; ++digits) c.check(v, digits);
  EXPECT_EQ(fast(-0.0, 9), "-0");
  EXPECT_EQ(fast(0.0, 9), "0");
  EXPECT_EQ(fast(-1.5e-7, 9), "-1.5e-07");
  EXPECT_EQ(fast(0.0001, 9), "0.0001");
  EXPECT_EQ(fast(123456789.4, 9), "123456789");
  EXPECT_EQ(fast(1234567894.0, 9), "1.23456789e+09");
  EXPECT_EQ(fast(1e100, 9), "1e+100");
}

}  // namespace
