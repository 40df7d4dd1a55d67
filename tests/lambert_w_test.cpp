// The complex Lambert W against its defining equation, known values, the
// branch ranges of Corless et al., and near the branch point -1/e.
#include "ccfm/numerics/lambert_w.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using ccfm::lambert_w;
using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;

namespace {
// |w e^w - z| / |z|: the defining equation, relative. 1e-13 allows the few ulps
// of rounding in e^w for |w| up to ~130 (branch k = 20).
double residual(cd w, cd z) { return std::abs(w * std::exp(w) - z) / std::abs(z); }
}  // namespace

TEST(LambertW, KnownValues) {
  EXPECT_NEAR(lambert_w(1.0).real(), 0.56714329040978387, 1e-15);  // omega constant
  EXPECT_NEAR(lambert_w(std::numbers::e).real(), 1.0, 1e-15);
  EXPECT_NEAR(lambert_w(-1.0 / std::numbers::e).real(), -1.0, 1e-15);
  EXPECT_NEAR(lambert_w(-1.0 / std::numbers::e, -1).real(), -1.0, 1e-15);
  // W_0(-pi/2) = i pi/2 since (i pi/2) e^{i pi/2} = -pi/2: the Hopf point of the loop.
  const cd w = lambert_w(-kPi / 2);
  EXPECT_NEAR(w.real(), 0.0, 1e-15);
  EXPECT_NEAR(w.imag(), kPi / 2, 1e-15);
  // W_{-1}(-0.1) = -3.577152063957297 (real branch below -1).
  EXPECT_NEAR(lambert_w(-0.1, -1).real(), -3.5771520639572972, 1e-14);
  EXPECT_EQ(lambert_w(-0.1, -1).imag(), 0.0);
  EXPECT_EQ(lambert_w(0.0), cd(0.0, 0.0));
}

TEST(LambertW, DefiningEquationAcrossBranchesAndPlane) {
  for (int k = -20; k <= 20; ++k)
    for (double re : {-50.0, -3.0, -1.0, -0.5, -0.36, -0.1, 1e-6, 0.3, 2.0, 40.0})
      for (double im : {-10.0, -0.5, 0.0, 1e-8, 0.7, 25.0}) {
        const cd z(re, im);
        const cd w = lambert_w(z, k);
        EXPECT_LT(residual(w, z), 1e-13) << "k=" << k << " z=" << z << " w=" << w;
      }
}

TEST(LambertW, BranchesHaveTheirImaginaryRanges) {
  // Corless et al.: branch k (k != 0) has Im W in ((2k-2)pi, (2k+1)pi) for k >= 1 and
  // ((2k-1)pi, (2k+2)pi) for k <= -1; on the real negative axis they lie in
  // (2k pi, (2k+1) pi) for k >= 0 and ((2k+1) pi, (2k+2) pi) for k < 0.
  for (double x : {-0.2, -0.37, -1.0, -5.0, -100.0}) {
    for (int k = 0; k <= 12; ++k) {
      const double im = lambert_w(x, k).imag();
      EXPECT_GE(im, 2 * k * kPi) << x << " k=" << k;
      EXPECT_LE(im, (2 * k + 1) * kPi) << x << " k=" << k;
      // For real arguments W_{-1-k} is the conjugate of W_k.
      const cd a = lambert_w(x, k), b = lambert_w(x, -1 - k);
      if (!(x > -1 / std::numbers::e && k == 0)) {
        EXPECT_NEAR(a.real(), b.real(), 1e-12 * (1 + std::abs(a)));
        EXPECT_NEAR(a.imag(), -b.imag(), 1e-12 * (1 + std::abs(a)));
      }
    }
  }
}

TEST(LambertW, NearTheBranchPoint) {
  // Just right of -1/e both real branches exist and straddle -1 by ~ sqrt(2 e d).
  for (double d : {1e-14, 1e-10, 1e-6, 1e-3}) {
    const double z = -1.0 / std::numbers::e + d;
    const cd w0 = lambert_w(z, 0), wm1 = lambert_w(z, -1);
    EXPECT_EQ(w0.imag(), 0.0);
    EXPECT_EQ(wm1.imag(), 0.0);
    EXPECT_GT(w0.real(), -1.0);
    EXPECT_LT(wm1.real(), -1.0);
    const double p = std::sqrt(2.0 * std::numbers::e * d);
    EXPECT_NEAR(w0.real() + 1.0, p, 0.5 * p * p + 1e-7);
    EXPECT_NEAR(wm1.real() + 1.0, -p, 0.5 * p * p + 1e-7);
    EXPECT_LT(residual(w0, z), 1e-9);  // cancellation in w e^w near the double root
    // Just left of it: a conjugate pair with imaginary part ~ sqrt(2 e d).
    const cd wl = lambert_w(-1.0 / std::numbers::e - d, 0);
    EXPECT_NEAR(wl.imag(), p, 0.5 * p * p + 1e-7);
    EXPECT_GT(wl.imag(), 0.0);
  }
}
