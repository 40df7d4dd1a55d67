// The verdicts over the leader's speeds: the profile's range, the worst end of it,
// and a braking platoon that the final-speed analysis calls safe and that collides.
#include "ccfm/nonlinear/operating_range.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "ccfm/io/scenario.hpp"
#include "ccfm/linear/design.hpp"
#include "ccfm/linear/linear.hpp"
#include "ccfm/sim/metrics.hpp"
#include "ccfm/sim/simulate.hpp"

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

// A platoon behind a leader stepping between 6 and 14 m/s, from the equilibrium at its initial speed.
SimulationCase stepping(double m, double alpha, double from, double to) {
  return {Platoon(m, 1.0, 1.0, {Vehicle(alpha, 0.4, 20.0), Vehicle(alpha * 0.8, 0.5, 25.0)}),
          LeaderProfile(SpeedStep{to, from, 5}), SimulationSettings{}};
}

TEST(OperatingRange, VerdictHoldsOnlyIfItHoldsAtEveryEquilibriumOfTheRange) {
  // Checked at every speed of a grid over the range, not through the monotonicity the
  // implementation uses. For m = 0 (l = 1) at the spacing the invariant gives there,
  // written here in closed form: u - kappa alpha ln h = const, h(V) = b exp((V - u0) / (kappa alpha));
  // for m != 0 at the nominal spacings.
  for (double m : {-1.0, 0.0, 1.0, 2.0})
    for (double alpha : {0.05, 0.2, 0.5, 1.5, 6.0, 12.0})
      for (const auto& [from, to] : {std::pair{14.0, 6.0}, std::pair{6.0, 14.0}}) {
        const SimulationCase c = stepping(m, alpha, from, to);
        const OperatingRange r = analyze_operating_range(c);
        EXPECT_TRUE(r.transient);
        bool stable = true, string_stable = true, non_osc = true;
        double worst_bt = 0;
        for (int k = 0; k <= 100; ++k) {
          const double V = 6.0 + 8.0 * k / 100;
          Platoon p = c.platoon;
          if (m == 0) {
            std::vector<Vehicle> vs = p.followers();
            for (auto& v : vs) v.headway *= std::exp((V - from) / (p.kappa() * v.alpha));
            p = Platoon(m, p.l(), p.kappa(), vs);
          }
          const PlatoonLinear lin = analyze_linear(p, V);
          stable = stable && lin.locally_stable;
          string_stable = string_stable && lin.string_stable;
          non_osc = non_osc && lin.non_oscillatory;
          worst_bt = std::max(worst_bt, lin.vehicles[lin.critical_vehicle - 1].beta_tau);
        }
        const std::string at =
            "m " + std::to_string(m) + " alpha " + std::to_string(alpha) + " from " + std::to_string(from);
        EXPECT_EQ(r.locally_stable, stable) << at;
        EXPECT_EQ(r.string_stable, string_stable) << at;
        EXPECT_EQ(r.non_oscillatory, non_osc) << at;
        EXPECT_NEAR(r.worst_beta_tau, worst_bt, 1e-12 * worst_bt) << at;
        EXPECT_EQ(r.worst_speed, m > 0 ? 14.0 : 6.0) << at;
        EXPECT_EQ(r.basis, m == 0 ? SpacingBasis::Invariant : SpacingBasis::Nominal);
        // m != 0: the spacings drift with no invariant to say where: a simulation decides.
        if (m != 0) {
          EXPECT_TRUE(r.needs_simulation) << at;
        }
        if (m == 0) {
          const std::size_t c_i = r.critical_vehicle;
          const Vehicle& v = c.platoon.follower(c_i);
          EXPECT_NEAR(r.worst_spacing, v.headway * std::exp((6.0 - from) / v.alpha), 1e-12 * v.headway) << at;
          EXPECT_EQ(r.needs_simulation, !(stable && string_stable && non_osc)) << at;
        }
      }
  // Behind a constant leader from its equilibrium nothing moves: the nominal point, nothing to simulate.
  const OperatingRange still = analyze_operating_range(
      SimulationCase{Platoon(0.0, 1.0, 1.0, {Vehicle(5, 0.4, 20.0)}), LeaderProfile(ConstantSpeed{10}), {}});
  EXPECT_FALSE(still.transient);
  EXPECT_FALSE(still.needs_simulation);
  EXPECT_EQ(still.worst_spacing, 20.0);
  const OperatingRange rest = analyze_operating_range(SimulationCase{
      Platoon(-1.0, 1.0, 1.0, {Vehicle(0.5, 0.4, 20.0)}), LeaderProfile(ExponentialApproach{10, 1}), {}});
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
  const OperatingRange ru = analyze_operating_range(su);
  EXPECT_FALSE(ru.locally_stable);
  EXPECT_EQ(ru.worst_speed, 15.0);
  MetricsObserver mu(20, 0.01, 100, 10);
  EXPECT_EQ(simulate(su, mu).stop.cause, StopCause::Collision);

  const Scenario ss = parse_scenario(safe, "safe.toml", {}, CCFM_TEST_DATA_DIR);
  const OperatingRange rs = analyze_operating_range(ss);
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

#include "ccfm/sim/equilibrium.hpp"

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

namespace {
Scenario brake_scenario(double m, const std::vector<std::pair<double, double>>& alpha_tau, double alpha_scale = 1.0) {
  std::string toml = "m = " + std::to_string(m) +
                     "\nl = 1.0\n[leader]\nspeed = 12.0\nprofile = \"table\"\nfile = \"tables/brake_22_to_12.csv\"\n";
  for (const auto& [alpha, tau] : alpha_tau)
    toml += "[[vehicle]]\nalpha = " + std::to_string(alpha * alpha_scale) + "\ntau = " + std::to_string(tau) +
            "\nheadway = 28.0\n";
  toml += "[simulation]\nduration = 120.0\n";
  return parse_scenario(toml, "brake.toml", {}, CCFM_TEST_DATA_DIR);
}
const std::vector<std::pair<double, double>> kBrake6{{13, 0.7}, {15, 0.9}, {14, 1.1}, {16, 0.8}, {14, 1.0}, {15, 0.75}};
}  // namespace

TEST(OperatingRange, Brake6IsJudgedAtTheSpacingsItReaches) {
  // Issue 30's platoon (tests/data/brake6.toml): m = 0 behind a leader braking from 22
  // to 12 m/s. At the nominal 28 m one follower is string unstable; the followers
  // settle at 28 exp(-10 / alpha) = 12.9-14.4 m, where every one is, and the run collides.
  const Scenario s = load_scenario(CCFM_TEST_DATA_DIR "/brake6.toml");
  const PlatoonLinear nominal = analyze_linear(s.platoon, 12.0);
  EXPECT_TRUE(nominal.locally_stable);
  const OperatingRange r = analyze_operating_range(s, {.at_nominal = &nominal});
  EXPECT_EQ(r.worst_speed, 12.0);
  ASSERT_EQ(r.final_spacing.size(), 6u);
  for (std::size_t i = 0; i < 6; ++i) {
    const double h = 28.0 * std::exp(-10.0 / kBrake6[i].first);
    ASSERT_TRUE(r.final_spacing[i].has_value());
    EXPECT_NEAR(*r.final_spacing[i], h, 1e-12 * h) << i;
    EXPECT_NEAR(r.spacing_at_worst[i], h, 1e-12 * h) << i;
  }
  // kappa beta* tau there = alpha tau / h: vehicle 3's 14 * 1.1 / 13.74 = 1.121 is the largest.
  EXPECT_EQ(r.critical_vehicle, 3u);
  EXPECT_NEAR(r.worst_beta_tau, 14 * 1.1 / (28.0 * std::exp(-10.0 / 14)), 1e-12);
  EXPECT_TRUE(r.locally_stable);
  EXPECT_FALSE(r.string_stable);
  EXPECT_FALSE(r.non_oscillatory);
  // The verdicts cannot say whether a headway reaches zero: it does.
  EXPECT_TRUE(r.needs_simulation);
  MetricsObserver m(6, 0.01, 120, 10);
  const SimulationResult run = simulate(s, m);
  EXPECT_EQ(run.stop.cause, StopCause::Collision);
  EXPECT_EQ(run.stop.vehicle, 5u);

  // The same braking with followers tuned at the spacing they reach (alpha = |dU| = 10
  // keeps kappa beta* tau = alpha tau / (28 exp(-10/alpha)) at its least, 0.97 tau):
  // tau = 0.35 s is non-oscillatory and string stable there, and the run settles
  // at the invariant's spacings with nothing to simulate.
  const Scenario calm = brake_scenario(0.0, std::vector<std::pair<double, double>>(6, {10.0, 0.35}));
  const OperatingRange rc = analyze_operating_range(calm);
  EXPECT_TRUE(rc.string_stable && rc.non_oscillatory && rc.locally_stable);
  EXPECT_FALSE(rc.needs_simulation);
  MetricsObserver mc(6, 0.01, 120, 10);
  ASSERT_EQ(simulate(calm, mc).stop.cause, StopCause::Completed);
  for (std::size_t i = 0; i < 6; ++i) {
    // RK4 at 0.01 s after 100 s at rest relative to the leader: to 1e-6 m.
    EXPECT_NEAR(mc.result().vehicles[i].final_headway, 28.0 * std::exp(-1.0), 1e-6) << i;
    // Non-oscillatory at every equilibrium on the way: each spacing closes onto its
    // final value without undershooting it by more than the 1e-6 m of the integration.
    EXPECT_GE(mc.result().vehicles[i].min_headway, 28.0 * std::exp(-1.0) - 1e-6) << i;
  }
}

TEST(OperatingRange, MirroredMTwoBrakeSaysASimulationIsNeeded) {
  // The same platoon with m = 2, alpha scaled so that beta* at (22 m/s, 28 m) equals
  // the m = 0 one: the worst speed at the nominal spacings is the initial 22 m/s,
  // where the spacings are exact; below it they drift with no invariant to say
  // where, so the verdicts cannot decide what the run does, and the output says so.
  const Scenario s = brake_scenario(2.0, kBrake6, 1.0 / (22.0 * 22.0));
  const OperatingRange r = analyze_operating_range(s);
  EXPECT_EQ(r.worst_speed, 22.0);
  EXPECT_EQ(r.worst_spacing, 28.0);
  EXPECT_EQ(r.basis, SpacingBasis::Nominal);
  EXPECT_TRUE(r.final_spacing.empty());
  EXPECT_TRUE(r.needs_simulation);
  const PlatoonLinear at_start = analyze_linear(s.platoon, 22.0);
  EXPECT_EQ(r.string_stable, at_start.string_stable);
  // Why a simulation is needed: the run completes, but its followers end 8-10 m
  // apart, not at the nominal 28 m where the verdicts are (beta* there is 3-3.5
  // times the nominal one), so no linear statement at b describes where it ends.
  MetricsObserver m(6, 0.01, 120, 10);
  ASSERT_EQ(simulate(s, m).stop.cause, StopCause::Completed);
  for (const auto& v : m.result().vehicles) EXPECT_LT(v.final_headway, 0.5 * 28.0) << v.index;
}
