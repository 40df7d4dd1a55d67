// The boundary analysis with actuator lag: the normal form on the model with
// the lag state, checked against the whole platoon's normal form, the
// averaging result, and direct simulation past kappa_cr.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "ccfm/linear/delay_loop.hpp"
#include "ccfm/linear/linear.hpp"
#include "ccfm/nonlinear/boundary.hpp"
#include "ccfm/nonlinear/sweep.hpp"
#include "ccfm/numerics/normal_form.hpp"
#include "sim_helpers.hpp"

using namespace ccfm;

namespace {
// One lagged follower behind a constant leader at 10 m/s, its delay at the
// critical value for kappa = 1 (so kappa_cr = 1).
Scenario lagged_follower(double m, double l, double alpha, double headway, double lag, double duration,
                         int steps_per_tau, double window) {
  const double beta = alpha * std::pow(10.0, m) / std::pow(headway, l), tau = critical_delay(beta, lag);
  char buf[600];
  std::snprintf(buf, sizeof buf,
                "m = %.17g\nl = %.17g\n[leader]\nspeed = 10.0\n[[vehicle]]\nalpha = %.17g\ntau = %.17g\n"
                "headway = %.17g\nactuator_lag = %.17g\n[simulation]\nduration = %.17g\nstep = %.17g\n"
                "window = %.17g\n",
                m, l, alpha, tau, headway, lag, duration, tau / steps_per_tau, window);
  return test::make_scenario(buf);
}

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }
}  // namespace

TEST(LagBoundary, CriticalKappaAndFrequencyAreTheLaggedLoops) {
  const Scenario s = lagged_follower(2, 1, 0.7, 20, 0.2, 100, 8, 10);
  const BoundaryAnalysis ba = analyze_boundary(s.platoon, 10);
  EXPECT_NEAR(ba.kappa_cr, 1.0, 1e-12);
  const double tau = s.platoon.follower(1).tau;
  EXPECT_NEAR(ba.omega0 * tau + std::atan(0.2 * ba.omega0), std::numbers::pi / 2, 1e-12);
}

// The mean relative speed on the centre manifold (h11's v-block) is m A^2/(2U)
// with or without lag: the law's mean must vanish on a cycle either way.
TEST(LagBoundary, MeanRelativeSpeedIsStillMOverTwoU) {
  for (double m : {-1.0, 0.5, 2.0})
    for (double l : {0.5, 1.0}) {
      const double T = 0.15, tau = 0.45, U = 10;
      const Vehicle v(0.7, tau, 20.0, T);
      const double beta = 0.7 * std::pow(U, m) / std::pow(20.0, l);
      const double kcr = critical_kappa(beta, tau, T);
      const DdeForms f(pair_system(v, m, l, kcr, U));
      ASSERT_EQ(f.system().n, 3u);
      const HopfNormalForm h = hopf_normal_form(f, hopf_frequency(tau, T), 0, {1});
      EXPECT_LT(h.null_residual, 1e-12);
      EXPECT_NEAR(h.h11[0].real() / 4, m / (2 * U), 1e-10) << m << " " << l;
    }
}

// The critical pair's normal form and forced response against the whole
// platoon's (2N + lagged states), with lags on some followers only.
TEST(LagBoundary, WholePlatoonAgreesWithTheCriticalPair) {
  const Platoon p(2.0, 1.0, 1.0,
                  {Vehicle(0.5, 0.5, 20, 0.1), Vehicle(0.7, std::numbers::pi / 7, 20, 0.3), Vehicle(0.6, 0.3, 20),
                   Vehicle(0.8, 0.3, 22, 0.25)});
  const BoundaryAnalysis r = analyze_boundary(p, 10.0);
  ASSERT_EQ(r.critical_vehicle, 2u);
  const DdeForms whole(platoon_system(p, r.kappa_cr, 10.0));
  ASSERT_EQ(whole.system().n, 8u + 3u);
  const HopfNormalForm h = hopf_normal_form(whole, r.omega0, 2, {1, 3, 5, 7});
  EXPECT_LT(h.null_residual, 1e-12);
  EXPECT_NEAR(h.c1.real(), r.c1.real(), 1e-9 * std::abs(r.c1));
  EXPECT_NEAR(h.c1.imag(), r.c1.imag(), 1e-9 * std::abs(r.c1));
  ASSERT_EQ(r.forced_response.size(), 3u);
  for (std::size_t j = 0; j < 3; ++j)
    EXPECT_NEAR(*r.forced_response[j], std::abs(h.q[static_cast<Eigen::Index>(2 * (1 + j))]), 1e-9) << j;
}

// Elliptic (m = 2, l = 1) with lag: the transient peaks and settles at a wider
// headway, both linear in kappa - kappa_cr with the lagged slopes.
TEST(LagBoundary, EllipticTransientMatchesTheLaggedPredictions) {
  const Scenario s = lagged_follower(2, 1, 0.7, 20, 0.2, 6000, 16, 50);
  const BoundaryAnalysis ba = analyze_boundary(s.platoon, 10);
  ASSERT_EQ(ba.classification, BoundaryClass::Elliptic);
  const auto pts = bifurcation_sweep(s, {1.0025, 1.005}, {-1e-4, false, 0});
  for (std::size_t j = 0; j < pts.size(); ++j) {
    const auto& p = pts[j];
    ASSERT_TRUE(p.predicted_peak && p.predicted_shift);
    // The normal form's O(kappa - kappa_cr) accuracy, as without lag: 2% and 4%.
    EXPECT_LT(rel(p.peak_relative_speed, *p.predicted_peak), j == 0 ? 0.02 : 0.04) << p.kappa;
    EXPECT_LT(rel(p.headway_shift, *p.predicted_shift), j == 0 ? 0.02 : 0.04) << p.kappa;
    EXPECT_TRUE(p.settled) << p.kappa;
    const Platoon at_end(2, 1, p.kappa, {Vehicle(0.7, s.platoon.follower(1).tau, p.final_headway, 0.2)});
    EXPECT_TRUE(analyze_linear(at_end, 10).locally_stable) << p.kappa;
  }
}

// m = 0 with lag: a Hopf cycle on one level set; its amplitude K sqrt(eps) on
// the side the lagged c1 says, against simulation.
TEST(LagBoundary, MZeroCycleFollowsTheLaggedNormalForm) {
  const Scenario s = lagged_follower(0, 1.2, 1.0, 1.0, 0.05, 1e5, 128, 100);
  const BoundaryAnalysis ba = analyze_boundary(s.platoon, 10);
  ASSERT_TRUE(ba.classification == BoundaryClass::Supercritical || ba.classification == BoundaryClass::Subcritical);
  ASSERT_TRUE(ba.amplitude_coefficient);
  if (ba.classification == BoundaryClass::Supercritical) {
    const auto pts = bifurcation_sweep(s, {0.9995, 1.00015, 1.0004}, {-2e-2, false, 0});
    EXPECT_TRUE(pts[0].settled);
    for (std::size_t j = 1; j < pts.size(); ++j) {
      ASSERT_TRUE(pts[j].window_amplitude && pts[j].predicted_amplitude);
      EXPECT_LT(rel(*pts[j].window_amplitude, *pts[j].predicted_amplitude), 0.02) << pts[j].kappa;
    }
  } else {
    const double kappa = 0.9996, cycle = *ba.amplitude_coefficient * std::sqrt(1 - kappa);
    EXPECT_TRUE(bifurcation_sweep(s, {kappa}, {-cycle / 3, false, 0})[0].settled);
    EXPECT_EQ(bifurcation_sweep(s, {kappa}, {-2 * cycle, false, 0})[0].stop, StopCause::Collision);
  }
}
