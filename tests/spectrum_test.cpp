// The numerical spectrum engine against independent routes to the same roots:
// Lambert W where it applies (no lag), the argument principle on det Delta in
// boxes, and the exact roots of an ODE (no delay).
#include "ccfm/numerics/spectrum.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "ccfm/numerics/lambert_w.hpp"

using namespace ccfm;
using cd = std::complex<double>;

namespace {
// The follower's loop with actuator lag T: v' = -a, T a' = g v(t - tau) - a,
// whose characteristic function is (T l^2 + l + g e^{-l tau}) / T. T = 0: v' = -g v(t - tau).
LinearDde loop(double g, double tau, double T) {
  LinearDde s;
  if (T == 0) {
    s.A0 = Eigen::MatrixXd::Zero(1, 1);
    s.delays = {tau};
    s.A = {Eigen::MatrixXd::Constant(1, 1, -g)};
    return s;
  }
  s.A0 = (Eigen::MatrixXd(2, 2) << 0, -1, 0, -1 / T).finished();
  Eigen::MatrixXd A1 = Eigen::MatrixXd::Zero(2, 2);
  A1(1, 0) = g / T;
  s.delays = {tau};
  s.A = {A1};
  return s;
}

bool contains(const std::vector<CharacteristicRoot>& rs, cd z, double tol) {
  for (const auto& r : rs)
    if (std::abs(r.lambda - z) <= tol * (1 + std::abs(z))) return true;
  return false;
}
}  // namespace

// Every root the engine finds is a Lambert W root to 1e-10, and every Lambert W
// root in the box Re >= -2.5 / tau is found, for g tau across all regimes. At
// g tau = 1/e the rightmost root is double, and a double root is determined by
// det Delta only to about sqrt(machine epsilon) ~ 1.5e-8: 1e-7 there.
TEST(Spectrum, NoLagRootsAreTheLambertWRoots) {
  for (double tau : {0.3, 1.0, 2.7})
    for (double gt : {0.1, 1 / std::numbers::e, 0.5, 1.0, std::numbers::pi / 2, 2.5}) {
      const double g = gt / tau, re_min = -2.5 / tau;
      SpectrumOptions opt;
      opt.min_real = re_min;
      const auto roots = characteristic_roots(loop(g, tau, 0), opt);
      ASSERT_FALSE(roots.empty());
      std::vector<cd> exact;
      for (int k = -6; k <= 6; ++k) {
        const cd z = lambert_w(cd(-gt, 0), k) / tau;
        if (z.real() >= re_min) exact.push_back(z);
      }
      const bool double_root = gt == 1 / std::numbers::e;
      for (const auto& r : roots) {
        bool found = false;
        const double tol = double_root && r.lambda.real() > -1.5 / tau ? 1e-7 : 1e-10;
        for (const cd z : exact) found = found || std::abs(r.lambda - z) <= tol * (1 + std::abs(z));
        EXPECT_TRUE(found) << "tau " << tau << " g tau " << gt << ": spurious root " << r.lambda;
        EXPECT_LT(r.residual, 1e-13) << r.lambda;
      }
      for (const cd z : exact)
        EXPECT_TRUE(contains(roots, z, 1e-7)) << "tau " << tau << " g tau " << gt << ": missed " << z;
      EXPECT_NEAR(roots.front().lambda.real(), (lambert_w(cd(-gt, 0), 0) / tau).real(), 1e-7 / tau);
    }
}

// The argument principle counts the zeros of det Delta in a box without the
// engine; the counts agree for lagged loops in every regime.
TEST(Spectrum, RootCountsAgreeWithTheArgumentPrinciple) {
  for (double T : {0.05, 0.2, 0.5, 1.5})
    for (double tau : {0.2, 0.8})
      for (double g : {0.3, 1.0, 2.5}) {
        const LinearDde s = loop(g, tau, T);
        const double re_lo = -1.5 / tau - 0.5 / T, re_hi = 2.0, im = 12.0 / tau;
        SpectrumOptions opt;
        opt.min_real = re_lo;
        int in_box = 0;
        for (const auto& r : characteristic_roots(s, opt))
          in_box += r.lambda.real() > re_lo && r.lambda.real() < re_hi && std::abs(r.lambda.imag()) < im;
        EXPECT_EQ(in_box, count_roots_in_box(s, re_lo, re_hi, -im, im)) << "T " << T << " tau " << tau << " g " << g;
      }
}

// Without a delay, the roots are those of T l^2 + l + g = 0.
TEST(Spectrum, NoDelayIsTheQuadratic) {
  const double T = 0.4, g = 2.0;
  LinearDde s = loop(g, 1.0, T);
  s.A0 += s.A[0];
  s.A.clear();
  s.delays.clear();
  const auto roots = characteristic_roots(s);
  ASSERT_EQ(roots.size(), 2u);
  const cd disc = std::sqrt(cd(1 - 4 * T * g, 0));
  EXPECT_TRUE(contains(roots, (-1.0 + disc) / (2 * T), 1e-14));
  EXPECT_TRUE(contains(roots, (-1.0 - disc) / (2 * T), 1e-14));
}

// As T -> 0 the lagged loop's rightmost root tends to Lambert W's (O(T)), and a
// very short lag's extra root sits near -1/T.
TEST(Spectrum, VanishingLagTendsToLambertW) {
  const double g = 1.2, tau = 0.6;
  const cd w0 = lambert_w(cd(-g * tau, 0), 0) / tau;
  double prev = 1e300;
  for (double T : {1e-2, 1e-3, 1e-4}) {
    const cd z = characteristic_roots(loop(g, tau, T)).front().lambda;
    const double d = std::abs(z - w0);
    EXPECT_LT(d, 10 * T * std::abs(w0)) << T;
    EXPECT_LT(d, prev);
    prev = d;
  }
}

TEST(Spectrum, NewtonPolishesAPerturbedGuess) {
  const LinearDde s = loop(1.0, 0.5, 0.3);
  const cd z = characteristic_roots(s).front().lambda;
  const CharacteristicRoot r = polish_root(s, z * cd(1.05, 0.03));
  EXPECT_NEAR(std::abs(r.lambda - z), 0.0, 1e-12);
  EXPECT_LT(r.residual, 1e-14);
  // The characteristic function itself vanishes there.
  EXPECT_LT(std::abs(0.3 * z * z + z + std::exp(-0.5 * z)), 1e-12);
}

// The default node count against a much finer discretisation (64 nodes): the
// same rightmost root on a grid spanning stable, oscillatory and unstable
// loops, short and long lags.
TEST(Spectrum, DefaultNodesFindTheSameRightmostRootAsAFineGrid) {
  SpectrumOptions fine;
  fine.nodes = 64;
  for (double tau : {0.01, 0.3, 3.0})
    for (double T : {1e-6, 0.01, 0.3, 5.0})
      for (double gt : {0.05, 0.37, 1.0, 1.6, 4.0, 20.0}) {
        const LinearDde s = loop(gt / tau, tau, T);
        const cd a = characteristic_roots(s).front().lambda, b = characteristic_roots(s, fine).front().lambda;
        EXPECT_LT(std::abs(a - b), 1e-9 * (1 + std::abs(b))) << tau << " " << T << " " << gt << ": " << a << " " << b;
      }
}

// Two distinct delays (x' = -p x(t - 0.4) - q x(t - 1.3)): the roots the engine
// finds in boxes are the argument principle's count, and each is a root.
TEST(Spectrum, TwoDelaysAgainstTheArgumentPrinciple) {
  for (double p : {0.3, 1.0})
    for (double q : {0.2, 0.9}) {
      LinearDde s;
      s.A0 = Eigen::MatrixXd::Zero(1, 1);
      s.delays = {0.4, 1.3};
      s.A = {Eigen::MatrixXd::Constant(1, 1, -p), Eigen::MatrixXd::Constant(1, 1, -q)};
      SpectrumOptions opt;
      opt.min_real = -2.0;
      int in_box = 0;
      for (const auto& r : characteristic_roots(s, opt)) {
        EXPECT_LT(std::abs(r.lambda + p * std::exp(-0.4 * r.lambda) + q * std::exp(-1.3 * r.lambda)),
                  1e-12 * (1 + std::abs(r.lambda)));
        in_box += r.lambda.real() > -2.0 && r.lambda.real() < 2.0 && std::abs(r.lambda.imag()) < 10.0;
      }
      EXPECT_EQ(in_box, count_roots_in_box(s, -2.0, 2.0, -10.0, 10.0)) << p << " " << q;
    }
}
