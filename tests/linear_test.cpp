// Linear results (paper Secs. 3-7), each against an independent computation.
#include "ccfm/linear/linear.hpp"
#include "ccfm/linear/small_delay.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "ccfm/io/scenario.hpp"

using namespace ccfm;
using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;
constexpr double kE = std::numbers::e;

namespace {
Platoon platoon_of(std::vector<Vehicle> v, double m = 2, double l = 1, double kappa = 1) {
  return Platoon(m, l, kappa, std::move(v));
}
}  // namespace

TEST(CharacteristicRoots, SatisfyTheEquationOnEveryBranch) {
  for (double gt : {1e-4, 0.05, 0.2, 1 / kE, 0.5, 1.0, kPi / 2, 3.0, 10.0})
    for (double tau : {0.1, 0.45, 2.0})
      for (int k = -15; k <= 15; ++k) {
        const DelayLoop loop{gt / tau, tau};
        const cd lam = characteristic_root(loop, k);
        // 1e-12 relative: the equation's terms are O(|lambda|); Lambert W is good to ~1e-15.
        EXPECT_LT(characteristic_residual(loop, lam), 1e-12) << "gt=" << gt << " tau=" << tau << " k=" << k;
      }
}

TEST(CharacteristicRoots, PrincipalBranchIsRightmost) {
  for (double gt : {0.01, 0.3, 1 / kE, 0.37, 1.0, 1.5, 2.0, 8.0}) {
    const DelayLoop loop{gt / 0.4, 0.4};
    const double re0 = rightmost_root(loop).real();
    for (int k = -30; k <= 30; ++k) EXPECT_LE(characteristic_root(loop, k).real(), re0 + 1e-12) << gt << " " << k;
  }
}

TEST(CharacteristicRoots, NoDelayLimit) {
  const DelayLoop loop{2.5, 0.0};
  EXPECT_EQ(rightmost_root(loop), cd(-2.5, 0.0));
  // As tau -> 0 the rightmost root tends to -g like -g - g^2 tau (first-order Taylor).
  const DelayLoop small{2.5, 1e-5};
  EXPECT_NEAR(rightmost_root(small).real(), -2.5 - 2.5 * 2.5 * 1e-5, 1e-8);
}

TEST(ConvergenceRate, PaperRouteAgreesWithLambertRoute) {
  for (double gt = 1e-3; gt < 3.0; gt *= 1.07)
    for (double tau : {0.05, 0.45, 3.0}) {
      const DelayLoop loop{gt / tau, tau};
      const double a = convergence_rate(loop), b = convergence_rate_fb(loop);
      EXPECT_NEAR(a, b, 1e-9 * std::max(1.0, std::abs(a))) << "gt=" << gt << " tau=" << tau;
    }
  const DelayLoop at{1 / (kE * 0.5), 0.5};
  EXPECT_NEAR(convergence_rate(at), 2.0, 1e-7);  // sigma tau = 1 at the double root
  EXPECT_DOUBLE_EQ(convergence_rate_fb(at), 2.0);
}

TEST(ConvergenceRate, IsLargestAtTauStar) {
  const double g = 3.5;  // the paper's alpha 0.7, U 10, b 20, m 2, l 1
  double best_tau = 0, best = -1e9;
  for (double tau = 0.001; tau < 0.5; tau += 1e-4) {
    const double r = convergence_rate({g, tau});
    if (r > best) best = r, best_tau = tau;
  }
  const double tau_star = 1 / (kE * g);
  EXPECT_NEAR(best_tau, tau_star, 2e-4);
  // The rate has a square-root cusp at tau*: a grid point 1e-4 s away falls short by ~0.2%.
  EXPECT_NEAR(best, 1 / tau_star, 5e-3 * best);
}

TEST(Stability, TransversalityMatchesDerivativeOfTheRoot) {
  for (double tau : {0.2, 0.45, 1.0}) {
    const double beta = 3.5;
    const Platoon p = platoon_of({Vehicle(0.7, tau, 20.0)});
    const VehicleLinear v = analyze_linear(p, 10.0).vehicles[0];
    const double k = *v.kappa_cr, h = 1e-6 * k;
    const double fd =
        (rightmost_root({(k + h) * beta, tau}).real() - rightmost_root({(k - h) * beta, tau}).real()) / (2 * h);
    EXPECT_NEAR(*v.hopf_transversality, fd, 1e-6 * fd);
    EXPECT_GT(*v.hopf_transversality, 0.0);
    // The paper's form 2 beta tau^2 w^2 / ((2n+1)(1 + tau^2 w^2) pi) with n = 0.
    const double w = *v.omega0_rad_s;
    EXPECT_NEAR(*v.hopf_transversality, 2 * beta * tau * tau * w * w / ((1 + tau * tau * w * w) * kPi), 1e-12);
  }
}

TEST(NonOscillation, RightmostRootIsRealExactlyUpToOneOverE) {
  for (double tau : {0.1, 1.0}) {
    EXPECT_EQ(rightmost_root({(1 - 1e-6) / (kE * tau), tau}).imag(), 0.0);
    EXPECT_GT(rightmost_root({(1 + 1e-6) / (kE * tau), tau}).imag(), 0.0);
    EXPECT_EQ(classify((1 - 1e-6) / kE), Regime::NonOscillatory);
    EXPECT_EQ(classify((1 + 1e-6) / kE), Regime::OscillatoryStringStable);
  }
}

TEST(SmallDelay, MatricesSolveTheTaylorLinearisedEquations) {
  const Platoon p = platoon_of({Vehicle(0.5, 0.1, 20), Vehicle(0.6, 0.05, 25), Vehicle(0.3, 0.2, 18)}, 1.5, 0.8, 1.1);
  const double U = 8.0;
  const SmallDelaySystem s = small_delay_system(p, U);
  const Eigen::MatrixXd Atil = s.dynamics();
  std::mt19937 rng(7);
  std::normal_distribution<double> n01;
  Eigen::VectorXd v(3);
  for (int trial = 0; trial < 5; ++trial) {
    for (int i = 0; i < 3; ++i) v[i] = n01(rng);
    const Eigen::VectorXd w = Atil * v;  // v'
    // v_i' = g_{i-1}(v_{i-1} - tau_{i-1} v_{i-1}') - g_i (v_i - tau_i v_i'), written out directly.
    for (int i = 0; i < 3; ++i) {
      const double gi = p.kappa() * p.beta_star(i + 1, U), ti = p.follower(i + 1).tau;
      double rhs = -gi * (v[i] - ti * w[i]);
      if (i > 0) {
        const double gj = p.kappa() * p.beta_star(i, U), tj = p.follower(i).tau;
        rhs += gj * (v[i - 1] - tj * w[i - 1]);
      }
      EXPECT_NEAR(w[i], rhs, 1e-12 * (1 + std::abs(rhs)));
    }
  }
  // Lower triangular: its eigenvalues are the small-delay eigenvalues -g/(1 - g tau).
  const auto lin = analyze_linear(p, U);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(Atil(i, i), *lin.vehicles[i].small_delay_eigenvalue, 1e-12);
  EXPECT_NEAR(Atil(0, 1), 0.0, 0.0);
}

TEST(SmallDelay, EigenvalueApproximatesTheDelayRootForSmallDelays) {
  const double g = 2.0;
  for (double tau : {1e-3, 1e-2}) {
    const double small = -g / (1 - g * tau), exact = rightmost_root({g, tau}).real();
    EXPECT_NEAR(small, exact, 3 * g * g * g * tau * tau);  // both are -g - g^2 tau + O(tau^2)
  }
}

TEST(NoDelay, MatrixEigenvaluesAreMinusKappaBeta) {
  const Platoon p = platoon_of({Vehicle(0.5, 0, 20), Vehicle(0.6, 0, 30)}, 2, 1, 1.3);
  const Eigen::MatrixXd A = no_delay_matrix(p, 10);
  Eigen::EigenSolver<Eigen::MatrixXd> es(A);
  std::vector<double> ev{es.eigenvalues()[0].real(), es.eigenvalues()[1].real()};
  std::sort(ev.begin(), ev.end());
  EXPECT_NEAR(ev[0], -1.3 * 0.5 * 100 / 20, 1e-12);  // -3.25
  EXPECT_NEAR(ev[1], -1.3 * 0.6 * 100 / 30, 1e-12);  // -2.6
  const auto lin = analyze_linear(p, 10);
  EXPECT_TRUE(lin.locally_stable);
  EXPECT_FALSE(lin.vehicles[0].kappa_cr.has_value());  // no delay: never unstable
  EXPECT_NEAR(lin.vehicles[0].convergence_rate, 1.3 * 2.5, 1e-12);
}

TEST(PlatoonAnalysis, PaperFourVehiclePlatoon) {
  const Scenario s = default_scenario();
  const auto r = analyze_linear(s.platoon, s.leader.final_speed());
  // beta_i* tau_i written out from the paper's numbers: U^m/b^l = 100/20 = 5.
  const double bt[] = {0.5 * 5 * 0.5, 0.6 * 5 * 0.4, 0.7 * 5 * kPi / 7, 0.8 * 5 * 0.3};
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(r.vehicles[i].beta_tau, bt[i], 1e-12);
  EXPECT_EQ(r.critical_vehicle, 3u);
  EXPECT_TRUE(r.vehicles[2].on_boundary);
  EXPECT_FALSE(r.vehicles[2].locally_stable);
  EXPECT_NEAR(*r.vehicles[2].kappa_cr, 1.0, 1e-12);
  EXPECT_EQ(r.slowest_vehicle, 3u);
  EXPECT_FALSE(r.locally_stable);
  EXPECT_FALSE(r.string_stable);
  // The paper's "0.45" is not critical: it is just past the boundary.
  const Scenario s045 = default_scenario({{"vehicle.3.tau", "0.45"}});
  EXPECT_EQ(analyze_linear(s045.platoon, 10).vehicles[2].regime, Regime::Unstable);
}

TEST(PlatoonAnalysis, PaperConditionIsTheStabilityCondition) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.05, 2.0);
  for (int trial = 0; trial < 200; ++trial) {
    const Platoon p = platoon_of({Vehicle(u(rng), u(rng), 10 * u(rng))}, 2 * u(rng) - 2, u(rng), u(rng));
    const auto v = analyze_linear(p, 10 * u(rng)).vehicles[0];
    EXPECT_EQ(v.paper_condition_lhs < *v.paper_condition_rhs, v.locally_stable);
    EXPECT_EQ(v.locally_stable, v.convergence_rate > 0);
  }
}
