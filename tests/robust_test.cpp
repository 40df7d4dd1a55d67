// ccfm robust against exact probabilities, brute-force worst cases, and
// itself under another thread count or seed.
#include "ccfm/studies/robust.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "ccfm/core/error.hpp"
#include "ccfm/io/scenario.hpp"
#include "ccfm/linear/delay_loop.hpp"
#include "ccfm/linear/linear.hpp"

using namespace ccfm;

namespace {
Scenario make(const std::string& vehicles, const std::string& extra = "") {
  return parse_scenario("m = 2.0\nl = 1.0\n" + extra + "[leader]\nspeed = 10.0\n" + vehicles, "r.toml");
}

std::string error_of(const std::string& text) {
  try {
    parse_scenario(text, "r.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

// |estimate - p| within the interval's own width (the 95% Wilson interval
// should contain p in 95 of 100 seeds; a fixed seed makes the test deterministic).
void expect_covers(const Probability& q, double p, const std::string& what) {
  EXPECT_LE(q.ci_low, p) << what << " estimate " << q.estimate;
  EXPECT_GE(q.ci_high, p) << what << " estimate " << q.estimate;
  EXPECT_GT(p, 0.0) << what << ": choose an interior probability";
  EXPECT_LT(p, 1.0) << what << ": choose an interior probability";
}

RobustOptions options(std::size_t samples, std::uint64_t seed, bool sampled = false) {
  RobustOptions o;
  o.samples = samples;
  o.seed = seed;
  o.sampled = sampled;
  return o;
}
}  // namespace

TEST(Robust, WilsonIntervalTextbookValues) {
  // Wilson (1927) score interval at 95%: 0/10 -> [0, 0.2775]; 5/10 -> [0.2366, 0.7634].
  const Probability a = wilson_interval(0, 10), b = wilson_interval(5, 10);
  EXPECT_NEAR(a.ci_low, 0.0, 1e-12);
  EXPECT_NEAR(a.ci_high, 0.2775, 1e-4);
  EXPECT_NEAR(b.ci_low, 0.2366, 1e-4);
  EXPECT_NEAR(b.ci_high, 0.7634, 1e-4);
}

// One follower, alpha uniform on [0.1, 0.9], tau 0.45, b 20, U 10: locally
// unstable iff alpha > alpha_cr = (pi/2) / (tau U^2 / b), so p = (0.9 - alpha_cr) / 0.8;
// string unstable iff alpha > 0.5 / (...), non-oscillatory below 1/e.
TEST(Robust, MonteCarloMatchesExactProbabilities) {
  const Scenario s = make(
      "[[vehicle]]\nalpha = { distribution = \"uniform\", min = 0.1, max = 0.9 }\n"
      "tau = 0.45\nheadway = 20\n");
  const double per = 0.45 * 100.0 / 20.0;  // g tau per unit alpha
  const RobustResult r = analyze_robust(study_case(s), {20000, 3, false, 0});
  const double p_unstable = (0.9 - std::numbers::pi / 2 / per) / 0.8;
  const double p_string = (0.9 - 0.5 / per) / 0.8, p_osc = (0.9 - 1 / std::numbers::e / per) / 0.8;
  expect_covers(r.failure[0], p_unstable, "locally unstable");
  expect_covers(r.failure[2], p_string, "string unstable");
  expect_covers(r.failure[1], p_osc, "oscillatory");
  // The only uncertain number drives everything: first-order index 1.
  EXPECT_NEAR(r.sensitivity[0][0].index, 1.0, 4 * r.sensitivity[0][0].standard_error + 0.02);
}

// A lognormal delay: P(tau > tau_cr) = 1 - Phi(ln(tau_cr / median) / sigma); and a
// second follower's irrelevant uncertain headway gets a Sobol index near 0.
TEST(Robust, LognormalDelayAndAnIrrelevantParameter) {
  const Scenario s = make(
      "[[vehicle]]\nalpha = 0.7\ntau = { distribution = \"lognormal\", median = 0.4, sigma = 0.15 }\nheadway = 20\n"
      "[[vehicle]]\nalpha = 0.1\ntau = 0.2\nheadway = { min = 18, max = 22 }\n");
  const RobustResult r = analyze_robust(study_case(s), {20000, 11, false, 0});
  const double tau_cr = critical_delay(0.7 * 100 / 20);
  const double p = 1 - normal_cdf(std::log(tau_cr / 0.4) / 0.15);
  expect_covers(r.failure[0], p, "locally unstable");
  expect_covers(r.per_vehicle[0][0], p, "vehicle 1");
  EXPECT_EQ(r.per_vehicle[1][0].failures, 0u);
  ASSERT_EQ(r.parameters, (std::vector<std::string>{"vehicle.1.tau", "vehicle.2.headway"}));
  EXPECT_NEAR(r.sensitivity[0][0].index, 1.0, 4 * r.sensitivity[0][0].standard_error + 0.02);
  EXPECT_NEAR(r.sensitivity[0][1].index, 0.0, 4 * r.sensitivity[0][1].standard_error + 1e-12);
}

// The worst case's margins against a brute-force grid over every range (m, l,
// U, alpha, tau, headway): the exact corners are at least as bad as any grid point,
// and attained by one.
TEST(Robust, WorstCaseAgainstABruteForceGrid) {
  const Scenario s = parse_scenario(
      "m = { min = 1.5, max = 2.0 }\nl = { min = 0.8, max = 1.2 }\n[leader]\nspeed = { min = 8, max = 12 }\n"
      "[[vehicle]]\nalpha = { min = 0.3, max = 0.5 }\ntau = { min = 0.3, max = 0.4 }\nheadway = { min = 15, max = 25 "
      "}\n"
      "[[vehicle]]\nalpha = 0.2\ntau = 0.5\nheadway = 20\n",
      "r.toml");
  const WorstCase w = analyze_robust(study_case(s), {100, 1, false, 1}).worst;
  EXPECT_TRUE(w.exact);
  double worst_gt = 0;
  const int n = 5;
  auto at = [](double lo, double hi, int k) { return lo + (hi - lo) * k / (n - 1); };
  for (int a = 0; a < n; ++a)
    for (int t = 0; t < n; ++t)
      for (int b = 0; b < n; ++b)
        for (int u = 0; u < n; ++u)
          for (int m = 0; m < n; ++m)
            for (int l = 0; l < n; ++l) {
              const double gt = at(0.3, 0.5, a) * std::pow(at(8, 12, u), at(1.5, 2, m)) /
                                std::pow(at(15, 25, b), at(0.8, 1.2, l)) * at(0.3, 0.4, t);
              worst_gt = std::max(worst_gt, gt);
            }
  const double other = 0.2 * std::pow(12.0, 2.0) / std::pow(20.0, 0.8) * 0.5;  // vehicle 2 at its own worst
  EXPECT_NEAR(w.beta_tau_max, std::max(worst_gt, other), 1e-12 * worst_gt);
  EXPECT_NEAR(w.margin[0], std::numbers::pi / 2 / std::max(worst_gt, other), 1e-12);
  EXPECT_EQ(w.locally_stable, std::max(worst_gt, other) < std::numbers::pi / 2);
}

// With lags the worst case is an optimisation over (tau, T): against a 200 x 200 grid.
TEST(Robust, LaggedWorstCaseAgainstABruteForceGrid) {
  const Scenario s = make(
      "[[vehicle]]\nalpha = 0.3\ntau = { min = 0.2, max = 0.6 }\nheadway = 20\nactuator_lag = { min = 0.05, max = 0.4 "
      "}\n");
  const WorstCase w = analyze_robust(study_case(s), {100, 1, false, 1}).worst;
  EXPECT_FALSE(w.exact);
  const double g = 0.3 * 100 / 20;
  double best[3] = {1e300, 1e300, 1e300};
  for (int i = 0; i < 200; ++i)
    for (int k = 0; k < 200; ++k) {
      const double tau = 0.2 + 0.4 * i / 199.0, T = 0.05 + 0.35 * k / 199.0;
      best[0] = std::min(best[0], critical_gain(tau, T) / g);
      best[1] = std::min(best[1], non_oscillatory_gain(tau, T) / g);
      best[2] = std::min(best[2], string_stable_gain(tau, T) / g);
    }
  for (int c = 0; c < 3; ++c) {
    EXPECT_LE(w.margin[c], best[c] * (1 + 1e-12)) << c;
    EXPECT_NEAR(w.margin[c], best[c], 1e-6 * best[c]) << c;
  }
}

TEST(Robust, SameSeedSameResultWhateverTheThreads) {
  const Scenario s = make(
      "[[vehicle]]\ncount = 5\nalpha = { distribution = \"normal\", mean = 0.5, sd = 0.05 }\ntau = 0.3\nheadway = "
      "{ distribution = \"truncated_normal\", mean = 20, sd = 2, min = 15, max = 25 }\n");
  const RobustResult a = analyze_robust(study_case(s), {3000, 5, false, 1}),
                     b = analyze_robust(study_case(s), {3000, 5, false, 2}),
                     c = analyze_robust(study_case(s), {3000, 6, false, 2});
  EXPECT_EQ(a.drawn, b.drawn);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(a.failure[k].failures, b.failure[k].failures);
  EXPECT_NE(a.drawn, c.drawn);
  // count = 5: five independent draws per sample.
  ASSERT_EQ(a.parameters.size(), 10u);
  EXPECT_NE(a.drawn[0][0], a.drawn[0][2]);
}

TEST(Robust, NominalValuesForEveryOtherCommand) {
  const Scenario s = make(
      "[[vehicle]]\nalpha = { min = 0.4, max = 0.8 }\ntau = { distribution = \"lognormal\", median = 0.3, sigma = 0.5 "
      "}\nheadway = { distribution = \"truncated_normal\", mean = 20, sd = 3, min = 14, max = 30 }\n");
  EXPECT_DOUBLE_EQ(s.platoon.follower(1).alpha, 0.6);
  EXPECT_NEAR(s.platoon.follower(1).tau, 0.3, 1e-15);
  // The truncated normal's median: Phi^-1 of the middle of its mass.
  const double a = normal_cdf(-2.0), b = normal_cdf(10.0 / 3.0);
  EXPECT_NEAR(s.platoon.follower(1).headway, 20 + 3 * normal_quantile(0.5 * (a + b)), 1e-12);
  EXPECT_NEAR(normal_quantile(normal_cdf(1.2345)), 1.2345, 1e-13);
  EXPECT_NEAR(normal_quantile(1e-10), -6.361340902404056, 1e-11);
}

TEST(Robust, BadSpecificationsAreLocatedErrors) {
  const std::string head = "[leader]\nspeed = 10\n[[vehicle]]\ntau = 0.3\nheadway = 20\n";
  EXPECT_EQ(error_of(head + "alpha = { min = 0.9, max = 0.4 }\n"),
            "r.toml:6:17: vehicle.1.alpha.min = 0.9: must be <= max = 0.4");
  EXPECT_NE(error_of(head + "alpha = { distribution = \"normal\", mean = 0.5, sd = -1 }\n")
                .find("vehicle.1.alpha.sd = -1: must be > 0"),
            std::string::npos);
  EXPECT_NE(error_of(head + "alpha = { min = -1, max = 0.4 }\n").find("leaves the allowed range"), std::string::npos);
  EXPECT_NE(error_of(head + "alpha = { distribution = \"normal\", mean = 0.5, sd = 0.5 }\n")
                .find("0.1%-99.9% quantile range"),
            std::string::npos);
  EXPECT_NE(error_of(head + "alpha = { min = 0.1, max = 0.4, sd = 1 }\n").find("vehicle.1.alpha.sd: not a parameter"),
            std::string::npos);
  EXPECT_NE(error_of(head + "alpha = { distribution = \"cauchy\", min = 0.1 }\n").find("must be one of"),
            std::string::npos);
  EXPECT_NE(error_of(head + "alpha = { minn = 0.1, max = 0.4 }\n").find("unknown key"), std::string::npos);
  EXPECT_NE(error_of(head + "alpha = 0.5\n[uncertainty]\nsamples = 0\n").find("uncertainty.samples = 0"),
            std::string::npos);
  EXPECT_NE(error_of(head + "alpha = { distribution = \"uniform\", max = 0.4 }\n").find("min: missing"),
            std::string::npos);
  EXPECT_THROW(analyze_robust(study_case(make("[[vehicle]]\nalpha = 0.5\ntau = 0.3\nheadway = 20\n")), {}), InputError);
}

TEST(Robust, SimulatedSamplesAgreeWithTheirStatus) {
  // A follower 8 m/s faster than its leader at 20 m: with a large alpha and tau = 0.5 s it
  // overreacts and collides, with a small one it settles.
  const Scenario s = make(
      "[[vehicle]]\nalpha = { min = 0.05, max = 1.2 }\ntau = 0.5\nheadway = 20\n"
      "[simulation]\nduration = 60\nstep = 0.05\nperturbation = { vehicle = 1, speed = 8 }\n");
  const RobustResult r = analyze_robust(study_case(s), {200, 2, true, 0});
  ASSERT_TRUE(r.collision);
  std::size_t collided = 0;
  for (std::size_t j = 0; j < r.samples; ++j) {
    collided += r.status[j] == "collision";
    if (r.status[j] == "collision") {
      EXPECT_LE(r.metrics[j][2], 1e-9) << j;  // the min headway reached zero
    }
    if (r.status[j] == "completed") {
      EXPECT_GT(r.metrics[j][2], 0.0) << j;
    }
  }
  EXPECT_EQ(r.collision->failures, collided);
  EXPECT_GT(collided, 0u);
  EXPECT_LT(collided, r.samples);
  EXPECT_LE(r.quantiles.at("peak_relative_speed").p05, r.quantiles.at("peak_relative_speed").p95);
}

// A rare failure (P(alpha > alpha_cr) = 1 - Phi(2.98), about 0.0014, a handful
// of failures in 2000 samples) beside an irrelevant parameter: the estimator's
// value is noise, so each index is clipped to [0, 1], where indices lie, with
// the raw value kept, and it is marked as telling nothing (its standard error,
// about 1 / sqrt(n p) = 0.6, is far above 0.1).
TEST(Robust, SobolIndicesLieInTheUnitIntervalAndSayWhenTheyTellNothing) {
  const double alpha_cr = critical_delay(1.0) / (0.45 * 100.0 / 20.0);  // (pi/2) / (tau * beta* per alpha)
  const Scenario s =
      make("[[vehicle]]\nalpha = { distribution = \"normal\", mean = " + std::to_string(alpha_cr - 0.298) +
           ", sd = 0.1 }\ntau = 0.45\nheadway = 20\n[[vehicle]]\nalpha = 0.1\ntau = 0.2\n"
           "headway = { min = 18, max = 22 }\n");
  const RobustResult r = analyze_robust(study_case(s), {2000, 5, false, 0});
  ASSERT_LT(r.failure[0].estimate, 0.01);
  for (const auto& row : r.sensitivity)
    for (const SobolIndex& si : row) {
      EXPECT_GE(si.index, 0.0);
      EXPECT_LE(si.index, 1.0);
      EXPECT_EQ(si.index, std::clamp(si.estimate, 0.0, 1.0));
    }
  EXPECT_FALSE(r.sensitivity[0][0].informative) << r.sensitivity[0][0].standard_error;
  // The second follower's headway never changes a verdict: its index is 0 exactly, and that is known.
  EXPECT_EQ(r.sensitivity[0][1].index, 0.0);
  EXPECT_TRUE(r.sensitivity[0][1].informative);
}

#include "ccfm/nonlinear/operating_range.hpp"

TEST(Robust, EachSampleIsJudgedAtTheSpacingsItsRunReaches) {
  // m = 0 behind a leader braking from 22 to 12 m/s (issue 30's platoon, alpha and
  // headway uncertain): each sample's verdicts are those of the operating range of
  // the scenario with that sample's numbers, recomputed here through the whole
  // analysis; and the worst case bounds them, checked against a 401 x 2 grid.
  Scenario s = load_scenario(CCFM_TEST_DATA_DIR "/brake6.toml", {{"vehicle.2.alpha", "{ min = 6, max = 30 }"},
                                                                 {"vehicle.4.headway", "{ min = 24, max = 34 }"}});
  const RobustResult r = analyze_robust(study_case(s), {200, 7, false, 1});
  for (std::size_t j = 0; j < r.samples; ++j) {
    const Scenario sj = apply_overrides(
        s, {{"vehicle.2.alpha", format_number(r.drawn[j][0])}, {"vehicle.4.headway", format_number(r.drawn[j][1])}});
    const OperatingRange o = analyze_operating_range(sj);
    EXPECT_EQ(r.fails[j][0], !o.locally_stable) << j;
    EXPECT_EQ(r.fails[j][1], !o.non_oscillatory) << j;
    EXPECT_EQ(r.fails[j][2], !o.string_stable) << j;
  }
  // Vehicle 2's kappa beta* tau = 0.9 alpha / (28 exp(-10 / alpha)) over alpha in [6, 30].
  double worst = 0;
  for (int k = 0; k <= 400; ++k) {
    const double a = 6 + 24.0 * k / 400;
    worst = std::max(worst, 0.9 * a / (28 * std::exp(-10 / a)));
  }
  const double v4 = 0.8 * 16 / (24 * std::exp(-10.0 / 16));  // vehicle 4 at its shortest headway
  const double v3 = 1.1 * 14 / (28 * std::exp(-10.0 / 14));
  EXPECT_FALSE(r.worst.exact);
  // The 257-point grid against this 401-point one: within 1e-3 relative (here the
  // maximum sits at alpha = 30, an end of both grids).
  EXPECT_NEAR(r.worst.beta_tau_max, std::max({worst, v4, v3}), 1e-3 * worst);
}

TEST(Robust, CollisionSensitivityNamesTheNumberThatDecidesIt) {
  // m = l = 0 behind a leader braking from 15 to 5 m/s: vehicle 1 (20 m behind) has
  // no spacing left at 5 m/s by the invariant, 20 + (5 - 15) / alpha_1 <= 0, exactly
  // when alpha_1 <= 0.5, and with kappa alpha tau < 1/e it approaches any spacing it
  // has without overshoot. With alpha_1 uniform on [0.25, 1] the collision is a
  // function of alpha_1 alone: its first-order index is 1, the binned estimator's
  // 1 - 1/7 here (7 bins of 49 samples; the threshold a third into bin 3, whose mean
  // 1/3 loses (1/7) f (1 - f) / (p (1 - p)) = 1/7 of the variance at f = p = 1/3),
  // and vehicle 2's delay, which cannot change it, has 0 within its error.
  const Scenario s = parse_scenario(
      "m = 0\nl = 0\n[leader]\nprofile = \"table\"\nfile = \"brake_15_to_5.csv\"\n"
      "[[vehicle]]\nalpha = { min = 0.25, max = 1.0 }\ntau = 0.3\nheadway = 20\n"
      "[[vehicle]]\nalpha = 1.0\ntau = { min = 0.1, max = 0.35 }\nheadway = 30\n[simulation]\nduration = 60\n",
      "c.toml", {}, CCFM_TEST_DATA_DIR);
  const RobustResult r = analyze_robust(study_case(s), {343, 3, true, 1});  // M = 7 bins
  ASSERT_TRUE(r.collision.has_value());
  std::size_t crashed = 0;
  for (std::size_t j = 0; j < r.samples; ++j) {
    EXPECT_EQ(r.status[j], r.drawn[j][0] <= 0.5 ? "collision" : "completed") << r.drawn[j][0];
    crashed += r.status[j] == "collision";
  }
  std::cerr << "collisions " << crashed << "; indices " << r.collision_sensitivity[0].estimate << " +- "
            << r.collision_sensitivity[0].standard_error << ", " << r.collision_sensitivity[1].estimate << " +- "
            << r.collision_sensitivity[1].standard_error << "\n";
  ASSERT_EQ(r.collision_sensitivity.size(), 2u);
  EXPECT_NEAR(r.collision_sensitivity[0].index, 1 - 1.0 / 7, 3 * r.collision_sensitivity[0].standard_error);
  EXPECT_TRUE(r.collision_sensitivity[0].informative);
  EXPECT_LT(std::abs(r.collision_sensitivity[1].estimate), 3 * r.collision_sensitivity[1].standard_error + 1e-12);
  // The quantiles are over the completed runs only, as the figure draws them.
  std::size_t completed = 0;
  double lowest = 1e300;
  for (std::size_t j = 0; j < r.samples; ++j)
    if (r.status[j] == "completed") ++completed, lowest = std::min(lowest, r.metrics[j][2]);
  EXPECT_EQ(r.quantile_runs, completed);
  EXPECT_GE(r.quantiles.at("min_headway").p05, lowest);
  EXPECT_GT(r.quantiles.at("min_headway").p05, 0.0);
}

// The sampled route (any law, rings): against exact probabilities from the
// laws' own criteria, and against the closed-form route on GHR platoons, draw by draw.

// Linear ACC without delay, a = k1 (s - s0 - h v) + k2 dv: its loop is
// lambda^2 + (k1 h + k2) lambda + k1, string stable iff k1 h^2 + 2 k2 h >= 2
// (docs/laws.md) and non-oscillatory iff (k1 h + k2)^2 >= 4 k1. With h uniform
// on [0.5, 4] both failures are intervals of h with closed-form ends.
TEST(RobustSampled, AccProbabilitiesFromTheLawsCriteria) {
  const double k1 = 0.1, k2 = 0.3, lo = 0.5, hi = 4.0;
  const Scenario s = parse_scenario(
      "[model]\nlaw = \"acc\"\n[leader]\nspeed = 20\n[[vehicle]]\nk1 = 0.1\nk2 = 0.3\ns0 = 4\n"
      "time_headway = { distribution = \"uniform\", min = 0.5, max = 4 }\ntau = 0\n",
      "acc.toml");
  ASSERT_EQ(s.uncertain.size(), 1u);
  EXPECT_EQ(s.uncertain[0].key(), "vehicle.1.time_headway");
  const RobustResult r = analyze_robust(study_case(s), options(4000, 5));
  EXPECT_EQ(r.route, "sampled");
  const double h_string = (-k2 + std::sqrt(k2 * k2 + 2 * k1)) / k1;
  const double h_real = (2 * std::sqrt(k1) - k2) / k1;
  EXPECT_EQ(r.failure[0].failures, 0u);  // no delay: stable at every h
  expect_covers(r.failure[2], (h_string - lo) / (hi - lo), "string unstable");
  expect_covers(r.failure[1], (h_real - lo) / (hi - lo), "oscillatory");
  // One uncertain number decides both: its first-order index is near 1 (the
  // binned estimator loses the bin that straddles the step).
  EXPECT_GT(r.sensitivity[2][0].index, 0.9);
  // The search found the failing ends, and says it is a search.
  EXPECT_FALSE(r.worst.exact);
  EXPECT_TRUE(r.worst.corners_searched);
  EXPECT_TRUE(r.worst.locally_stable);
  EXPECT_FALSE(r.worst.string_stable);
  EXPECT_FALSE(r.worst.non_oscillatory);
  EXPECT_TRUE(std::isnan(r.worst.margin[0]));
}

// An OVM ring without delay, identical cars at spacing L / N: stable iff
// V'(L / N) < alpha / (1 + cos(2 pi / N)) (docs/ring.md), V' =
// (v_max / 2w) sech^2((s - s_c) / w); so with s from s_c up, unstable iff
// s - s_c < d with sech^2(d / w) = 2 w thr / v_max.
TEST(RobustSampled, OvmRingLengthProbabilityFromTheModeCriterion) {
  const double N = 10, alpha = 1.0, v_max = 10, s_c = 10, w = 2;
  const Scenario s = parse_scenario(
      "[model]\nlaw = \"ovm\"\n[road]\nkind = \"ring\"\nlength = { min = 100, max = 160 }\n"
      "[[vehicle]]\ncount = 10\nalpha = 1\nv_max = 10\ns_c = 10\nw = 2\ntau = 0\n",
      "ring.toml");
  ASSERT_EQ(s.uncertain.size(), 1u);
  EXPECT_EQ(s.uncertain[0].key(), "road.length");
  const RobustResult r = analyze_robust(study_case(s), options(3000, 2));
  const double thr = alpha / (1 + std::cos(2 * std::numbers::pi / N));
  const double d = w * std::acosh(1 / std::sqrt(2 * w * thr / v_max));
  expect_covers(r.failure[0], d / (160 / N - s_c), "locally unstable");  // s in [s_c, 16]
  EXPECT_FALSE(r.string_judged);
  EXPECT_TRUE(r.per_vehicle.empty());
  EXPECT_FALSE(r.worst.locally_stable);
  // The worst draw sits where V' is steepest, at the ring's shortest length (s = s_c).
  EXPECT_NEAR(r.worst.parameters.at("road.length"), 100.0, 1e-9);
  EXPECT_GT(*r.worst.rightmost_re, 0.0);
}

// A GHR platoon judged both ways: the same draws must get the same verdicts
// (the spectrum engine against the paper's closed-form regime thresholds),
// with a lag on one follower and uncertain delays, gains and a lag.
TEST(RobustSampled, SampledRouteAgreesWithTheClosedFormsOnGhr) {
  const Scenario s = parse_scenario(
      "m = 1.5\nl = 1.2\n[leader]\nspeed = 15\n"
      "[[vehicle]]\nalpha = { min = 0.2, max = 1.6 }\ntau = { distribution = \"lognormal\", median = 0.5, sigma = "
      "0.3 }\nheadway = 25\n"
      "[[vehicle]]\nalpha = 0.8\ntau = 0.4\nheadway = 30\nactuator_lag = { min = 0.05, max = 0.6 }\n"
      "[[vehicle]]\nalpha = { distribution = \"normal\", mean = 0.9, sd = 0.2 }\ntau = 0.3\nheadway = 20\n",
      "ghr.toml");
  const StudyCase c = study_case(s);
  const RobustResult closed = analyze_robust(c, options(1500, 9)), sampled = analyze_robust(c, options(1500, 9, true));
  EXPECT_EQ(closed.route, "closed_form");
  EXPECT_EQ(sampled.route, "sampled");
  ASSERT_EQ(closed.drawn, sampled.drawn);
  std::size_t differ = 0;
  for (std::size_t j = 0; j < closed.fails.size(); ++j) differ += closed.fails[j] != sampled.fails[j];
  EXPECT_EQ(differ, 0u);
  for (int c2 = 0; c2 < 3; ++c2) {
    EXPECT_EQ(closed.failure[c2].failures, sampled.failure[c2].failures) << c2;
    EXPECT_GT(closed.failure[c2].failures, 0u) << c2 << ": the test should see both verdicts";
    EXPECT_LT(closed.failure[c2].failures, 1500u) << c2;
  }
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t c2 = 0; c2 < 3; ++c2)
      EXPECT_EQ(closed.per_vehicle[i][c2].failures, sampled.per_vehicle[i][c2].failures) << i << " " << c2;
  // Both say the platoon is not guaranteed stable over these ranges.
  EXPECT_FALSE(closed.worst.locally_stable);
  EXPECT_FALSE(sampled.worst.locally_stable);
}

// What may be uncertain under a law: its table's keys (with its ranges), the
// delay and the lag, a ring's length; not an initial headway the verdicts never see.
TEST(RobustSampled, LawKeysInTheScenario) {
  const std::string head = "[model]\nlaw = \"idm\"\n[leader]\nspeed = 20\n[[vehicle]]\n";
  const Scenario s = parse_scenario(head +
                                        "a_max = { min = 0.5, max = 2 }\nb_comf = 1.5\nv0 = 30\n"
                                        "time_headway = 1.2\ns0 = 2\ntau = { min = 0.1, max = 0.5 }\n",
                                    "idm.toml");
  ASSERT_EQ(s.uncertain.size(), 2u);
  EXPECT_EQ(s.uncertain[0].key(), "vehicle.1.a_max");
  EXPECT_EQ(s.uncertain[1].key(), "vehicle.1.tau");
  // Written back as specs, and read again alike.
  const Scenario again = parse_scenario(to_toml(s), "again.toml");
  ASSERT_EQ(again.uncertain.size(), 2u);
  EXPECT_EQ(again.uncertain[0].key(), "vehicle.1.a_max");
  EXPECT_EQ(again.uncertain[0].value.p2, 2.0);
  // The law's own range, at both ends of the spec's.
  EXPECT_NE(error_of(head + "a_max = { min = -1, max = 2 }\nb_comf = 1.5\nv0 = 30\ntime_headway = 1.2\ns0 = 2\n")
                .find("vehicle.1.a_max = interval [-1, 2]: its support [-1, 2] leaves the allowed range (must be"),
            std::string::npos);
  EXPECT_NE(error_of(head + "a_max = 1\nb_comf = 1.5\nv0 = 30\ntime_headway = 1.2\ns0 = 2\n"
                            "headway = { min = 30, max = 40 }\n")
                .find("the verdicts are at the law's own spacing s*(U)"),
            std::string::npos);
}
