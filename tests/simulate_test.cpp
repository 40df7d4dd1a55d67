// The simulator against theory: linear decay rates from Lambert W, the 1/e
// criterion, the stability boundary, string stability, and the stop events.
#include "ccfm/sim/simulate.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "ccfm/core/error.hpp"
#include "ccfm/linear/linear.hpp"
#include "ccfm/sim/metrics.hpp"
#include "ccfm/sim/output.hpp"
#include "sim_helpers.hpp"

using namespace ccfm;
using test::make_scenario;
using test::single_follower;
using test::Trace;
constexpr double kE = std::numbers::e;

namespace {
// Least-squares slope of log|v| over the local maxima of |v| in [t_from, t_to].
double envelope_decay_rate(const Trace& tr, std::size_t i, double t_from, double t_to) {
  std::vector<double> ts, ls;
  for (std::size_t k = 1; k + 1 < tr.t.size(); ++k) {
    if (tr.t[k] < t_from || tr.t[k] > t_to) continue;
    const double a = std::abs(tr.v(i, k - 1)), b = std::abs(tr.v(i, k)), c = std::abs(tr.v(i, k + 1));
    if (b > a && b >= c) {
      ts.push_back(tr.t[k]);
      ls.push_back(std::log(b));
    }
  }
  const double n = static_cast<double>(ts.size());
  double st = 0, sl = 0, stt = 0, stl = 0;
  for (std::size_t j = 0; j < ts.size(); ++j) st += ts[j], sl += ls[j], stt += ts[j] * ts[j], stl += ts[j] * ls[j];
  return -(n * stl - st * sl) / (n * stt - st * st);
}

// Decay rate of a monotone tail from two times.
double log_slope_rate(const Trace& tr, std::size_t i, double t1, double t2) {
  auto at = [&](double t) {
    std::size_t k = 0;
    while (tr.t[k] < t) ++k;
    return std::abs(tr.v(i, k));
  };
  return -std::log(at(t2) / at(t1)) / (t2 - t1);
}

std::size_t sign_changes(const Trace& tr, std::size_t i, double t_from) {
  std::size_t n = 0;
  for (std::size_t k = 1; k < tr.t.size(); ++k)
    if (tr.t[k] > t_from && tr.v(i, k) * tr.v(i, k - 1) < 0) ++n;
  return n;
}
}  // namespace

TEST(Simulate, NonOscillatoryDecayRateMatchesLambertW) {
  // g tau = 0.2 < 1/e; beta* = alpha U^2 / b = 5 alpha. Perturbation 1e-4 m/s: linear regime.
  const double tau = 0.2, alpha = 0.2 / (5 * tau);
  const Scenario s = make_scenario(single_follower(alpha, tau, 2, 1, -1e-4, 12, 0.005));
  Trace tr(2);
  simulate(s, tr);
  const double expected = convergence_rate({5 * alpha, tau});
  EXPECT_NEAR(log_slope_rate(tr, 1, 6.0, 11.0), expected, 0.01 * expected);
  EXPECT_EQ(sign_changes(tr, 1, 5 * tau), 0u);  // monotone, as the 1/e criterion says
}

TEST(Simulate, OscillatoryDecayRateMatchesLambertW) {
  const double tau = 0.2, alpha = 1.0 / (5 * tau);  // g tau = 1: oscillatory, stable
  const Scenario s = make_scenario(single_follower(alpha, tau, 2, 1, -1e-4, 40, 0.005));
  Trace tr(2);
  simulate(s, tr);
  const double expected = convergence_rate({5 * alpha, tau});
  EXPECT_NEAR(envelope_decay_rate(tr, 1, 3.0, 35.0), expected, 0.01 * expected);
  EXPECT_GT(sign_changes(tr, 1, 5 * tau), 10u);
}

TEST(Simulate, JustAboveOneOverEOscillates) {
  const double tau = 0.4;
  for (double gt : {0.3, 0.45}) {
    const Scenario s = make_scenario(single_follower(gt / (5 * tau), tau, 2, 1, -1e-3, 60, 0.01));
    Trace tr(2);
    simulate(s, tr);
    if (gt < 1 / kE)
      EXPECT_EQ(sign_changes(tr, 1, 5 * tau), 0u);
    else
      EXPECT_GT(sign_changes(tr, 1, 5 * tau), 3u);
  }
}

// Non-oscillatory (beta* tau <= 1/e) means more than a real rightmost root:
// the fundamental solution of y' = -beta* y(t - tau) is then nonnegative, so
// each vehicle's speed is its predecessor's through a nonnegative kernel. A
// monotone leader therefore leaves every relative speed of one sign; the
// paper's leader (10 -> 0 m/s at t = 0, then a monotone recovery) gives each
// vehicle exactly one sign change, when the recovery reaches it.
TEST(Simulate, NonOscillatoryRelativeSpeedsChangeSignOnlyWithTheLeader) {
  const double tau = 1.0 / (3 * kE * 3.5);  // the paper's tau*/3 for vehicle 3; beta* tau <= 0.14 for all four
  std::vector<Override> over{{"simulation.duration", "40"}};
  for (int i = 1; i <= 4; ++i) over.push_back({"vehicle." + std::to_string(i) + ".tau", std::to_string(tau)});
  Trace paper(5);
  simulate(default_scenario(over), paper);
  for (std::size_t i = 1; i <= 4; ++i) EXPECT_EQ(sign_changes(paper, i, 0.0), 1u) << "vehicle " << i;

  over.insert(over.end(), {{"leader.profile", "step"},
                           {"leader.initial_speed", "10"},
                           {"leader.speed", "9"},
                           {"leader.time", "1.013"},
                           {"simulation.start", "equilibrium"}});
  Trace step(5);
  simulate(default_scenario(over), step);
  for (std::size_t i = 1; i <= 4; ++i) {
    EXPECT_EQ(sign_changes(step, i, 0.0), 0u) << "vehicle " << i;
    EXPECT_LT(step.v(i, step.t.size() / 2), 0.0) << "vehicle " << i;  // it did feel the step
  }
  // The same step at 3 tau* (beta* tau up to 1.26 > 1/e) rings.
  for (int i = 1; i <= 4; ++i) over[static_cast<std::size_t>(i)].value = std::to_string(9 * tau);
  Trace ring(5);
  simulate(default_scenario(over), ring);
  EXPECT_GE(sign_changes(ring, 3, 0.0), 4u);
}

TEST(Simulate, HeterogeneousPlatoonStableBelowKappaCrGrowingAbove) {
  // The paper's platoon with vehicle 3 critical (kappa_cr = 1), constant leader,
  // vehicle 3 kicked by 1e-3 m/s.
  for (double kappa : {0.95, 1.05}) {
    std::string toml = default_scenario_toml();
    // Drop the profile and its rate: a leader at constant speed.
    const auto from = toml.find("profile = \"exponential\""), to = toml.find("rate = 10.0\n", from) + 12;
    toml.erase(from, to - from);
    const Scenario s = parse_scenario(toml, "<test>",
                                      {{"kappa", std::to_string(kappa)},
                                       {"simulation.start", "equilibrium"},
                                       {"simulation.duration", "60"},
                                       {"simulation.perturbation.vehicle", "3"},
                                       {"simulation.perturbation.speed", "-1e-3"}});
    ASSERT_EQ(s.leader.name(), "constant");
    Trace tr(5);
    simulate(s, tr);
    auto amp = [&](double a, double b) {
      double m = 0;
      for (std::size_t k = 0; k < tr.t.size(); ++k)
        if (tr.t[k] >= a && tr.t[k] <= b) m = std::max(m, std::abs(tr.v(3, k)));
      return m;
    };
    const double early = amp(5, 15), late = amp(45, 55);
    const double eta = (rightmost_root({kappa * 3.5, std::numbers::pi / 7}).real());
    // Growth (or decay) at the rightmost root's rate, within 5% over 40 s.
    EXPECT_NEAR(std::log(late / early) / 40.0, eta, 0.05 * std::abs(eta)) << kappa;
    if (kappa < 1)
      EXPECT_LT(late, early);
    else
      EXPECT_GT(late, early);
  }
}

TEST(Simulate, StringUnstablePlatoonAmplifiesALeaderDip) {
  // m = l = 0: the model is linear, a = alpha (u_{i-1} - u_i)(t - tau).
  for (double gt : {0.3, 0.75}) {
    const std::string toml =
        "m = 0\nl = 0\n[leader]\nspeed = 10.0\nprofile = \"dip\"\ndepth = 1.0\ntime = 1.0\n"
        "duration = 4.0\n[[vehicle]]\ncount = 20\nalpha = " +
        std::to_string(gt / 0.5) + "\ntau = 0.5\nheadway = 30\n[simulation]\nduration = 150\nstart = \"cruise\"\n";
    Trace tr(21);
    simulate(make_scenario(toml), tr);
    auto dip = [&](std::size_t i) {
      double m = 0;
      for (double u : tr.u[i]) m = std::max(m, 10.0 - u);
      return m;
    };
    if (gt <= 0.5) {
      for (std::size_t i = 1; i <= 20; ++i) EXPECT_LE(dip(i), dip(i - 1) * (1 + 1e-9)) << i;
    } else {
      EXPECT_GT(dip(20), 1.5 * dip(0));
      EXPECT_GT(dip(10), dip(5));
    }
  }
}

TEST(Simulate, CollisionStopsAndKeepsOutput) {
  // No repulsion (l = 0) and a leader that stops dead at t = 1: the follower runs into it.
  const std::string toml =
      "m = 0\nl = 0\n[leader]\nspeed = 0.5\nprofile = \"step\"\ninitial_speed = 10\ntime = 1\n"
      "[[vehicle]]\nalpha = 0.2\ntau = 1.0\nheadway = 10\n[simulation]\nduration = 60\n"
      "start = \"equilibrium\"\n";
  const auto dir = std::filesystem::temp_directory_path() / "ccfm_collision_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  SimulationResult r;
  {
    TrajectoryCsvWriter csv(dir / "trajectory.csv", 0.1);
    r = simulate(make_scenario(toml), csv);
    csv.commit();
  }
  EXPECT_EQ(r.stop.cause, StopCause::Collision);
  EXPECT_EQ(r.stop.vehicle, 1u);
  EXPECT_GT(r.stop.time, 1.0);
  EXPECT_LT(r.stop.time, 60.0);
  EXPECT_NE(r.stop.message.find("headway reached zero"), std::string::npos);
  // The file holds every sample up to the stop.
  std::ifstream in(dir / "trajectory.csv");
  std::string line, last;
  std::size_t rows = 0;
  while (std::getline(in, line)) last = line, ++rows;
  EXPECT_EQ(rows, 1 + 2 * (static_cast<std::size_t>(std::floor(r.final_time / 0.1 + 1e-9)) + 1));
  std::filesystem::remove_all(dir);
}

TEST(Simulate, NegativeSpeedStopsWhereThePowerIsUndefined) {
  // m = 0.5: a follower that undershoots below zero speed has no defined u^m.
  const std::string toml =
      "m = 0.5\nl = 0\n[leader]\nspeed = 0.2\nprofile = \"step\"\ninitial_speed = 10\ntime = 0.5\n"
      "[[vehicle]]\nalpha = 1.2\ntau = 0.6\nheadway = 1000\n[simulation]\nduration = 60\n";
  Trace tr(2);
  const SimulationResult r = simulate(make_scenario(toml), tr);
  EXPECT_EQ(r.stop.cause, StopCause::NegativeSpeed) << r.stop.message;
  EXPECT_NE(r.stop.message.find("u^m is undefined"), std::string::npos);
  for (double u : tr.u[1]) EXPECT_TRUE(std::isfinite(u));
}

TEST(Simulate, NonFiniteStops) {
  // m = -2 at rest: u^m is infinite at u = 0, so the first acceleration is 0 * inf.
  const Scenario s = parse_scenario(
      "m = -2\nl = 1\n[leader]\nspeed = 10\n[[vehicle]]\nalpha = 0.5\ntau = 0.5\n"
      "headway = 20\n[simulation]\nstart = \"rest\"\nduration = 10\n",
      "<test>");
  Trace tr(2);
  const SimulationResult r = simulate(s, tr);
  EXPECT_EQ(r.stop.cause, StopCause::NonFinite);
  EXPECT_EQ(r.stop.vehicle, 1u);
  EXPECT_NE(r.stop.message.find("no longer finite"), std::string::npos);
}

TEST(Simulate, HistoryMemoryIsBoundedByTheLongestDelay) {
  const Scenario s = default_scenario({{"simulation.duration", "200"}});
  Trace tr(5);
  const SimulationResult r = simulate(s, tr);
  // 20000 grid steps, some cut where the leader's jump at t = 0 reaches a
  // vehicle (sums of up to four of the four delays: at most 4 + 10 + 20 + 35),
  // plus one row for the jump itself; those cuts also bound the extra rows.
  EXPECT_GT(r.steps, 20000u);
  EXPECT_LE(r.steps, 20000u + 69u);
  EXPECT_LE(r.history_rows, static_cast<std::size_t>(0.5 / 0.01) + 8 + 69);
}

TEST(Simulate, InvalidSettingsNameTheField) {
  try {
    simulate(make_scenario(single_follower(0.7, 0.3, 2, 1, 0, 10, 0.5)), *std::make_unique<Trace>(2));
    FAIL();
  } catch (const ValidationError& e) {
    EXPECT_EQ(e.field(), "simulation.step");
    EXPECT_NE(std::string(e.what()).find("smallest positive delay"), std::string::npos);
  }
  // Euler and adaptive accept it (Euler rounds the delay; adaptive limits its own step).
  Trace tr(2);
  EXPECT_NO_THROW(simulate(make_scenario(single_follower(0.07, 0.3, 2, 1, 0, 1, 0.5, "euler")), tr));
}

TEST(Simulate, ZeroSpeedFollowersAreWarnedAbout) {
  const Scenario s = default_scenario({{"simulation.start", "equilibrium"}});  // leader starts from rest
  const auto w = simulation_warnings(s);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("never accelerates"), std::string::npos);
  EXPECT_TRUE(simulation_warnings(default_scenario()).empty());
}

TEST(Simulate, InterruptedRunLeavesNoFile) {
  const auto dir = std::filesystem::temp_directory_path() / "ccfm_interrupt_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::atomic<bool> cancel{true};
  {
    TrajectoryCsvWriter csv(dir / "trajectory.csv", 0.1);
    const SimulationResult r = simulate(default_scenario(), csv, &cancel);
    EXPECT_EQ(r.stop.cause, StopCause::Interrupted);
  }  // not committed
  EXPECT_TRUE(std::filesystem::is_empty(dir));
  std::filesystem::remove_all(dir);
}

TEST(Simulate, MetricsSettlingAndWindow) {
  const Scenario s = make_scenario(single_follower(0.07, 0.3, 2, 1, -0.5, 40, 0.01));
  MetricsObserver m(1, 0.01, 40, 5);
  Trace tr(2);
  ObserverList both({&m, &tr});
  simulate(s, both);
  const VehicleMetrics& v = m.result().vehicles[0];
  ASSERT_TRUE(v.settling_time);
  // Independent: the last sample outside the band, from the trace.
  double last = 0;
  for (std::size_t k = 0; k < tr.t.size(); ++k)
    if (std::abs(tr.v(1, k)) > 0.01) last = tr.t[k];
  EXPECT_DOUBLE_EQ(*v.settling_time, last);
  EXPECT_NEAR(v.peak_relative_speed, 0.5, 1e-12);
  ASSERT_TRUE(v.window_amplitude);
  EXPECT_LT(*v.window_amplitude, 0.01);
  EXPECT_EQ(m.result().platoon_settling_time, v.settling_time);
}
