#pragma once
// Elementary functions written as straight-line arithmetic, so that a loop
// calling them vectorises (glibc's tanh is a call, about 15 ns, that no loop
// can vectorise: it made the optimal velocity laws 5-10 times slower to
// simulate than GHR). Used by the simulator's law kernels on doubles only;
// the analyses keep std::tanh on dual numbers.
#include <cmath>
#include <cstdint>
#include <cstring>

namespace ccfm {

namespace detail {
// std::bit_cast, which the explorer's WebAssembly toolchain lacks; compilers see through the copy.
template <class To, class From>
To bits_as(const From& from) {
  static_assert(sizeof(To) == sizeof(From));
  To to;
  std::memcpy(&to, &from, sizeof to);
  return to;
}
}  // namespace detail

/// e^y for y in [-40, 0] (no range check: the caller clamps), within an ulp or two of glibc's:
/// y = k ln 2 + r with |r| <= ln 2 / 2 (Cody and Waite's two-part ln 2), e^r by
/// its Taylor polynomial of degree 13 (remainder below 2e-17), times 2^k built
/// in the exponent bits (k in [-58, 0], so no overflow or subnormal).
inline double exp_nonpositive(double y) {
  // fdlibm's split of ln 2: ln2_hi's low 21 bits are zero, so k ln2_hi is exact for |k| < 2^21.
  constexpr double log2e = 1.4426950408889634, ln2_hi = 6.93147180369123816490e-01, ln2_lo = 1.90821492927058770002e-10;
  constexpr double shifter = 0x1.8p52;  // adding it rounds to an integer, held in the low mantissa bits
  const double kd = y * log2e + shifter;
  const double k = kd - shifter;
  const double r = (y - k * ln2_hi) - k * ln2_lo;
  double p = 1.0 / 6227020800.0;
  p = p * r + 1.0 / 479001600.0;
  p = p * r + 1.0 / 39916800.0;
  p = p * r + 1.0 / 3628800.0;
  p = p * r + 1.0 / 362880.0;
  p = p * r + 1.0 / 40320.0;
  p = p * r + 1.0 / 5040.0;
  p = p * r + 1.0 / 720.0;
  p = p * r + 1.0 / 120.0;
  p = p * r + 1.0 / 24.0;
  p = p * r + 1.0 / 6.0;
  p = p * r + 0.5;
  p = p * r + 1.0;
  p = p * r + 1.0;
  // 2^k: k's two's complement sits in kd's low bits; shifted into the exponent field and added to 1.0's.
  const std::uint64_t scale = (detail::bits_as<std::uint64_t>(kd) << 52) + detail::bits_as<std::uint64_t>(1.0);
  return p * detail::bits_as<double>(scale);
}

/// tanh(x) to within 4e-16 absolute (relative accuracy is lost near 0, where
/// 1 - e^{-2|x|} cancels: right for sums such as Bando's V(s), not as a general
/// tanh). Odd exactly, +-1 beyond |x| = 20 (where tanh rounds to 1), NaN for NaN.
/// Loops calling it vectorise when comparisons may be assumed not to trap
/// (-fno-trapping-math, which the simulator is built with); otherwise it runs scalar.
inline double tanh_vectorisable(double x) {
  const double ax = std::abs(x);
  const double c = 20.0 < ax ? 20.0 : ax;  // NaN compares false, so NaN goes on
  const double t = exp_nonpositive(-2.0 * c);
  return std::copysign((1.0 - t) / (1.0 + t), x);
}

}  // namespace ccfm
