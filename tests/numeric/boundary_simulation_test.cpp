// The simulator is the arbiter: past the boundary, each classification's
// prediction against direct simulation (bifurcation_sweep runs them).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "ccfm/linear/linear.hpp"
#include "ccfm/nonlinear/boundary.hpp"
#include "ccfm/nonlinear/sweep.hpp"
#include "ccfm/sim/metrics.hpp"
#include "sim_helpers.hpp"

using namespace ccfm;
constexpr double kPi = std::numbers::pi;

namespace {
// One follower behind a constant leader at 10 m/s, with its delay at the critical value for kappa = 1.
Scenario follower(double m, double l, double alpha, double headway, double duration, int steps_per_tau, double window) {
  const double beta = alpha * std::pow(10.0, m) / std::pow(headway, l), tau = kPi / (2 * beta);
  char buf[512];
  std::snprintf(
      buf, sizeof buf,
      "m = %.17g\nl = %.17g\n[leader]\nspeed = 10.0\n[[vehicle]]\nalpha = %.17g\ntau = %.17g\nheadway = %.17g\n"
      "[simulation]\nduration = %.17g\nstep = %.17g\nwindow = %.17g\n",
      m, l, alpha, tau, headway, duration, tau / steps_per_tau, window);
  return test::make_scenario(buf);
}

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }
}  // namespace

TEST(BoundarySimulation, RccfmLimitCycleIsStableAndFollowsKSqrtEps) {
  // l = 0 (the note's case: alpha 0.7, U 10, m 2, tau = pi/140): supercritical.
  const Scenario s = follower(2, 0, 0.7, 20, 300, 10, 20);
  ASSERT_EQ(analyze_boundary(s.platoon, 10).classification, BoundaryClass::Supercritical);
  for (double pert : {-1e-2, -1.0}) {  // from inside and from outside the cycle: both reach it
    const auto pts = bifurcation_sweep(s, {1.002, 1.006}, {pert, false, 0});
    for (const auto& p : pts) {
      ASSERT_TRUE(p.window_amplitude && p.predicted_amplitude);
      EXPECT_LT(rel(*p.window_amplitude, *p.predicted_amplitude), 0.01) << p.kappa << " " << pert;
      EXPECT_FALSE(p.settled);
    }
  }
}

TEST(BoundarySimulation, MZeroSupercriticalCycleFollowsKSqrtEps) {
  const Scenario s = follower(0, 1.2, 1.0, 1.0, 1e5, 16, 100);
  const BoundaryAnalysis ba = analyze_boundary(s.platoon, 10);
  ASSERT_EQ(ba.classification, BoundaryClass::Supercritical);
  EXPECT_FALSE(ba.headway_drifts);
  const auto pts = bifurcation_sweep(s, {0.9995, 1.00015, 1.0004}, {-2e-2, false, 0});
  EXPECT_TRUE(pts[0].settled);  // below kappa_cr: decays
  for (std::size_t j = 1; j < pts.size(); ++j) {
    ASSERT_TRUE(pts[j].window_amplitude && pts[j].predicted_amplitude);
    EXPECT_LT(rel(*pts[j].window_amplitude, *pts[j].predicted_amplitude), 0.02) << pts[j].kappa;
  }
}

TEST(BoundarySimulation, MZeroSubcriticalCycleIsUnstable) {
  // l = 0.9 < 1.058: an unstable cycle of amplitude K sqrt(kappa_cr - kappa) below the boundary.
  const Scenario s = follower(0, 0.9, 1.0, 1.0, 1e5, 16, 100);
  const BoundaryAnalysis ba = analyze_boundary(s.platoon, 10);
  ASSERT_EQ(ba.classification, BoundaryClass::Subcritical);
  const double kappa = 0.9996, cycle = *ba.amplitude_coefficient * std::sqrt(1 - kappa);  // ~0.15 m/s
  const auto inside = bifurcation_sweep(s, {kappa}, {-cycle / 3, false, 0});
  const auto outside = bifurcation_sweep(s, {kappa}, {-2 * cycle, false, 0});
  EXPECT_TRUE(inside[0].settled);
  EXPECT_EQ(outside[0].stop, StopCause::Collision);  // runs away until the headway reaches zero
  const auto above = bifurcation_sweep(s, {1.0004}, {-1e-3, false, 0});
  EXPECT_EQ(above[0].stop, StopCause::Collision);
}

TEST(BoundarySimulation, EllipticTransientPeaksAndSettlesAtAWiderHeadway) {
  // The paper's case m = 2, l = 1: no lasting oscillation; peak and shift linear in kappa - kappa_cr.
  const Scenario s = follower(2, 1, 0.7, 20, 6000, 8, 50);
  const BoundaryAnalysis ba = analyze_boundary(s.platoon, 10);
  ASSERT_EQ(ba.classification, BoundaryClass::Elliptic);
  const auto pts = bifurcation_sweep(s, {1.0025, 1.005}, {-1e-4, false, 0});
  double prev_peak_err = 0, prev_shift_err = 0;
  for (std::size_t j = 0; j < pts.size(); ++j) {
    const auto& p = pts[j];
    ASSERT_TRUE(p.predicted_peak && p.predicted_shift);
    const double pe = rel(p.peak_relative_speed, *p.predicted_peak), se = rel(p.headway_shift, *p.predicted_shift);
    EXPECT_LT(pe, j == 0 ? 0.02 : 0.04) << p.kappa;
    EXPECT_LT(se, j == 0 ? 0.02 : 0.04) << p.kappa;
    if (j > 0) {  // closer as kappa -> kappa_cr
      EXPECT_GT(pe, prev_peak_err);
      EXPECT_GT(se, prev_shift_err);
    }
    prev_peak_err = pe, prev_shift_err = se;
    EXPECT_TRUE(p.settled) << p.kappa;
    // The final state is a stable equilibrium: at the wider headway kappa beta* tau < pi/2.
    const Platoon at_end(2, 1, p.kappa, {Vehicle(0.7, s.platoon.follower(1).tau, p.final_headway)});
    EXPECT_TRUE(analyze_linear(at_end, 10).locally_stable) << p.kappa;
  }
}

TEST(BoundarySimulation, HyperbolicRunsAway) {
  const Scenario s = follower(-1, 1, 700, 20, 3000, 8, 50);
  ASSERT_EQ(analyze_boundary(s.platoon, 10).classification, BoundaryClass::Hyperbolic);
  const auto pts = bifurcation_sweep(s, {1.005}, {-1e-3, false, 0});
  EXPECT_EQ(pts[0].stop, StopCause::Collision);
  EXPECT_GT(pts[0].peak_relative_speed, 1.0);
}

TEST(BoundarySimulation, ThePapersProcedureSeesATransientAsACycle) {
  // The paper: Euler, Ts = 0.01 s, tau "0.45", amplitude "in steady state" (here the last
  // 10 s of 100 s). The accurate simulator, run long enough, finds no oscillation left.
  Scenario s = follower(2, 1, 0.7, 20, 100, 8, 10);
  const auto paper = bifurcation_sweep(s, {1.02}, {-1e-2, true, 0});
  s.simulation.duration = 3000;
  const auto accurate = bifurcation_sweep(s, {1.02}, {-1e-2, false, 0});
  ASSERT_TRUE(paper[0].window_amplitude && accurate[0].window_amplitude);
  EXPECT_GT(*paper[0].window_amplitude, 0.2);  // a sizeable "limit cycle"
  EXPECT_FALSE(paper[0].settled);
  EXPECT_TRUE(accurate[0].settled);
  EXPECT_LT(*accurate[0].window_amplitude, 1e-6);
}

TEST(BoundarySimulation, ParallelSweepEqualsSerial) {
  const Scenario s = follower(2, 1, 0.7, 20, 500, 8, 50);
  const std::vector<double> ks{0.99, 1.0, 1.01, 1.02, 1.03};
  const auto a = bifurcation_sweep(s, ks, {-1e-3, false, 1}), b = bifurcation_sweep(s, ks, {-1e-3, false, 2});
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t j = 0; j < a.size(); ++j) {
    EXPECT_EQ(a[j].kappa, b[j].kappa);
    EXPECT_EQ(a[j].peak_relative_speed, b[j].peak_relative_speed);
    EXPECT_EQ(a[j].final_headway, b[j].final_headway);
  }
}

TEST(BoundarySimulation, PaperPlatoonCriticalVehicleAndForcedResponse) {
  std::string toml = default_scenario_toml();
  const auto from = toml.find("profile = \"exponential\""), to = toml.find("rate = 10.0\n", from) + 12;
  toml.erase(from, to - from);
  const Scenario s = parse_scenario(
      toml, "<test>", {{"simulation.duration", "3000"}, {"simulation.window", "50"}, {"simulation.step", "0.01"}});
  const BoundaryAnalysis ba = analyze_boundary(s.platoon, 10);
  ASSERT_EQ(ba.critical_vehicle, 3u);
  const double kappa = 1.005;
  const SimulationCase run = bifurcation_case(s, 3, -1e-4, false);
  const SimulationCase at{run.platoon.with_kappa(kappa), run.leader, run.simulation};
  test::Trace tr(5);
  simulate(at, tr);
  double peak3 = 0, peak4_at = 0, peak1 = 0;
  std::size_t k3 = 0;
  for (std::size_t k = 0; k < tr.t.size(); ++k) {
    if (std::abs(tr.v(3, k)) > peak3) peak3 = std::abs(tr.v(3, k)), k3 = k;
    peak1 = std::max(peak1, std::abs(tr.v(1, k)));
  }
  // Vehicle 4's relative-speed amplitude around vehicle 3's peak (one period either side).
  for (std::size_t k = 0; k < tr.t.size(); ++k)
    if (std::abs(tr.t[k] - tr.t[k3]) < ba.period) peak4_at = std::max(peak4_at, std::abs(tr.v(4, k)));
  EXPECT_LT(rel(peak3, *ba.peak_amplitude_slope * (kappa - ba.kappa_cr)), 0.05);
  EXPECT_LT(rel(peak4_at / peak3, *ba.forced_response[1]), 0.05);
  EXPECT_EQ(peak1, 0.0);  // the vehicles ahead are untouched
  EXPECT_NEAR(tr.headway(3, tr.t.size() - 1) - 20.0, *ba.headway_shift_slope * (kappa - ba.kappa_cr),
              0.05 * *ba.headway_shift_slope * (kappa - ba.kappa_cr));
}

TEST(BoundarySimulation, LyapunovFunctionBalance) {
  // E = v + kappa alpha U^m G(y(t - tau)) with G' = (y + b)^-l has
  // E' = kappa alpha v(t-tau) (U^m - u(t-tau)^m) / (y(t-tau) + b)^l >= 0 for m > 0:
  // no periodic orbit exists. Check the balance E(T) - E(0) = int E' along a simulation.
  // The numerical trajectory satisfies the balance up to the integrator's accumulated
  // local error (O(h^4)): 3e-4 relative at tau/16, 1e-9 at tau/64 (measured); tau/64 and 1e-7 here.
  const Scenario s = follower(2, 1, 0.7, 20, 400, 64, 10);
  const double kappa = 1.01, tau = s.platoon.follower(1).tau, U = 10;
  const SimulationCase run = bifurcation_case(s, 1, -0.05, false);
  const SimulationCase at{run.platoon.with_kappa(kappa), run.leader, run.simulation};
  test::Trace tr(2);
  simulate(at, tr);
  const std::size_t d = 64;  // steps per tau
  auto E = [&](std::size_t k) { return tr.v(1, k) + kappa * 0.7 * U * U * std::log(tr.headway(1, k - d)); };
  auto dE = [&](std::size_t k) {
    const double v = tr.v(1, k - d), u = U - v;
    return kappa * 0.7 * v * (U * U - u * u) / tr.headway(1, k - d);
  };
  const double h = tau / d;
  double integral = 0, min_rate = 1e9;
  const std::size_t k0 = d + 1, k1 = tr.t.size() - 1 - ((tr.t.size() - 1 - (d + 1)) % 2);
  for (std::size_t k = k0; k + 2 <= k1; k += 2) integral += h / 3 * (dE(k) + 4 * dE(k + 1) + dE(k + 2));
  for (std::size_t k = k0; k <= k1; ++k) min_rate = std::min(min_rate, dE(k));
  EXPECT_GE(min_rate, -1e-15);
  EXPECT_GT(E(k1) - E(k0), 1.0);  // E grew: the oscillation widened the headway
  EXPECT_NEAR(E(k1) - E(k0), integral, 1e-7 * std::abs(integral));
}

TEST(BoundarySimulation, IdenticalFollowersJustPastKappaCr) {
  // Three identical followers (m = 2, l = 1) at kappa_cr (1 + 0.005): the first one
  // follows its own lone-pair normal form; the others are critical too and driven
  // at resonance. Simulated: the peak grows down the platoon, the tail first, and
  // each settles (elliptic) at a wider headway than the one ahead.
  const Vehicle v(0.7, std::numbers::pi / 7, 20.0);
  const Platoon p(2.0, 1.0, 1.0, {v, v, v});
  const BoundaryAnalysis ba = analyze_boundary(p, 10.0);
  ASSERT_EQ(ba.critical_vehicles.size(), 3u);
  const double eps = 0.005;
  SimulationCase s{p.with_kappa(ba.kappa_cr + eps), LeaderProfile(ConstantSpeed{10.0}), SimulationSettings{}};
  s.simulation.duration = 3000;
  s.simulation.start = Start::Equilibrium;
  s.simulation.perturbation = Perturbation{1, -1e-3, 0.0};
  MetricsObserver m(3, s.simulation.epsilon, s.simulation.duration, 50.0);
  const SimulationResult r = simulate(s, m);
  ASSERT_EQ(r.stop.cause, StopCause::Completed);
  const auto& vs = m.result().vehicles;
  // Vehicle 1: the lone pair's predictions (5%, the normal form's O(eps) accuracy here).
  EXPECT_LT(rel(vs[0].peak_relative_speed, *ba.peak_amplitude_slope * eps), 0.05);
  EXPECT_LT(rel(vs[0].final_headway - 20.0, *ba.headway_shift_slope * eps), 0.05);
  for (std::size_t i = 1; i < 3; ++i) {
    EXPECT_GT(vs[i].peak_relative_speed, 2.0 * vs[i - 1].peak_relative_speed) << i;  // grows down the platoon
    EXPECT_GT(vs[i].final_headway, vs[i - 1].final_headway + 1.0) << i;              // each settles wider
  }
  for (const auto& x : vs) EXPECT_LT(*x.window_amplitude, 1e-3 * x.peak_relative_speed);  // and dies out
}

TEST(BoundarySimulation, BifurcationRunsLastLongEnoughToSettleUnlessTheDurationIsSet) {
  // Once 30 s runs reported peaks of 0.001-0.011 m/s against predicted 0.02-0.89, with
  // no row settled. Without a duration each run lasts 25 e-folds of the predicted rate.
  const std::string toml =
      "m = 2\nl = 1\n[leader]\nspeed = 10\n[[vehicle]]\nalpha = 0.7\ntau = 0.4487989505128276\n"
      "headway = 20\n";
  const Scenario s = parse_scenario(toml, "one.toml");
  ASSERT_FALSE(s.simulation.duration_given);
  const std::vector<double> kappas{0.98, 1.01, 1.02, 1.04};
  const auto pts = bifurcation_sweep(s, kappas, {-1e-3, false, 2});
  const BoundaryAnalysis ba = analyze_boundary(s.platoon, 10.0);
  for (const auto& p : pts) {
    EXPECT_TRUE(p.settled) << p.kappa;
    EXPECT_NEAR(p.duration, bifurcation_duration(ba, p.kappa), 1e-9);
    if (p.predicted_peak) {
      // The normal form's O(eps) accuracy: within 5% at eps = 0.01, 15% at 0.04.
      EXPECT_LT(rel(p.peak_relative_speed, *p.predicted_peak), p.kappa < 1.015 ? 0.05 : 0.15) << p.kappa;
      EXPECT_LT(rel(p.headway_shift, *p.predicted_shift), p.kappa < 1.015 ? 0.06 : 0.2) << p.kappa;
    }
  }
  // A duration the scenario sets is kept.
  const auto fixed =
      bifurcation_sweep(parse_scenario(toml + "[simulation]\nduration = 30\n", "one.toml"), {1.02}, {-1e-3, false, 1});
  EXPECT_EQ(fixed[0].duration, 30.0);
  EXPECT_FALSE(fixed[0].settled);
}

TEST(BoundarySimulation, NoPredictionBeyondTheNormalFormsRange) {
  // Issue 30: brake6 at its nominal point (kappa_cr = 2.856, a subcritical cycle
  // with K = 286 m/s per sqrt(kappa)) was given an unstable cycle of 171 m/s at
  // kappa = 2.5, behind a leader at 12 m/s. The range ends where the predicted
  // amplitude reaches a quarter of min(U, omega0 b), or at 5% of kappa_cr.
  const Scenario s = test::make_scenario(
      "m = 0.0\nl = 1.0\n[leader]\nspeed = 12.0\n[[vehicle]]\nalpha = 14.0\ntau = 1.1\nheadway = 28.0\n"
      "[simulation]\nduration = 200\n");
  const BoundaryAnalysis ba = analyze_boundary(s.platoon, 12.0);
  ASSERT_TRUE(ba.amplitude_coefficient && ba.prediction_range);
  const double edge = *ba.amplitude_coefficient * std::sqrt(*ba.prediction_range);
  const double a_max = 0.25 * std::min(12.0, ba.omega0 * 28.0);
  EXPECT_LE(*ba.prediction_range, kPredictionRange * ba.kappa_cr * (1 + 1e-15));
  // One of the two limits is the one that binds.
  EXPECT_TRUE(std::abs(edge - a_max) <= 1e-12 * a_max ||
              std::abs(*ba.prediction_range - kPredictionRange * ba.kappa_cr) <= 1e-15 * ba.kappa_cr);
  EXPECT_LE(edge, a_max * (1 + 1e-12));
  const double inside = ba.kappa_cr - 0.5 * *ba.prediction_range, outside = ba.kappa_cr - 2 * *ba.prediction_range;
  const auto pts = bifurcation_sweep(s, ba, {outside, inside, 2.5}, {1e-3, false, 1});
  EXPECT_FALSE(pts[0].predicted_amplitude.has_value());
  ASSERT_TRUE(pts[1].predicted_amplitude.has_value());
  // kappa - kappa_cr loses log10(kappa_cr / eps) ~ 4 digits to cancellation: 1e-9 relative.
  const double want = *ba.amplitude_coefficient * std::sqrt(0.5 * *ba.prediction_range);
  EXPECT_NEAR(*pts[1].predicted_amplitude, want, 1e-9 * want);
  EXPECT_FALSE(pts[2].predicted_amplitude.has_value());
}
