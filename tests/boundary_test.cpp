// The normal-form engine against closed forms and outside results (Wright's
// equation, the RCCFM reduction), and the continuum's coefficients.
#include "ccfm/nonlinear/boundary.hpp"
#include "ccfm/core/error.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "ccfm/core/dual.hpp"
#include "ccfm/linear/linear.hpp"
#include "ccfm/numerics/normal_form.hpp"

using namespace ccfm;
constexpr double kPi = std::numbers::pi;

TEST(Dual3, ThirdOrderDerivativesAreExact) {
  // f(x) = x^2.5 / (1 + x): D^3 f along (1, 1, 1) is f'''(x); compare with the closed form.
  const double x0 = 1.3;
  const Dual3 x = Dual3::variable(x0, 1, 1, 1);
  const Dual3 f = pow(x, 2.5) / (Dual3(1.0) + x);
  // Independent: the Taylor coefficients from a high-order central difference would be
  // noisy; use the product rule by hand: f = g h with g = x^2.5, h = 1/(1+x).
  auto g = [](int k, double v) {
    const double c[] = {1, 2.5, 2.5 * 1.5, 2.5 * 1.5 * 0.5};
    return c[k] * std::pow(v, 2.5 - k);
  };
  auto h = [](int k, double v) {
    const double c[] = {1, -1, 2, -6};
    return c[k] / std::pow(1 + v, k + 1);
  };
  const double f1 = g(1, x0) * h(0, x0) + g(0, x0) * h(1, x0);
  const double f2 = g(2, x0) * h(0, x0) + 2 * g(1, x0) * h(1, x0) + g(0, x0) * h(2, x0);
  const double f3 = g(3, x0) * h(0, x0) + 3 * g(2, x0) * h(1, x0) + 3 * g(1, x0) * h(2, x0) + g(0, x0) * h(3, x0);
  EXPECT_NEAR(f[1], f1, 1e-13);
  EXPECT_NEAR(f[3], f2, 1e-13);
  EXPECT_NEAR(f[7], f3, 1e-12);
  EXPECT_NEAR(log(x)[7], 2 / (x0 * x0 * x0), 1e-13);
  // tanh (OVM's V): against its derivatives as sech^2 and its powers, by hand,
  // and its third derivative against a central difference of the closed-form second.
  const double s2 = 1 / (std::cosh(x0) * std::cosh(x0)), t0 = std::tanh(x0);
  EXPECT_NEAR(tanh(x)[1], s2, 1e-15);
  EXPECT_NEAR(tanh(x)[3], -2 * s2 * t0, 1e-15);
  auto second = [](double v) { return -2 * std::tanh(v) / (std::cosh(v) * std::cosh(v)); };
  const double hstep = 1e-4;
  EXPECT_NEAR(tanh(x)[7], (second(x0 + hstep) - second(x0 - hstep)) / (2 * hstep), 1e-7);
}

TEST(NormalForm, WrightEquationMatchesTheClassicalAmplitude) {
  // y' = -a y(t - 1) (1 + y(t)): Hopf at a = pi/2, half-amplitude sqrt(40 eps / (3 pi - 2)).
  const double a = kPi / 2;
  DdeSystem s;
  s.n = 1;
  s.delays = {0.0, 1.0};
  s.equilibrium = {0.0};
  s.rhs = [a](const std::vector<std::vector<Dual3>>& x, std::vector<Dual3>& out) {
    out[0] = -a * x[1][0] * (Dual3(1.0) + x[0][0]);
  };
  const DdeForms f(s);
  const HopfNormalForm h = hopf_normal_form(f, kPi / 2, 0);
  EXPECT_LT(h.null_residual, 1e-14);
  // dlambda/da at the root of lambda + a e^{-lambda} = 0: lambda / (a (1 + lambda)).
  const std::complex<double> lam(0, kPi / 2);
  const double alpha_prime = (lam / (a * (1.0 + lam))).real();
  const double mu2 = -h.c1.real() / alpha_prime;
  EXPECT_GT(mu2, 0);  // supercritical
  EXPECT_NEAR(2 / std::sqrt(mu2), std::sqrt(40 / (3 * kPi - 2)), 1e-9);
}

TEST(NormalForm, RccfmReductionMatchesTheEstablishedTool) {
  // v' = -kappa alpha (U - v(t - tau))^m v(t - tau), alpha 0.7, U 10, m 2, tau = pi/140:
  // omega = 70, L1 = Re c1 / omega = -0.0569, half-amplitude 5.64 sqrt(kappa - 1).
  const Platoon p(2.0, 0.0, 1.0, {Vehicle(0.7, kPi / 140, 20.0)});
  const BoundaryAnalysis r = analyze_boundary(p, 10.0);
  EXPECT_NEAR(r.kappa_cr, 1.0, 1e-12);
  EXPECT_NEAR(r.omega0, 70.0, 1e-9);
  EXPECT_NEAR(r.c1.real() / r.omega0, -0.0569, 0.0005);
  ASSERT_TRUE(r.amplitude_coefficient);
  EXPECT_NEAR(*r.amplitude_coefficient, 5.64, 0.01);
  EXPECT_EQ(r.classification, BoundaryClass::Supercritical);
  EXPECT_TRUE(r.headway_drifts);
}

TEST(NormalForm, MeanRelativeSpeedIsMOverTwoU) {
  // The v-block of h11 (mean of v = h11_v |z|^2 = h11_v A^2 / 4) against the averaging result m A^2 / (2U).
  for (double m : {-1.0, 0.5, 2.0})
    for (double l : {0.5, 1.0, 1.5}) {
      const Vehicle v(0.7, 0.45, 20.0);
      const double U = 10, kcr = kPi / (2 * 0.7 * std::pow(U, m) / std::pow(20.0, l) * 0.45);
      const DdeForms f(pair_system(v, m, l, kcr, U));
      const HopfNormalForm h = hopf_normal_form(f, kPi / (2 * 0.45), 0, {1});
      EXPECT_NEAR(h.h11[0].real() / 4, m / (2 * U), 1e-10) << m << " " << l;
      EXPECT_NEAR(h.h11[0].imag(), 0.0, 1e-10);
      EXPECT_LT(h.null_residual, 1e-12);
    }
}

TEST(NormalForm, WholePlatoonAgreesWithTheCriticalPair) {
  // Vehicles ahead of the critical one do not take part and those behind only follow.
  for (double l : {0.0, 1.0}) {
    const Platoon p(2.0, l, 1.0,
                    {Vehicle(0.5, 0.5, 20), Vehicle(0.6, 0.4, 20), Vehicle(0.7, kPi / 7, 20), Vehicle(0.8, 0.3, 20)});
    const double U = 10;
    const BoundaryAnalysis r = analyze_boundary(p, U);
    const DdeForms whole(platoon_system(p, r.kappa_cr, U));
    const HopfNormalForm h = hopf_normal_form(whole, r.omega0, 4, {1, 3, 5, 7});
    EXPECT_LT(h.null_residual, 1e-12);
    EXPECT_NEAR(std::abs(h.q[0]), 0.0, 1e-12);  // vehicles ahead are at rest
    EXPECT_NEAR(h.c1.real(), r.c1.real(), 1e-9 * std::abs(r.c1));
    EXPECT_NEAR(h.c1.imag(), r.c1.imag(), 1e-9 * std::abs(r.c1));
    // Vehicle 4's forced response (a one-pass transfer-function recurrence) against the
    // whole platoon's null vector of Delta(i w0), found by SVD: two routes to |v_4 / v_3|.
    ASSERT_EQ(r.forced_response.size(), 2u);
    EXPECT_NEAR(*r.forced_response[0], 1.0, 1e-12);
    EXPECT_NEAR(*r.forced_response[1], std::abs(h.q[6]), 1e-10);
    EXPECT_EQ(r.critical_vehicles, std::vector<std::size_t>{3});
  }
}

TEST(NormalForm, ForcedResponseDownALongPlatoonMatchesTheWholeEigenvector) {
  // Eight different followers behind the critical one (string stable and unstable
  // ones mixed): the recurrence against the SVD null vector of the 2N x 2N system.
  std::vector<Vehicle> vs{Vehicle(0.5, 0.5, 20), Vehicle(0.7, kPi / 7, 20)};
  for (int j = 0; j < 8; ++j) vs.emplace_back(0.3 + 0.07 * j, 0.25 + 0.02 * j, 18 + j);
  const Platoon p(2.0, 1.0, 1.0, vs);
  const BoundaryAnalysis r = analyze_boundary(p, 10.0);
  ASSERT_EQ(r.critical_vehicle, 2u);
  const DdeForms whole(platoon_system(p, r.kappa_cr, 10.0));
  std::vector<std::size_t> headways;
  for (std::size_t i = 0; i < p.size(); ++i) headways.push_back(2 * i + 1);
  const HopfNormalForm h = hopf_normal_form(whole, r.omega0, 2, headways);
  ASSERT_EQ(r.forced_response.size(), 9u);
  for (std::size_t j = 0; j < r.forced_response.size(); ++j)
    EXPECT_NEAR(*r.forced_response[j], std::abs(h.q[static_cast<Eigen::Index>(2 * (1 + j))]),
                1e-9 * std::abs(h.q[static_cast<Eigen::Index>(2 * (1 + j))]))
        << j;
}

TEST(NormalForm, IdenticalFollowersAreResonantNotHuge) {
  // Three identical followers at kappa_cr = 1: the old whole-platoon eigenvector gave
  // 1.6e16 and 2.7e32 here (a Jordan chain, not a simple pair).
  const Vehicle v(0.7, kPi / 7, 20);
  const Platoon p(2.0, 1.0, 1.0, {v, v, v});
  const BoundaryAnalysis r = analyze_boundary(p, 10.0);
  EXPECT_EQ(r.critical_vehicles, (std::vector<std::size_t>{1, 2, 3}));
  EXPECT_EQ(r.critical_vehicle, 1u);
  EXPECT_EQ(r.resonant_vehicles, std::vector<std::size_t>{2});
  ASSERT_EQ(r.forced_response.size(), 3u);
  EXPECT_FALSE(r.forced_response[1].has_value());
  EXPECT_FALSE(r.forced_response[2].has_value());
  // The first critical vehicle's normal form is the lone pair's.
  const BoundaryAnalysis lone = analyze_boundary(Platoon(2.0, 1.0, 1.0, {v}), 10.0);
  EXPECT_EQ(r.c1, lone.c1);
  EXPECT_NE(r.explanation.find("resonance"), std::string::npos);
  // Same kappa_cr through another route (a different tau and alpha): critical, not resonant.
  const Platoon q(2.0, 1.0, 1.0, {v, Vehicle(0.7 * (kPi / 7) / 0.3, 0.3, 20)});
  const BoundaryAnalysis rq = analyze_boundary(q, 10.0);
  EXPECT_EQ(rq.critical_vehicles, (std::vector<std::size_t>{1, 2}));
  EXPECT_TRUE(rq.resonant_vehicles.empty());
  EXPECT_TRUE(rq.forced_response[1].has_value());
}

TEST(NormalForm, LongIdenticalPlatoonIsLinearInTime) {
  // 100000 identical followers: one pass, no 2N x 2N matrix (the old route took 9 GB at 1e4).
  const Platoon p(0.0, 0.0, 1.0, std::vector<Vehicle>(100000, Vehicle(1.0, 0.5, 20)));
  const BoundaryAnalysis r = analyze_boundary(p, 10.0);
  EXPECT_EQ(r.critical_vehicles.size(), 100000u);
  EXPECT_EQ(r.forced_response.size(), 100000u);
}

TEST(Boundary, NoDelayIsAUserError) {
  EXPECT_THROW(analyze_boundary(Platoon(2.0, 1.0, 1.0, {Vehicle(0.7, 0.0, 20)}), 10.0), InputError);
}

TEST(Boundary, ClosedFormsAgainstTheRoots) {
  const Platoon p(2.0, 1.0, 1.0, {Vehicle(0.7, kPi / 7, 20.0)});
  const BoundaryAnalysis r = analyze_boundary(p, 10.0);
  EXPECT_EQ(r.classification, BoundaryClass::Elliptic);
  EXPECT_NEAR(r.period, 2 * kPi / 3.5, 1e-12);
  // g = -d Re(lambda) / d headway, by a central difference on the rightmost root.
  const double h = 1e-4, tau = kPi / 7;
  auto re = [&](double b) { return rightmost_root({0.7 * 100 / b, tau}).real(); };
  EXPECT_NEAR(r.g, -(re(20 + h) - re(20 - h)) / (2 * h), 1e-7);
  // The slopes from the invariant (eta0 - g xi)^2 + g D A^2 = eta0^2.
  EXPECT_NEAR(*r.headway_shift_slope, 2 * r.alpha_prime / r.g, 1e-12);
  EXPECT_NEAR(*r.peak_amplitude_slope, r.alpha_prime / std::sqrt(r.g * 2.0 / 20.0), 1e-12);
  EXPECT_TRUE(r.c1_convention);
}

TEST(Boundary, ClassificationBySigns) {
  auto cls = [](double m, double l) {
    const Platoon p(m, l, 1.0, {Vehicle(0.7, 0.3, 20.0)});
    return analyze_boundary(p, 10.0).classification;
  };
  EXPECT_EQ(cls(2, 1), BoundaryClass::Elliptic);
  EXPECT_EQ(cls(-1, 1), BoundaryClass::Hyperbolic);
  EXPECT_EQ(cls(0, 0), BoundaryClass::Degenerate);
  EXPECT_EQ(cls(0, 1.2), BoundaryClass::Supercritical);
  EXPECT_EQ(cls(0, 0.9), BoundaryClass::Subcritical);
}

TEST(Boundary, DirectionChangesNearLOf1058ForMZero) {
  // The note: an established tool puts the change of sign of Re c1 (m = 0) near l = 1.058.
  auto rec1 = [](double l) {
    const Platoon p(0.0, l, 1.0, {Vehicle(0.7, 0.3, 20.0)});
    return analyze_boundary(p, 10.0).c1.real();
  };
  double lo = 0.9, hi = 1.2;
  ASSERT_GT(rec1(lo), 0);
  ASSERT_LT(rec1(hi), 0);
  for (int it = 0; it < 50; ++it) {
    const double mid = 0.5 * (lo + hi);
    (rec1(mid) > 0 ? lo : hi) = mid;
  }
  EXPECT_NEAR(lo, 1.058, 0.002);
}
