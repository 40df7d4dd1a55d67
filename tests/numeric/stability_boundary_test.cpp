// The Hopf boundary of the closed forms against the argument principle: the
// kappa at which a root first enters the right half-plane, found by bisection
// on a root count (40000 points per edge: slow, so numeric by its folder).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "ccfm/linear/linear.hpp"

using namespace ccfm;
using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;

namespace {
// Number of roots of lambda + g e^{-lambda tau} in the open right half-plane by the
// argument principle: on Re >= 0, |g e^{-lambda tau}| <= g, so every root has
// |lambda| <= g and the rectangle [0, 2g] x [-2g, 2g] holds them all.
int rhp_root_count(double g, double tau) {
  const double R = 2.0 * g;
  const int n = 40000;
  auto f = [&](cd z) { return z + g * std::exp(-z * tau); };
  const cd corners[] = {{0, -R}, {R, -R}, {R, R}, {0, R}, {0, -R}};
  double total = 0.0;
  cd prev = f(corners[0]);
  for (int side = 0; side < 4; ++side)
    for (int j = 1; j <= n; ++j) {
      const cd z = corners[side] + (corners[side + 1] - corners[side]) * (double(j) / n);
      const cd cur = f(z);
      total += std::arg(cur / prev);
      prev = cur;
    }
  return static_cast<int>(std::lround(total / (2 * kPi)));
}
}  // namespace

TEST(Stability, BoundaryMatchesArgumentPrincipleCrossing) {
  for (double beta : {0.5, 3.5, 12.0})
    for (double tau : {0.1, 0.45, 1.3}) {
      EXPECT_EQ(rhp_root_count(beta * 0.5 * kPi / (2 * beta * tau), tau), 0);
      // Bisect on kappa for the first root entering the right half-plane.
      double lo = 1e-3, hi = 1e3;
      for (int it = 0; it < 60; ++it) {
        const double mid = std::sqrt(lo * hi);
        (rhp_root_count(mid * beta, tau) == 0 ? lo : hi) = mid;
      }
      const Platoon p(2, 1, 1, {Vehicle(beta / 5.0, tau, 20.0)});  // beta* = alpha * 100/20
      const VehicleLinear v = analyze_linear(p, 10.0).vehicles[0];
      EXPECT_NEAR(*v.kappa_cr, lo, 1e-6 * lo) << beta << " " << tau;
      EXPECT_EQ(rhp_root_count(1.01 * lo * beta, tau), 2);  // a conjugate pair crosses
      EXPECT_NEAR(*v.tau_cr_s, kPi / (2 * beta), 1e-12);
      EXPECT_NEAR(*v.omega0_rad_s, kPi / (2 * tau), 1e-12);
      // At kappa_cr the rightmost root is i omega0.
      const cd root = rightmost_root({*v.kappa_cr * beta, tau});
      EXPECT_NEAR(root.real(), 0.0, 1e-12 * *v.omega0_rad_s);
      EXPECT_NEAR(root.imag(), *v.omega0_rad_s, 1e-12 * *v.omega0_rad_s);
    }
}
