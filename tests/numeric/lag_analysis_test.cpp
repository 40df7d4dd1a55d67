// The linear analysis with actuator lag: each closed form (delay_loop.cpp,
// derived in docs/actuator-lag.md) against the spectrum engine, a dense
// frequency scan, an optimisation, or a simulation.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "ccfm/linear/delay_loop.hpp"
#include "ccfm/linear/design.hpp"
#include "ccfm/linear/linear.hpp"
#include "ccfm/linear/string_stability.hpp"
#include "ccfm/numerics/spectrum.hpp"
#include "sim_helpers.hpp"

using namespace ccfm;
using cd = std::complex<double>;

namespace {
cd rightmost(double g, double tau, double T) { return rightmost_root(DelayLoop{g, tau, T}); }

const double kTaus[] = {0.05, 0.3, 1.0, 2.5};
const double kLags[] = {0.02, 0.1, 0.5, 2.0};
}  // namespace

// On the boundary the engine's rightmost pair sits on the imaginary axis at
// omega0; 1e-6 below it the loop is stable, above it unstable; and
// Re dlambda/dkappa matches a central difference of the engine's root.
TEST(LagAnalysis, HopfCrossingMatchesTheEngine) {
  for (double tau : kTaus)
    for (double T : kLags) {
      const double gcr = critical_gain(tau, T), w = hopf_frequency(tau, T);
      const cd z = rightmost(gcr, tau, T);
      EXPECT_LT(std::abs(z.real()), 1e-9 * w) << tau << " " << T;
      EXPECT_NEAR(z.imag(), w, 1e-9 * w) << tau << " " << T;
      EXPECT_LT(rightmost(gcr * (1 - 1e-6), tau, T).real(), 0.0);
      EXPECT_GT(rightmost(gcr * (1 + 1e-6), tau, T).real(), 0.0);
      // kappa = 1 with beta* = gcr: d Re(lambda) / d kappa by differences of 1e-5.
      const double h = 1e-5;
      const double fd = (rightmost(gcr * (1 + h), tau, T).real() - rightmost(gcr * (1 - h), tau, T).real()) / (2 * h);
      EXPECT_NEAR(hopf_transversality(tau, 1.0, T), fd, 1e-6 * std::abs(fd) + 1e-9) << tau << " " << T;
      EXPECT_NEAR(critical_delay(gcr, T), tau, 1e-12 * tau);
    }
}

// The two rightmost real roots merge at non_oscillatory_gain: just below it the
// engine's rightmost root is real, just above it complex. The closed forms'
// limits are the paper's 1/(e tau) (T -> 0) and the ODE's 1/(4 T) (tau -> 0).
TEST(LagAnalysis, RealRootsMergeWhereTheClosedFormSays) {
  for (double tau : kTaus)
    for (double T : kLags) {
      const double gm = non_oscillatory_gain(tau, T);
      EXPECT_EQ(rightmost(gm * (1 - 1e-3), tau, T).imag(), 0.0) << tau << " " << T;
      EXPECT_GT(rightmost(gm * (1 + 1e-3), tau, T).imag(), 0.0) << tau << " " << T;
    }
  EXPECT_NEAR(non_oscillatory_gain(0.7, 1e-9), 1 / (std::numbers::e * 0.7), 1e-7);
  EXPECT_NEAR(non_oscillatory_gain(1e-12, 0.3), 1 / (4 * 0.3), 1e-9);
}

// The thresholds are ordered (merge < string stable < Hopf), so one Regime
// scale still describes a lagged loop, and the engine's rightmost root is real
// exactly in the non-oscillatory regime, on a grid of gains.
TEST(LagAnalysis, RegimesAreOrderedAndAgreeWithTheEngine) {
  for (double tau : kTaus)
    for (double T : kLags) {
      const double gm = non_oscillatory_gain(tau, T), gs = string_stable_gain(tau, T), gc = critical_gain(tau, T);
      EXPECT_LT(gm, gs) << tau << " " << T;
      EXPECT_LT(gs, gc) << tau << " " << T;
      for (double f = 0.05; f < 1.6; f += 0.05) {
        const DelayLoop l{f * gc, tau, T};
        const cd z = rightmost_root(l);
        const Regime r = classify(l);
        if (std::abs(l.gain / gm - 1) > 1e-6) {
          EXPECT_EQ(r == Regime::NonOscillatory, z.imag() == 0.0) << f;
        }
        if (std::abs(f - 1) > 1e-9) {
          EXPECT_EQ(r < Regime::HopfBoundary, z.real() < 0) << f;
        }
      }
    }
}

// sup_w |H(jw)| <= 1 exactly when g (tau + T) <= 1/2, on a dense scan of w,
// and peak_gain equals the scan's maximum.
TEST(LagAnalysis, StringStabilityCriterionAgainstADenseScan) {
  for (double tau : kTaus)
    for (double T : kLags)
      for (double f : {0.8, 0.97, 1.03, 1.3, 2.0}) {
        const double g = f * string_stable_gain(tau, T);
        const DelayLoop l{g, tau, T};
        if (!(classify(l) < Regime::HopfBoundary)) continue;
        double best = 0, best_w = 0;
        for (int k = 0; k < 50000; ++k) {
          const double w = 1e-5 * g * std::pow(3e5, k / 49999.0);
          const double m = std::abs(speed_transfer(l, cd(0, w)));
          if (m > best) best = m, best_w = w;
        }
        EXPECT_EQ(best > 1 + 1e-12, f > 1) << tau << " " << T << " " << f << " " << best;
        // The refined peak is at least the scan's and above it only by the scan's
        // spacing (2.5e-4 in log w: a relative 1e-6 at these curvatures).
        const GainPeak p = peak_gain(l);
        EXPECT_GE(p.gain, std::max(best, 1.0) * (1 - 1e-14)) << tau << " " << T << " " << f;
        EXPECT_LE(p.gain, std::max(best, 1.0) * (1 + 1e-6)) << tau << " " << T << " " << f;
        if (f > 1) {
          EXPECT_NEAR(p.frequency, best_w, 1e-3 * best_w);
        }
      }
}

// fastest_delay maximises the engine's convergence rate over tau: no delay on a
// fine scan converges faster, and the scan's best is within its spacing.
TEST(LagAnalysis, FastestDelayMaximisesTheEnginesRate) {
  for (double T : {0.05, 0.2, 0.8})
    for (double g : {0.2, 0.8, 1.2, 3.0}) {
      const double ts = fastest_delay(g, T), tmax = critical_delay(g, T);
      auto rate = [&](double tau) { return -rightmost(g, tau, T).real(); };
      const double at = rate(ts);
      double best = -1e300, best_tau = 0;
      for (int k = 0; k <= 400; ++k) {
        const double tau = tmax * k / 400.0;
        const double r = rate(tau);
        if (r > best) best = r, best_tau = tau;
      }
      EXPECT_GE(at, best * (1 - 1e-9)) << T << " " << g << ": at " << ts << " vs " << best_tau;
      EXPECT_NEAR(ts, best_tau, 1.5 * tmax / 400) << T << " " << g;
    }
}

// T -> 0 is continuous and smooth: with the smallest lags accepted (1e-6 s and
// twice that) every number of the analysis moves away from the paper's closed
// forms at T = 0 by an amount that doubles with T (first order: ratio 2), or
// quadruples where the first-order term vanishes (the transversality's does).
TEST(LagAnalysis, TinyLagApproachesThePapersAnalysisToFirstOrder) {
  auto platoon = [](double T) {
    return Platoon(2, 1, 1, {Vehicle(0.5, 0.5, 20, T), Vehicle(0.7, 0.4, 20, T), Vehicle(0.3, 0.9, 20, T)});
  };
  const PlatoonLinear a = analyze_linear(platoon(0), 10), b = analyze_linear(platoon(1e-6), 10),
                      c = analyze_linear(platoon(2e-6), 10);
  auto doubles = [](double x, double y, double z, const char* what, double order = 1) {
    EXPECT_NE(x, y) << what;
    EXPECT_NEAR((z - x) / (y - x), std::pow(2.0, order), 0.02 * std::pow(2.0, order))
        << what << ": " << x << " " << y << " " << z;
  };
  for (std::size_t i = 0; i < 3; ++i) {
    const auto &x = a.vehicles[i], &y = b.vehicles[i], &z = c.vehicles[i];
    EXPECT_EQ(x.regime, y.regime);
    doubles(*x.kappa_cr, *y.kappa_cr, *z.kappa_cr, "kappa_cr");
    doubles(*x.omega0_rad_s, *y.omega0_rad_s, *z.omega0_rad_s, "omega0");
    doubles(*x.hopf_transversality, *y.hopf_transversality, *z.hopf_transversality, "transversality", 2);
    doubles(x.convergence_rate, y.convergence_rate, z.convergence_rate, "rate");
    doubles(*x.tau_star_s, *y.tau_star_s, *z.tau_star_s, "tau_star");
    if (x.peak_gain && *x.peak_gain > 1) doubles(*x.peak_gain, *y.peak_gain, *z.peak_gain, "peak_gain");
  }
  EXPECT_EQ(a.critical_vehicle, b.critical_vehicle);
}

// The engine's rightmost root is the decay rate and frequency of a simulated
// linear (m = l = 0) lagged follower: |v| at successive peaks decays as
// e^{Re(lambda) t}, and peaks are 2 pi / Im(lambda) apart.
TEST(LagAnalysis, SimulatedDecayMatchesTheRightmostRoot) {
  const double g = 1.0, tau = 0.6, T = 0.3;
  const cd z = rightmost(g, tau, T);
  ASSERT_GT(z.imag(), 0.0);
  std::string body = test::single_follower(g, tau, 0, 0, -0.5, 40, 0.005, "rk4");
  body.insert(body.find("[simulation]"), "actuator_lag = 0.3\n");
  test::Trace tr(2);
  simulate(test::make_scenario(body), tr);
  std::vector<double> pt, pv;  // local maxima of |v| after the transient (t > 10 s)
  for (std::size_t k = 1; k + 1 < tr.t.size(); ++k) {
    const double a = std::abs(tr.v(1, k - 1)), b = std::abs(tr.v(1, k)), c = std::abs(tr.v(1, k + 1));
    if (tr.t[k] > 10 && b > a && b >= c && b > 1e-12) pt.push_back(tr.t[k]), pv.push_back(b);
  }
  ASSERT_GE(pt.size(), 4u);
  const std::size_t n = pt.size() - 1;
  const double rate = std::log(pv[n] / pv[0]) / (pt[n] - pt[0]);
  const double half_period = (pt[n] - pt[0]) / static_cast<double>(n);  // |v| peaks twice a period
  EXPECT_NEAR(rate, z.real(), 2e-3 * std::abs(z.real()));
  EXPECT_NEAR(half_period, std::numbers::pi / z.imag(), 0.01);  // peaks located to the 0.005 s step
}

// design with a lag: the alpha bounds are the loop's thresholds, and the
// fastest alpha maximises the engine's rate over alpha (a scan of 400).
TEST(LagAnalysis, DesignWithLagMatchesTheLoopAndMaximisesTheRate) {
  for (double T : {0.05, 0.3})
    for (double tau : {0.2, 0.9}) {
      const DesignQuery q{tau, 10.0, 20.0, 2.0, 1.0, 1.0, T};
      const SensitivityRanges r = design_sensitivity(q);
      const double per_alpha = 100.0 / 20.0;  // g per unit alpha: U^m / b^l
      EXPECT_EQ(classify(DelayLoop{r.stable_max * per_alpha * (1 - 1e-9), tau, T}), Regime::OscillatoryStringUnstable);
      EXPECT_GT(rightmost(r.stable_max * per_alpha * (1 + 1e-6), tau, T).real(), 0.0);
      EXPECT_LT(r.non_oscillatory_max, r.string_stable_max);
      double best = -1e300, best_alpha = 0;
      for (int k = 1; k <= 400; ++k) {
        const double alpha = r.stable_max * k / 400.0;
        const double rate = -rightmost(alpha * per_alpha, tau, T).real();
        if (rate > best) best = rate, best_alpha = alpha;
      }
      EXPECT_GE(r.fastest_rate, best * (1 - 1e-7)) << T << " " << tau;
      EXPECT_NEAR(r.fastest_alpha, best_alpha, 1.5 * r.stable_max / 400) << T << " " << tau;
    }
}

// leader_amplification with lags: the sup over w of the product of the lagged
// |H_j(jw)| against a dense scan, for each prefix of a mixed platoon.
TEST(LagAnalysis, LeaderAmplificationWithLagAgainstADenseScan) {
  const std::vector<DelayLoop> loops{{1.1, 0.4, 0.1}, {0.9, 0.5, 0.3}, {1.6, 0.3, 0.05}, {0.7, 0.45, 0.0}};
  const auto amp = leader_amplification(loops);
  ASSERT_EQ(amp.size(), loops.size());
  for (std::size_t n = 1; n <= loops.size(); ++n) {
    double best = 1.0;
    for (int k = 1; k <= 400000; ++k) {
      const double w = 8.0 * k / 400000;
      double prod = 1.0;
      for (std::size_t j = 0; j < n; ++j) prod *= std::abs(speed_transfer(loops[j], cd(0, w)));
      best = std::max(best, prod);
    }
    EXPECT_GE(amp[n - 1].gain, best * (1 - 1e-12)) << n;
    EXPECT_NEAR(amp[n - 1].gain, best, 1e-6 * best) << n;
  }
}
