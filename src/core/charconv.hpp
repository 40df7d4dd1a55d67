#pragma once
// Private to the library: floating-point std::to_chars / std::from_chars, or,
// where the standard library lacks them (emscripten 3.1.6's libc++, for the
// explorer's WebAssembly build), the same results through printf and strtod:
// the shortest round-trip text, printf's %.<p>g, and a whole-text parse that
// reports out-of-range values as from_chars does.
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <system_error>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

namespace ccfm::detail {

// printf's %.<p>g for 1 <= p <= 15, or nullptr where it cannot be sure (then
// the caller formats the slow way). trajectory.csv writes five numbers a row,
// and the standard library's correctly rounded conversion with a precision
// cost more than the simulation (about 95 ns a number). Here the p digits come
// from one correctly rounded product s = |x| 10^(p-1-E) (10^k is exact for
// k <= 22). Rounding is monotonic and every half-integer below 2^52 is a
// double, so s is on the same side of each half-integer as the exact product,
// or on it: rounding s to an integer gives printf's digits unless s is a
// half-integer, and those (exact ties, or products rounded onto one) decline.
inline char* fast_general_chars(char* first, char* last, double x, int precision) {
  static constexpr double kPow10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                        1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  const int p = precision;
  if (p < 1 || p > 15 || last - first < 34 || !std::isfinite(x)) return nullptr;
  char* out = first;
  *out = '-';  // kept only for a negative x: no branch on the sign
  out += std::signbit(x) ? 1 : 0;
  if (x == 0) {
    *out++ = '0';
    return out;
  }
  const double a = std::abs(x);
  // Whole numbers below 10^p (a trajectory's undisturbed vehicles: speeds,
  // zero accelerations, headways) are their own digits.
  if (a < kPow10[p] && a == static_cast<double>(static_cast<std::uint64_t>(a)))
    return std::to_chars(out, last, static_cast<std::uint64_t>(a)).ptr;
  // E = floor(log10 a), from the binary exponent (exact or one too small), then checked on s.
  std::uint64_t bits;
  std::memcpy(&bits, &a, sizeof bits);
  const int b2 = static_cast<int>(bits >> 52) - 1023;                // subnormals: too small, declined below
  int e = b2 >= 0 ? b2 * 1233 >> 12 : -((-b2 * 1233 + 4095) >> 12);  // 1233 / 4096 ~ log10(2), floor
  // One more where a >= 10^(e+1), exactly (those powers are doubles), before the
  // product: the check below then passes at once instead of at a mispredicted retry.
  if (e >= -1 && e < 22) e += a >= kPow10[e + 1] ? 1 : 0;
  const double lo = kPow10[p - 1], hi = kPow10[p];
  double s = 0;
  for (int tries = 0;; ++tries) {
    const int k = p - 1 - e;
    if (k > 22 || k < -22 || tries > 2) return nullptr;
    s = k >= 0 ? a * kPow10[k] : a / kPow10[-k];
    if (s >= hi)
      ++e;
    else if (s < lo)
      --e;
    else
      break;
  }
  auto n = static_cast<std::uint64_t>(s);          // floor: s in [1, 1e15)
  const double frac = s - static_cast<double>(n);  // exact
  if (frac == 0.5) return nullptr;
  n += frac > 0.5 ? 1 : 0;
  if (n == static_cast<std::uint64_t>(hi)) n /= 10, ++e;  // 9.99..95 rounds up to 10.0..0
  // Sixteen digits in four independent groups of two pairs (a digit at a time
  // was one long chain of divisions), of which the last p are n's.
  static constexpr char kPairs[] =
      "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
      "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
      "8081828384858687888990919293949596979899";
  char all[32];  // the digits, and room for the fixed-size copies below to read past them
  std::memset(all + 16, '0', 16);
  const auto hi8 = static_cast<std::uint32_t>(n / 100000000), lo8 = static_cast<std::uint32_t>(n % 100000000);
  const std::uint32_t quads[4] = {hi8 / 10000, hi8 % 10000, lo8 / 10000, lo8 % 10000};
  for (int q = 0; q < 4; ++q) {
    std::memcpy(all + 4 * q, kPairs + 2 * (quads[q] / 100), 2);
    std::memcpy(all + 4 * q + 2, kPairs + 2 * (quads[q] % 100), 2);
  }
  const char* digits = all + 16 - p;
  // Significant digits once trailing zeros go (%g without '#'): up to the last
  // nonzero digit (n > 0 has one), found without a loop over the zeros.
#ifdef __SSE2__
  const auto nonzero = static_cast<unsigned>(_mm_movemask_epi8(_mm_cmpeq_epi8(
                           _mm_loadu_si128(reinterpret_cast<const __m128i*>(all)), _mm_set1_epi8('0')))) ^
                       0xFFFFu;
  const int used = (31 - __builtin_clz(nonzero)) - (16 - p) + 1;
#else
  int used = p;
  while (used > 1 && digits[used - 1] == '0') --used;
#endif
  if (e < -4 || e >= p) {  // d.ddde+XX
    *out++ = digits[0];
    if (used > 1) {
      *out++ = '.';
      for (int i = 1; i < used; ++i) *out++ = digits[i];
    }
    *out++ = 'e';
    *out++ = e < 0 ? '-' : '+';
    const int m = std::abs(e);
    if (m >= 100) *out++ = static_cast<char>('0' + m / 100);
    *out++ = static_cast<char>('0' + m / 10 % 10);
    *out++ = static_cast<char>('0' + m % 10);
  } else if (e >= 0) {  // ddd.ddd: the first e + 1 digits before the point
    // Fixed-size copies instead of loops whose lengths vary from number to
    // number (their mispredicted exits were half the cost); what they write
    // past the end is left unused.
    std::memcpy(out, digits, 16);
    out[e + 1] = '.';
    std::memcpy(out + e + 2, digits + e + 1, 16);
    out += used > e + 1 ? used + 1 : e + 1;
  } else {  // 0.000ddd: -e - 1 zeros after the point (e >= -4)
    std::memcpy(out, "0.000", 5);
    std::memcpy(out + 1 - e, digits, 16);
    out += 1 - e + used;
  }
  return out;
}

#if defined(__EMSCRIPTEN__)
inline char* shortest_chars(char* first, char* last, double x) {
  char buf[40];
  int n = 0;
  for (int p = 1; p <= 17; ++p) {
    n = std::snprintf(buf, sizeof buf, "%.*g", p, x);
    if (std::strtod(buf, nullptr) == x) break;
  }
  const std::size_t len = std::min<std::size_t>(static_cast<std::size_t>(n), static_cast<std::size_t>(last - first));
  std::memcpy(first, buf, len);
  return first + len;
}
inline char* general_chars(char* first, char* last, double x, int precision) {
  char buf[40];
  const int n = std::snprintf(buf, sizeof buf, "%.*g", precision, x);
  const std::size_t len = std::min<std::size_t>(static_cast<std::size_t>(n), static_cast<std::size_t>(last - first));
  std::memcpy(first, buf, len);
  return first + len;
}
inline std::from_chars_result parse_double(const char* b, const char* e, double& out) {
  const std::string text(b, e);
  if (text.empty() || text[0] == ' ' || text[0] == '+' || text[0] == '\t') return {b, std::errc::invalid_argument};
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  const auto used = static_cast<std::ptrdiff_t>(end - text.c_str());
  if (used == 0) return {b, std::errc::invalid_argument};
  if (errno == ERANGE) return {b + used, std::errc::result_out_of_range};
  out = v;
  return {b + used, std::errc()};
}
#else
inline char* shortest_chars(char* first, char* last, double x) { return std::to_chars(first, last, x).ptr; }
inline char* general_chars(char* first, char* last, double x, int precision) {
  if (char* end = fast_general_chars(first, last, x, precision)) return end;
  return std::to_chars(first, last, x, std::chars_format::general, precision).ptr;
}
inline std::from_chars_result parse_double(const char* b, const char* e, double& out) {
  return std::from_chars(b, e, out);
}
#endif

}  // namespace ccfm::detail
