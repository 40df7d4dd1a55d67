#include "ccfm/core/dual.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>

using namespace ccfm;

namespace {
using Coeffs = std::array<double, 8>;

// The product of two truncated Taylor numbers by its definition: every pair of
// disjoint direction sets, summed in the order of the subsets of each target
// set (as Dual3's general product sums them).
Coeffs product(const Coeffs& a, const Coeffs& b) {
  Coeffs r{};
  for (int s = 0; s < 8; ++s)
    for (int t = s;; t = (t - 1) & s) {
      r[static_cast<std::size_t>(s)] += a[static_cast<std::size_t>(t)] * b[static_cast<std::size_t>(s ^ t)];
      if (t == 0) break;
    }
  return r;
}

Dual3 of(const Coeffs& c) {
  Dual3 d;
  d.c = c;
  return d;
}

Coeffs random_coeffs(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  Coeffs c{};
  for (double& x : c) x = u(rng);
  return c;
}
}  // namespace

// A constant factor takes the short route; its numbers are the general
// product's bit for bit (only zero terms are left out of the sums).
TEST(Dual3, AConstantFactorGivesTheGeneralProductsBits) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const Coeffs a = random_coeffs(rng);
    const double k = std::uniform_real_distribution<double>(-3.0, 3.0)(rng);
    const Coeffs constant{k, 0, 0, 0, 0, 0, 0, 0};
    EXPECT_EQ((of(a) * Dual3(k)).c, product(a, constant));
    EXPECT_EQ((Dual3(k) * of(a)).c, product(constant, a));
    const Coeffs b = random_coeffs(rng);
    EXPECT_EQ((of(a) * of(b)).c, product(a, b));
  }
}

// g applied to x = v + n (n without a value): g(v) + g'(v) n + g''(v) n^2 / 2 +
// g'''(v) n^3 / 6 with n^2 and n^3 as products, to the bits; and on first-order
// inputs, the chain rule's closed forms.
TEST(Dual3, ApplyIsTheTaylorSeriesOfItsArgument) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    Coeffs x = random_coeffs(rng);
    const double g0 = x[1] * 3, g1 = x[2] - 1, g2 = x[3] * x[4], g3 = -x[5];
    Coeffs n = x;
    n[0] = 0.0;
    const Coeffs n2 = product(n, n), n3 = product(n2, n);
    const Coeffs r = Dual3::apply(of(x), g0, g1, g2, g3).c;
    EXPECT_EQ(r[0], g0);
    for (std::size_t k = 1; k < 8; ++k) EXPECT_EQ(r[k], (g1 * n[k] + g2 / 2.0 * n2[k]) + g3 / 6.0 * n3[k]) << k;
  }
  // tanh(v + a e1 + b e2 + c e3): tanh' = 1 - t^2, tanh'' = -2 t tanh', tanh''' = -2 tanh' (1 - 3 t^2).
  // The coefficients are O(1), each a few roundings from its closed form: 1e-14 is some 20 ulp.
  const double v = 0.37, a = 1.5, b = -0.25, c = 2.0;
  const Dual3 y = tanh(Dual3::variable(v, a, b, c));
  const double t = std::tanh(v), d1 = 1 - t * t, d2 = -2 * t * d1, d3 = -2 * d1 * (1 - 3 * t * t);
  EXPECT_NEAR(y[1], d1 * a, 1e-14);
  EXPECT_NEAR(y[3], d2 * a * b, 1e-14);
  EXPECT_NEAR(y[6], d2 * b * c, 1e-14);
  EXPECT_NEAR(y[7], d3 * a * b * c, 1e-14);
  // Division by a constant is a product with its reciprocal.
  const Dual3 q = Dual3::variable(v, a, b, c) / Dual3(4.0);
  for (int k = 0; k < 8; ++k) EXPECT_EQ(q[k], Dual3::variable(v, a, b, c)[k] * 0.25) << k;
}
