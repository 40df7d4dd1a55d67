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

/// e^y = num / den for y in [-40, 0] (no range check: the caller clamps):
/// y = k ln 2 + r with |r| <= ln 2 / 2 (Cody and Waite's two-part ln 2), e^r by
/// its [6/6] Pade approximant E(r^2) + r O(r^2) over E(r^2) - r O(r^2), whose
/// error there is below 2e-19 relative (Pade's remainder, (6!)^2 / (12! 13!) r^13),
/// and 2^k built in the exponent bits (k in [-58, 0], so no overflow or subnormal).
/// Returned as a quotient so that tanh folds it into its own division: one
/// division in all, and half the arithmetic of e^r's Taylor polynomial of degree
/// 13 (which this replaced: tanh at 0.56 ns a value instead of 1.06 in AVX-512).
struct ExpQuotient {
  double num, den;  // e^y = num / den, num = 2^k (E + r O), den = E - r O
};
inline ExpQuotient exp_quotient(double y) {
  // fdlibm's split of ln 2: ln2_hi's low 21 bits are zero, so k ln2_hi is exact for |k| < 2^21.
  constexpr double log2e = 1.4426950408889634, ln2_hi = 6.93147180369123816490e-01, ln2_lo = 1.90821492927058770002e-10;
  constexpr double shifter = 0x1.8p52;  // adding it rounds to an integer, held in the low mantissa bits
  const double kd = y * log2e + shifter;
  const double k = kd - shifter;
  const double r = (y - k * ln2_hi) - k * ln2_lo;
  const double r2 = r * r;
  // The [6/6] Pade approximant's coefficients of e^r: (12 - j)! 6! / (12! j! (6 - j)!).
  const double even = ((r2 * (1.0 / 665280.0) + 1.0 / 792.0) * r2 + 5.0 / 44.0) * r2 + 1.0;
  const double odd = r * ((r2 * (1.0 / 15840.0) + 1.0 / 66.0) * r2 + 0.5);
  // 2^k: k's two's complement sits in kd's low bits; shifted into the exponent field and added to 1.0's.
  const std::uint64_t scale = (bits_as<std::uint64_t>(kd) << 52) + bits_as<std::uint64_t>(1.0);
  return {bits_as<double>(scale) * (even + odd), even - odd};
}
}  // namespace detail

/// tanh(x) to within 4e-16 absolute (relative accuracy is lost near 0, where
/// 1 - e^{-2|x|} cancels: right for sums such as Bando's V(s), not as a general
/// tanh). Odd exactly, +-1 beyond |x| = 20 (where tanh rounds to 1), NaN for NaN.
/// With t = e^{-2|x|} = n / d, tanh |x| = (1 - t) / (1 + t) = 1 - 2n / (d + n):
/// the quotient is small where tanh is near 1, so its rounding costs little there.
/// Loops calling it vectorise when comparisons may be assumed not to trap
/// (-fno-trapping-math, which the simulator is built with); otherwise it runs scalar.
inline double tanh_vectorisable(double x) {
  const double ax = std::abs(x);
  const double c = 20.0 < ax ? 20.0 : ax;  // NaN compares false, so NaN goes on
  const auto t = detail::exp_quotient(-2.0 * c);
  return std::copysign(1.0 - (t.num + t.num) / (t.den + t.num), x);
}

}  // namespace ccfm
