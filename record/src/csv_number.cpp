// The CSV's numbers (csv_number.hpp): the digits of a double rounded to a few significant
// digits, from one 64 x 64-bit product with a power of ten, and std::to_chars whenever
// that product cannot decide (a value close to halfway between two roundings, a subnormal
// or a value beyond 1e+-40).
#include "csv_number.hpp"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace dexphase::record::detail {
namespace {

static_assert(std::numeric_limits<double>::is_iec559 && std::numeric_limits<double>::digits == 53);
// GCC's and Clang's 128-bit integer: the full product of two 64-bit ones
__extension__ typedef unsigned __int128 U128;

// 10^p ~= c * 2^b, c in [2^63, 2^64) rounded to nearest, for p in [kMinPow, kMaxPow].
// Generated with Python's integers: for each p, the b with 2^63 <= 10^p / 2^b < 2^64, and
// c = round(10^p / 2^b).
struct Pow10 {
  std::uint64_t c;
  int b;
};
constexpr int kMinPow = -48;
constexpr int kMaxPow = 48;
constexpr Pow10 kPow10[] = {
    {0xbb127c53b17ec159u, -223},  // 1e-48
    {0xe9d71b689dde71b0u, -220},  // 1e-47
    {0x9226712162ab070eu, -216},  // 1e-46
    {0xb6b00d69bb55c8d1u, -213},  // 1e-45
    {0xe45c10c42a2b3b06u, -210},  // 1e-44
    {0x8eb98a7a9a5b04e3u, -206},  // 1e-43
    {0xb267ed1940f1c61cu, -203},  // 1e-42
    {0xdf01e85f912e37a3u, -200},  // 1e-41
    {0x8b61313bbabce2c6u, -196},  // 1e-40
    {0xae397d8aa96c1b78u, -193},  // 1e-39
    {0xd9c7dced53c72256u, -190},  // 1e-38
    {0x881cea14545c7575u, -186},  // 1e-37
    {0xaa242499697392d3u, -183},  // 1e-36
    {0xd4ad2dbfc3d07788u, -180},  // 1e-35
    {0x84ec3c97da624ab5u, -176},  // 1e-34
    {0xa6274bbdd0fadd62u, -173},  // 1e-33
    {0xcfb11ead453994bau, -170},  // 1e-32
    {0x81ceb32c4b43fcf5u, -166},  // 1e-31
    {0xa2425ff75e14fc32u, -163},  // 1e-30
    {0xcad2f7f5359a3b3eu, -160},  // 1e-29
    {0xfd87b5f28300ca0eu, -157},  // 1e-28
    {0x9e74d1b791e07e48u, -153},  // 1e-27
    {0xc612062576589ddbu, -150},  // 1e-26
    {0xf79687aed3eec551u, -147},  // 1e-25
    {0x9abe14cd44753b53u, -143},  // 1e-24
    {0xc16d9a0095928a27u, -140},  // 1e-23
    {0xf1c90080baf72cb1u, -137},  // 1e-22
    {0x971da05074da7befu, -133},  // 1e-21
    {0xbce5086492111aebu, -130},  // 1e-20
    {0xec1e4a7db69561a5u, -127},  // 1e-19
    {0x9392ee8e921d5d07u, -123},  // 1e-18
    {0xb877aa3236a4b449u, -120},  // 1e-17
    {0xe69594bec44de15bu, -117},  // 1e-16
    {0x901d7cf73ab0acd9u, -113},  // 1e-15
    {0xb424dc35095cd80fu, -110},  // 1e-14
    {0xe12e13424bb40e13u, -107},  // 1e-13
    {0x8cbccc096f5088ccu, -103},  // 1e-12
    {0xafebff0bcb24aaffu, -100},  // 1e-11
    {0xdbe6fecebdedd5bfu, -97},  // 1e-10
    {0x89705f4136b4a597u, -93},  // 1e-9
    {0xabcc77118461cefdu, -90},  // 1e-8
    {0xd6bf94d5e57a42bcu, -87},  // 1e-7
    {0x8637bd05af6c69b6u, -83},  // 1e-6
    {0xa7c5ac471b478423u, -80},  // 1e-5
    {0xd1b71758e219652cu, -77},  // 1e-4
    {0x83126e978d4fdf3bu, -73},  // 1e-3
    {0xa3d70a3d70a3d70au, -70},  // 1e-2
    {0xcccccccccccccccdu, -67},  // 1e-1
    {0x8000000000000000u, -63},  // 1e0
    {0xa000000000000000u, -60},  // 1e1
    {0xc800000000000000u, -57},  // 1e2
    {0xfa00000000000000u, -54},  // 1e3
    {0x9c40000000000000u, -50},  // 1e4
    {0xc350000000000000u, -47},  // 1e5
    {0xf424000000000000u, -44},  // 1e6
    {0x9896800000000000u, -40},  // 1e7
    {0xbebc200000000000u, -37},  // 1e8
    {0xee6b280000000000u, -34},  // 1e9
    {0x9502f90000000000u, -30},  // 1e10
    {0xba43b74000000000u, -27},  // 1e11
    {0xe8d4a51000000000u, -24},  // 1e12
    {0x9184e72a00000000u, -20},  // 1e13
    {0xb5e620f480000000u, -17},  // 1e14
    {0xe35fa931a0000000u, -14},  // 1e15
    {0x8e1bc9bf04000000u, -10},  // 1e16
    {0xb1a2bc2ec5000000u, -7},  // 1e17
    {0xde0b6b3a76400000u, -4},  // 1e18
    {0x8ac7230489e80000u, 0},  // 1e19
    {0xad78ebc5ac620000u, 3},  // 1e20
    {0xd8d726b7177a8000u, 6},  // 1e21
    {0x878678326eac9000u, 10},  // 1e22
    {0xa968163f0a57b400u, 13},  // 1e23
    {0xd3c21bcecceda100u, 16},  // 1e24
    {0x84595161401484a0u, 20},  // 1e25
    {0xa56fa5b99019a5c8u, 23},  // 1e26
    {0xcecb8f27f4200f3au, 26},  // 1e27
    {0x813f3978f8940984u, 30},  // 1e28
    {0xa18f07d736b90be5u, 33},  // 1e29
    {0xc9f2c9cd04674edfu, 36},  // 1e30
    {0xfc6f7c4045812296u, 39},  // 1e31
    {0x9dc5ada82b70b59eu, 43},  // 1e32
    {0xc5371912364ce305u, 46},  // 1e33
    {0xf684df56c3e01bc7u, 49},  // 1e34
    {0x9a130b963a6c115cu, 53},  // 1e35
    {0xc097ce7bc90715b3u, 56},  // 1e36
    {0xf0bdc21abb48db20u, 59},  // 1e37
    {0x96769950b50d88f4u, 63},  // 1e38
    {0xbc143fa4e250eb31u, 66},  // 1e39
    {0xeb194f8e1ae525fdu, 69},  // 1e40
    {0x92efd1b8d0cf37beu, 73},  // 1e41
    {0xb7abc627050305aeu, 76},  // 1e42
    {0xe596b7b0c643c719u, 79},  // 1e43
    {0x8f7e32ce7bea5c70u, 83},  // 1e44
    {0xb35dbf821ae4f38cu, 86},  // 1e45
    {0xe0352f62a19e306fu, 89},  // 1e46
    {0x8c213d9da502de45u, 93},  // 1e47
    {0xaf298d050e4395d7u, 96},  // 1e48
};
static_assert(sizeof kPow10 / sizeof kPow10[0] == kMaxPow - kMinPow + 1);

constexpr std::uint64_t kTen[] = {1ull,
                                  10ull,
                                  100ull,
                                  1000ull,
                                  10000ull,
                                  100000ull,
                                  1000000ull,
                                  10000000ull,
                                  100000000ull,
                                  1000000000ull,
                                  10000000000ull,
                                  100000000000ull,
                                  1000000000000ull,
                                  10000000000000ull,
                                  100000000000000ull,
                                  1000000000000000ull};

// The `digits` significant digits of |v| (normal, finite, nonzero), rounded to nearest,
// as an integer r in [10^(digits-1), 10^digits) and the decimal exponent of its first
// digit; false when the product cannot tell the rounding for sure.
bool round_digits(double v, int digits, std::uint64_t& r, int& exponent) {
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(v);
  const int biased = static_cast<int>((bits >> 52) & 0x7ff);
  if (biased == 0 || biased == 0x7ff) return false;  // subnormal, zero, inf, nan
  // |v| = m * 2^e2, m in [2^63, 2^64)
  const std::uint64_t m = ((bits & ((1ull << 52) - 1)) | (1ull << 52)) << 11;
  const int e2 = biased - 1075 - 11;
  // floor(log10(2^(e2 + 63))): the exponent of |v|'s first digit, or one less
  int k = ((e2 + 63) * 315653) >> 20;
  const std::uint64_t lo = kTen[digits - 1], hi = kTen[digits];
  // |y - |v| * 10^p| < y * 2^-63 + 2^-64, below 2 * 10^digits * 2^-64: within that of a
  // half, the product cannot tell which way the rounding goes
  const std::uint64_t margin = 8 * hi;
  for (int attempt = 0; attempt < 2; ++attempt, ++k) {
    const int p = digits - 1 - k;
    if (p < kMinPow || p > kMaxPow) return false;
    const Pow10& t = kPow10[p - kMinPow];
    const U128 product = static_cast<U128>(m) * t.c;
    const int shift = -(e2 + t.b);  // y = product / 2^shift
    if (shift <= 64 || shift >= 128) return false;
    const std::uint64_t whole = static_cast<std::uint64_t>(product >> shift);
    const std::uint64_t fraction = static_cast<std::uint64_t>(product << (128 - shift) >> 64);
    const std::uint64_t half = 1ull << 63;
    if (fraction > half - margin && fraction < half + margin) return false;
    r = whole + (fraction >= half ? 1 : 0);
    if (r >= hi) continue;  // the first digit is one further up
    if (r < lo) return false;
    exponent = k;
    return true;
  }
  return false;
}

constexpr char kPairs[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

// the 8 digits of r < 10^8, leading zeros included
void put8(std::uint32_t r, char* out) {
  const std::uint32_t hi = r / 10000, lo = r % 10000;
  std::memcpy(out, kPairs + 2 * (hi / 100), 2);
  std::memcpy(out + 2, kPairs + 2 * (hi % 100), 2);
  std::memcpy(out + 4, kPairs + 2 * (lo / 100), 2);
  std::memcpy(out + 6, kPairs + 2 * (lo % 100), 2);
}

}  // namespace

char* format_general(double v, int digits, char* out) {
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(v);
  if ((bits << 1) == 0) {  // +0, -0
    if (bits) *out++ = '-';
    *out++ = '0';
    return out;
  }
  std::uint64_t r = 0;
  int x = 0;
  if (digits < 1 || digits > kMaxFastDigits || !round_digits(v, digits, r, x))
    return std::to_chars(out, out + kNumberChars, v, std::chars_format::general, digits).ptr;
  *out = '-';
  out += bits >> 63;
  // the digits (r < 10^15) as 16, left-aligned: d[0] is the first significant one; then
  // zeros, so that the copies below may take 16 characters whatever the count
  char buf[40];
  if (digits <= 8) {
    put8(static_cast<std::uint32_t>(r), buf + 8);
  } else if (digits == 9) {
    buf[7] = static_cast<char>('0' + r / 100000000);
    put8(static_cast<std::uint32_t>(r % 100000000), buf + 8);
  } else {
    put8(static_cast<std::uint32_t>(r / 100000000), buf);
    put8(static_cast<std::uint32_t>(r % 100000000), buf + 8);
  }
  std::memset(buf + 16, '0', 24);
  const char* d = buf + 16 - digits;
  int n = digits;  // significant digits once the trailing zeros are gone
  while (n > 1 && d[n - 1] == '0') --n;
  // printf's %g: fixed notation when -4 <= X < P, else scientific; no trailing zeros.
  // Each copy takes 16 characters and the pointer moves by the count that matters.
  if (x >= 0 && x < digits) {
    std::memcpy(out, d, 16);
    out += x + 1;
    if (n > x + 1) {
      *out = '.';
      std::memcpy(out + 1, d + x + 1, 16);
      out += n - x;
    }
    return out;
  }
  if (x < 0 && x >= -4) {
    std::memcpy(out, "0.0000", 6);
    out += 1 - x;
    std::memcpy(out, d, 16);
    return out + n;
  }
  out[0] = d[0];
  out[1] = '.';
  std::memcpy(out + 2, d + 1, 16);
  out += n > 1 ? n + 1 : 1;
  *out++ = 'e';
  *out++ = x < 0 ? '-' : '+';
  const int e = x < 0 ? -x : x;
  if (e >= 100) *out++ = static_cast<char>('0' + e / 100);
  std::memcpy(out, kPairs + 2 * (e % 100), 2);
  return out + 2;
}

}  // namespace dexphase::record::detail
