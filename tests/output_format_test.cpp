// trajectory.csv's numbers against printf's %.12g / %.10g (the format's
// definition), over values of every magnitude and sign, exact ties included.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "ccfm/output.hpp"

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
