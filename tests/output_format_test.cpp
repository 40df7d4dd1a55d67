// trajectory.csv's numbers against printf's %.12g / %.10g (the format's
// definition), over values of every magnitude and sign, exact ties included.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "ccfm/sim/output.hpp"
#include "core/charconv.hpp"

using namespace ccfm;

namespace {
std::string printf_g(double v, int precision) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", precision, v);
  return buf;
}
}  // namespace

TEST(TrajectoryCsv, NumbersArePrintfsG) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> mant(-1.0, 1.0);
  std::uniform_int_distribution<int> expo(-30, 30);
  const std::size_t n1 = 400;
  std::vector<double> x(n1), u(n1), a(n1);
  for (std::size_t i = 0; i < n1; ++i) {
    x[i] = mant(rng) * std::pow(10.0, expo(rng));
    u[i] = mant(rng) * std::pow(10.0, expo(rng));
    a[i] = mant(rng) * std::pow(10.0, expo(rng));
  }
  // Values that round at the last printed digit, zeros and integers.
  x[1] = 0.5, u[1] = 1e15, a[1] = 0.0, x[2] = 123456789012.5, u[2] = -2.5e-7, a[2] = 99999.999995;
  const auto dir = std::filesystem::temp_directory_path() / "ccfm_csv_format_test";
  std::filesystem::create_directories(dir);
  {
    TrajectoryCsvWriter csv(dir / "trajectory.csv", 1.0);
    csv.start({0.0, 0.0, x.data(), u.data(), a.data(), x.data(), u.data(), a.data(), n1, nullptr});
    csv.commit();
  }
  std::ifstream in(dir / "trajectory.csv");
  std::string line;
  std::getline(in, line);  // header
  for (std::size_t i = 0; i < n1; ++i) {
    ASSERT_TRUE(std::getline(in, line));
    std::string expect = printf_g(0.0, 10) + "," + std::to_string(i) + "," + printf_g(x[i], 12) + "," +
                         printf_g(u[i], 12) + "," + printf_g(a[i], 10) + ",";
    expect += i == 0 ? "," : printf_g(x[i - 1] - x[i], 12) + "," + printf_g(u[i - 1] - u[i], 10);
    EXPECT_EQ(line, expect) << i;
  }
  std::filesystem::remove_all(dir);
}

// The fast path of the number formatting (src/core/charconv.hpp) against printf
// itself, digit for digit, where a wrong rounding would show: random doubles of
// every magnitude at every precision, the neighbours of powers of ten (the
// exponent guess), of ties x.5 in the last place (the rounding) and of
// 9.99..95 (the carry into a new exponent), integers, zeros and subnormals.
TEST(NumberText, FastGeneralIsPrintfsGOrDeclines) {
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<std::uint64_t> bits;
  std::vector<double> v, usual;
  for (int i = 0; i < 40000; ++i) {
    // Random bit patterns cover every exponent; scaled uniforms the magnitudes of a trajectory.
    double r;
    std::uint64_t b = bits(rng);
    std::memcpy(&r, &b, sizeof r);
    v.push_back(r);
    usual.push_back(std::ldexp(static_cast<double>(b >> 11), -53) * std::pow(10.0, static_cast<int>(b % 16) - 8));
  }
  for (int p = 1; p <= 15; ++p)
    for (int e = -25; e <= 25; ++e) {
      const double ten = std::pow(10.0, e);
      for (double c : {1.0, 5.0, 9.5, 2.5, 1.5, 9.99999999999999, 123456789012345.0 / 1e14})
        for (double d = c * ten, k = 0; k < 3; ++k, d = std::nextafter(d, 0.0)) v.push_back(d), v.push_back(-d);
      const double tie = (std::pow(10.0, p - 1) + 0.5) * std::pow(10.0, e - p + 1);
      v.push_back(tie), v.push_back(std::nextafter(tie, 0.0)), v.push_back(std::nextafter(tie, 1e300));
    }
  for (double d : {0.0, -0.0, 1.0, 0.5, 2.5, 1e22, 1e23, 5e-324, 2.2250738585072014e-308, 1e300, 123456789012.5})
    v.push_back(d), v.push_back(-d);
  // Whole numbers (their own path): small ones, and each side of 10^p where %g turns to an exponent.
  for (int k = 0; k <= 2000; ++k) v.push_back(k), v.push_back(-19960.0 - 10 * k);
  for (int e = 0; e <= 17; ++e)
    for (double d = std::pow(10.0, e), j = -2; j <= 2; ++j) v.push_back(d + j), v.push_back(-(d + j));
  for (double d : {9007199254740991.0, 9007199254740992.0, 9223372036854775808.0, 18446744073709551616.0})
    v.push_back(d), v.push_back(-d);
  const auto check = [](const std::vector<double>& values, int p) {
    std::size_t fast = 0;
    for (double d : values) {
      if (!std::isfinite(d)) continue;
      char buf[64];
      if (char* end = detail::fast_general_chars(buf, buf + sizeof buf, d, p)) {
        ++fast;
        EXPECT_EQ(std::string(buf, end), printf_g(d, p)) << "precision " << p << ", value " << std::hexfloat << d;
      }
      char* end = detail::general_chars(buf, buf + sizeof buf, d, p);
      EXPECT_EQ(std::string(buf, end), printf_g(d, p)) << "precision " << p << ", value " << std::hexfloat << d;
    }
    return fast;
  };
  for (int p = 1; p <= 15; ++p) {
    check(v, p);
    // The fast path must be the usual one at the CSV's precisions, or the CSV is as slow as before.
    const std::size_t fast = check(usual, p);
    if (p <= 12) {
      EXPECT_GT(static_cast<double>(fast), 0.99 * static_cast<double>(usual.size())) << p;
    }
  }
}
