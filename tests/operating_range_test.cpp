// The verdicts over the leader's speeds: the profile's range, the worst end of it,
// and a braking platoon that the final-speed analysis calls safe and that collides.
#include "ccfm/operating_range.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "ccfm/design.hpp"
#include "ccfm/linear.hpp"
#include "ccfm/metrics.hpp"
#include "ccfm/scenario.hpp"
#include "ccfm/simulate.hpp"

using namespace ccfm;

TEST(OperatingRange, SpeedRangeOfEachProfileIsWhatItVisits) {
  const std::vector<std::pair<LeaderProfile, std::pair<double, double>>> cases{
      {LeaderProfile(ConstantSpeed{10}), {10, 10}},
      {LeaderProfile(ExponentialApproach{10, 2}), {0, 10}},
      {LeaderProfile(SpeedStep{10, 4, 1}), {4, 10}},
      {LeaderProfile(SpeedDip{10, 3, 2, 5}), {7, 10}},
      {LeaderProfile(SineSpeed{10, 2, 7}), {8, 12}},
      {LeaderProfile(SpeedTable{{-1, 0, 5, 9}, {6, 15, 3, 5}, ""}), {3, 15}},
  };
  for (const auto& [p, want] : cases) {
    EXPECT_EQ(p.speed_range(), want) << p.name();
    // Against the profile sampled densely over a long time.
    double lo = 1e300, hi = -1e300;
    for (int k = 0; k <= 200000; ++k) {
      const double u = p.speed(1e-4 * k);
      lo = std::min(lo, u), hi = std::max(hi, u);
    }
    EXPECT_NEAR(lo, want.first, 1e-6 * want.second) << p.name();
    EXPECT_NEAR(hi, want.second, 1e-6 * want.second) << p.name();
  }
}

TEST(OperatingRange, VerdictHoldsOnlyIfItHoldsAtEverySpeedOfTheRange) {
  // Checked at every speed of a grid over the range, not through the monotonicity the
  // implementation uses.
  for (double m : {-1.0, 0.0, 1.0, 2.0})
    for (double alpha : {0.05, 0.2, 0.5, 1.5}) {
      const Platoon p(m, 1.0, 1.0, {Vehicle(alpha, 0.4, 20.0), Vehicle(alpha * 0.8, 0.5, 25.0)});
      const LeaderProfile leader(SpeedStep{6, 14, 5});
      const OperatingRange r = analyze_operating_range(p, leader);
      bool stable = true, string_stable = true, non_osc = true;
      for (int k = 0; k <= 100; ++k) {
        const PlatoonLinear lin = analyze_linear(p, 6.0 + 8.0 * k / 100);
        stable = stable && lin.locally_stable;
        string_stable = string_stable && lin.string_stable;
        non_osc = non_osc && lin.non_oscillatory;
      }
      EXPECT_EQ(r.locally_stable, stable) << m << " " << alpha;
      EXPECT_EQ(r.string_stable, string_stable) << m << " " << alpha;
      EXPECT_EQ(r.non_oscillatory, non_osc) << m << " " << alpha;
      EXPECT_EQ(r.worst_speed, m > 0 ? 14.0 : m < 0 ? 6.0 : 6.0);
    }
  // At rest with m < 0, u^m is infinite: nothing holds.
  const OperatingRange rest = analyze_operating_range(Platoon(-1.0, 1.0, 1.0, {Vehicle(0.5, 0.4, 20.0)}),
                                                      LeaderProfile(ExponentialApproach{10, 1}));
  EXPECT_FALSE(rest.locally_stable);
  EXPECT_TRUE(std::isinf(rest.worst_beta_tau));
}

TEST(OperatingRange, BrakingPlatoonSafeAtItsFinalSpeedCollides) {
  // 20 followers behind a leader braking from 15 to 5 m/s (the case): at
  // alpha = 0.68 the analysis at 5 m/s says string stable; the operating range says
  // unstable, and the simulation collides. Designed at the worst speed (15 m/s), with
  // alpha at 90% of its string-stable bound, the same platoon brakes safely.
  std::string base =
      "m = 2\nl = 1\n[leader]\nprofile = \"table\"\nfile = \"brake_15_to_5.csv\"\n"
      "[simulation]\nduration = 100\nstart = \"equilibrium\"\n";
  std::string unsafe = base, safe = base;
  for (int j = 0; j < 20; ++j) {
    const double tau = 0.3 + 0.015 * j;
    const double alpha_safe = 0.9 * design_sensitivity({tau, 15.0, 20.0, 2.0, 1.0, 1.0}).string_stable_max;
    unsafe += "[[vehicle]]\nalpha = 0.68\ntau = " + std::to_string(tau) + "\nheadway = 20\n";
    safe +=
        "[[vehicle]]\nalpha = " + std::to_string(alpha_safe) + "\ntau = " + std::to_string(tau) + "\nheadway = 20\n";
  }
  const Scenario su = parse_scenario(unsafe, "unsafe.toml", {}, CCFM_TEST_DATA_DIR);
  EXPECT_TRUE(analyze_linear(su.platoon, su.leader.final_speed()).string_stable);
  const OperatingRange ru = analyze_operating_range(su.platoon, su.leader);
  EXPECT_FALSE(ru.locally_stable);
  EXPECT_EQ(ru.worst_speed, 15.0);
  MetricsObserver mu(20, 0.01, 100, 10);
  EXPECT_EQ(simulate(su, mu).stop.cause, StopCause::Collision);

  const Scenario ss = parse_scenario(safe, "safe.toml", {}, CCFM_TEST_DATA_DIR);
  const OperatingRange rs = analyze_operating_range(ss.platoon, ss.leader);
  EXPECT_TRUE(rs.string_stable);
  MetricsObserver ms(20, 0.01, 100, 10);
  EXPECT_EQ(simulate(ss, ms).stop.cause, StopCause::Completed);
  // String stable: the braking disturbance does not grow down the platoon (the
  // headways shrink with the speed, as the continuum of equilibria says, but stay open).
  const auto& vs = ms.result().vehicles;
  for (std::size_t i = 1; i < vs.size(); ++i)
    EXPECT_LE(vs[i].peak_relative_speed, vs[i - 1].peak_relative_speed * (1 + 1e-3)) << i;
  for (const auto& v : vs) EXPECT_GT(v.min_headway, 0.0);
}

#include "ccfm/equilibrium.hpp"

TEST(ContinuumOfEquilibria, MZeroFinalHeadwaysFollowFromTheInvariant) {
  // m = 0, several l, a leader dipping from 10 to 6 m/s and back (smooth, so that
  // RK4 keeps its order; a speed step costs it first order at the jump), vehicle 2 perturbed in speed
  // and headway: the simulated final headways against u - kappa alpha G(h(t - tau)) = const.
  for (const char* l : {"0", "0.5", "1", "2"}) {
    const std::string toml =
        std::string("m = 0\nl = ") + l +
        "\nkappa = 1.1\n[leader]\nprofile = \"dip\"\nspeed = 10\ndepth = 4\ntime = 1\nduration = 5\n"
        "[[vehicle]]\nalpha = 0.3\ntau = 0.6\nheadway = 25\n"
        "[[vehicle]]\nalpha = 0.4\ntau = 0.4\nheadway = 20\n"
        "[[vehicle]]\nalpha = 0.35\ntau = 0\nheadway = 30\n"
        "[simulation]\nduration = 400\nstart = \"equilibrium\"\n"
        "[simulation.perturbation]\nvehicle = 2\nspeed = -0.8\nheadway = 3\n";
    Scenario s = parse_scenario(toml, "m0.toml");
    // alpha in these units scales with b^l: keep kappa alpha b^-l near 0.3 / s.
    const double scale = std::pow(22.0, std::stod(l));
    std::vector<Vehicle> vs;
    for (const auto& v : s.platoon.followers()) vs.emplace_back(v.alpha * scale, v.tau, v.headway);
    s.platoon = Platoon(0.0, s.platoon.l(), s.platoon.kappa(), vs);
    const auto predicted = invariant_final_headways(s);
    MetricsObserver m(3, 1e-9, s.simulation.duration, 10);
    ASSERT_EQ(simulate(s, m).stop.cause, StopCause::Completed) << l;
    for (std::size_t i = 0; i < 3; ++i) {
      ASSERT_TRUE(predicted[i].has_value()) << l;
      // RK4 at 0.01 s (global error ~1e-8 here, bench/accuracy_cost): the final headway to 1e-6 m.
      EXPECT_NEAR(m.result().vehicles[i].final_headway, *predicted[i], 1e-6) << "l = " << l << ", vehicle " << i + 1;
      EXPECT_LT(std::abs(m.result().vehicles[i].final_relative_speed), 1e-7);
    }
  }
  // m != 0: no invariant, no prediction.
  const auto none = invariant_final_headways(default_scenario());
  for (const auto& h : none) EXPECT_FALSE(h.has_value());
}
