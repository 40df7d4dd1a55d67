// The sweep against independent routes: each point equals the analysis of the
// scenario parsed with the same --set texts, the fast override path equals the
// parser (values and errors), thread count and transport change nothing.
#include "ccfm/studies/parameter_sweep.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "ccfm/core/error.hpp"
#include "ccfm/io/report.hpp"
#include "ccfm/io/scenario.hpp"
#include "ccfm/linear/linear.hpp"
#include "ccfm/nonlinear/operating_range.hpp"
#include "ccfm/nonlinear/sweep.hpp"

using namespace ccfm;

namespace {
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST(ParameterSweep, AxesFromRangesListsAndLogSpacing) {
  const SweepAxis a = parse_sweep_axis("vehicle.3.tau=0.3:0.5:5");
  EXPECT_EQ(a.key, "vehicle.3.tau");
  EXPECT_EQ(a.values, (std::vector<std::string>{"0.3", "0.35", "0.4", "0.45", "0.5"}));
  const SweepAxis g = parse_sweep_axis("kappa=0.01:100:5", true);
  ASSERT_EQ(g.values.size(), 5u);
  for (std::size_t k = 0; k < 5; ++k)
    EXPECT_NEAR(std::stod(g.values[k]), std::pow(10.0, -2.0 + static_cast<double>(k)), 1e-12);
  EXPECT_EQ(parse_sweep_axis("simulation.method=rk4,euler").values, (std::vector<std::string>{"rk4", "euler"}));
  EXPECT_NE(error_of([] { parse_sweep_axis("kappa"); }).find("expected KEY=FROM:TO:COUNT"), std::string::npos);
  EXPECT_NE(error_of([] { parse_sweep_axis("kappa=2:1:3"); }).find("FROM must be <= TO"), std::string::npos);
  EXPECT_NE(error_of([] { parse_sweep_axis("kappa=0:1:3", true); }).find("must be > 0"), std::string::npos);
  EXPECT_NE(error_of([] { parse_sweep_axis("kappa=1,,2"); }).find("empty value"), std::string::npos);
}

TEST(ParameterSweep, GridIsRowMajorWithTheLastAxisFastest) {
  const std::vector<SweepAxis> axes{parse_sweep_axis("m=1,2"), parse_sweep_axis("l=a,b,c")};
  EXPECT_EQ(sweep_size(axes), 6u);
  EXPECT_EQ(sweep_point_values(axes, 0), (std::vector<std::string>{"1", "a"}));
  EXPECT_EQ(sweep_point_values(axes, 2), (std::vector<std::string>{"1", "c"}));
  EXPECT_EQ(sweep_point_values(axes, 4), (std::vector<std::string>{"2", "b"}));
  EXPECT_NE(error_of([] { sweep_size(std::vector<SweepAxis>(3, parse_sweep_axis("m=0:1:1000"))); }).find("1e7"),
            std::string::npos);
}

// The fast path (numbers on the platoon) against the parser with the same texts:
// the same platoon bit for bit, and the same message for a refused value.
TEST(ParameterSweep, FastOverridesEqualTheParser) {
  const Scenario base = default_scenario({{"vehicle.2.actuator_lag", "0.1"}});
  const std::vector<std::vector<Override>> cases{
      {{"vehicle.3.tau", "0.41"}},
      {{"vehicle.*.alpha", "0.33"}, {"l", "1.1"}},
      {{"m", "1.5"}, {"kappa", "0.9"}, {"vehicle.1.headway", "25"}},
      {{"vehicle.4.actuator_lag", "0.25"}, {"vehicle.2.actuator_lag", "0"}},
  };
  for (const auto& ov : cases) {
    const Scenario fast = apply_overrides(base, ov);
    std::vector<Override> all{{"vehicle.2.actuator_lag", "0.1"}};
    all.insert(all.end(), ov.begin(), ov.end());
    const Scenario parsed = default_scenario(all);
    EXPECT_EQ(fast.platoon.followers(), parsed.platoon.followers());
    EXPECT_EQ(fast.platoon.m(), parsed.platoon.m());
    EXPECT_EQ(fast.platoon.l(), parsed.platoon.l());
    EXPECT_EQ(fast.platoon.kappa(), parsed.platoon.kappa());
    EXPECT_EQ(to_toml(fast), to_toml(parsed));
  }
  for (const Override& bad : std::vector<Override>{{"vehicle.3.alpha", "-1"},
                                                   {"vehicle.*.tau", "2000"},
                                                   {"vehicle.2.actuator_lag", "-0.5"},
                                                   {"m", "3"},
                                                   {"kappa", "0"},
                                                   {"l", "11"}}) {
    const std::string fast = error_of([&] { apply_overrides(base, {bad}); });
    const std::string parsed = error_of([&] { default_scenario({{"vehicle.2.actuator_lag", "0.1"}, bad}); });
    EXPECT_EQ(fast, parsed) << bad.key;
    EXPECT_NE(fast, "no error");
  }
  // Keys beyond the fast path go through the parser.
  const Scenario s = apply_overrides(base, {{"leader.speed", "12"}, {"simulation.method", "euler"}});
  EXPECT_EQ(s.leader.final_speed(), 12.0);
  EXPECT_EQ(s.simulation.method, Method::Euler);
  EXPECT_EQ(s.platoon.follower(2).actuator_lag, 0.1);
}

// Each point's analysis against analyze_linear of the scenario parsed with the
// point's --set texts (the library's one analysis, reached another way).
TEST(ParameterSweep, EachPointIsTheAnalysisOfItsScenario) {
  const Scenario base = default_scenario();
  const std::vector<SweepAxis> axes{parse_sweep_axis("vehicle.3.tau=0.2:0.5:4"), parse_sweep_axis("l=0.8,1,1.3"),
                                    parse_sweep_axis("vehicle.*.actuator_lag=0,0.05")};
  ThreadExecutor ex(2);
  const auto rs = run_sweep(study_case(base), axes, {}, ex);
  ASSERT_EQ(rs.size(), 24u);
  for (std::size_t j = 0; j < rs.size(); ++j) {
    const auto v = sweep_point_values(axes, j);
    const Scenario s = default_scenario({{axes[0].key, v[0]}, {axes[1].key, v[1]}, {axes[2].key, v[2]}});
    const PlatoonLinear lin = analyze_linear(s.platoon, s.leader.final_speed());
    const SweepResult& r = rs[j];
    ASSERT_EQ(r.status, "ok");
    EXPECT_EQ(*r.locally_stable, lin.locally_stable);
    EXPECT_EQ(*r.string_stable, lin.string_stable);
    EXPECT_EQ(*r.non_oscillatory, lin.non_oscillatory);
    EXPECT_EQ(*r.convergence_rate, lin.convergence_rate);
    EXPECT_EQ(*r.critical_vehicle, lin.critical_vehicle);
    double bt = 0;
    Regime worst = Regime::NonOscillatory;
    for (const auto& x : lin.vehicles) bt = std::max(bt, x.beta_tau), worst = std::max(worst, x.regime);
    EXPECT_EQ(*r.beta_tau_max, bt);
    EXPECT_EQ(*r.regime, describe(worst));
    EXPECT_EQ(r.peak_gain.has_value(), lin.locally_stable);
  }
}

TEST(ParameterSweep, InvalidPointsAreRowsAndThreadsChangeNothing) {
  const Scenario base = default_scenario({{"simulation.duration", "20"}});
  const std::vector<SweepAxis> axes{parse_sweep_axis("vehicle.2.alpha=-1,0.4,0.6"),
                                    parse_sweep_axis("vehicle.1.tau=0.2:0.6:3")};
  ThreadExecutor one(1), two(2);
  const auto a = run_sweep(study_case(base), axes, {true}, one), b = run_sweep(study_case(base), axes, {true}, two);
  ASSERT_EQ(a.size(), 9u);
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_EQ(a[j].status, "invalid");
    EXPECT_EQ(a[j].message, "--set: vehicle.2.alpha = -1: must be in [1e-06, 1e+06]");
    EXPECT_FALSE(a[j].regime);
  }
  for (std::size_t j = 3; j < 9; ++j) {
    EXPECT_EQ(a[j].status, "completed");
    EXPECT_TRUE(a[j].peak_relative_speed && a[j].final_headway);
  }
  for (std::size_t j = 0; j < 9; ++j) EXPECT_EQ(sweep_result_text(a[j]), sweep_result_text(b[j])) << j;
  EXPECT_EQ(sweep_csv(axes, {true}, a), sweep_csv(axes, {true}, b));
}

// What crosses between MPI ranks: decode(encode(r)) is r, to the last bit.
TEST(ParameterSweep, ResultTextRoundTripsExactly) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 200; ++k) {
    SweepResult r;
    r.status = k % 3 ? "ok" : "collision";
    r.message = k % 5 ? "" : "t = 1 s, vehicle 2: \"quoted\", commas";
    if (k % 4) {
      r.regime = "stable, oscillatory, string stable";
      r.beta_tau_max = std::ldexp(u(rng), static_cast<int>(k) - 100);
      r.locally_stable = k % 2;
      r.non_oscillatory = false;
      r.string_stable = true;
      r.convergence_rate = u(rng) / 3;
      r.critical_vehicle = static_cast<std::size_t>(k);
      if (k % 7) r.peak_gain = 1 + u(rng);
      r.settling_time = 0.1 * k;
      r.final_headway = 20 + u(rng);
    }
    EXPECT_EQ(sweep_result_text(sweep_result_from_text(sweep_result_text(r))), sweep_result_text(r));
    const SweepResult d = sweep_result_from_text(sweep_result_text(r));
    EXPECT_EQ(d.beta_tau_max, r.beta_tau_max);
    EXPECT_EQ(d.convergence_rate, r.convergence_rate);
    EXPECT_EQ(d.peak_gain, r.peak_gain);
    EXPECT_EQ(d.final_headway, r.final_headway);
    EXPECT_EQ(d.worst_speed, r.worst_speed);
    EXPECT_EQ(d.worst_spacing, r.worst_spacing);
    EXPECT_EQ(d.needs_simulation, r.needs_simulation);
    EXPECT_EQ(d.message, r.message);
  }
}

TEST(ParameterSweep, CsvQuotesAndJsonTypes) {
  const Scenario base = default_scenario();
  const std::vector<SweepAxis> axes{parse_sweep_axis("l=1,x,1.2")};
  ThreadExecutor ex(1);
  const auto rs = run_sweep(study_case(base), axes, {}, ex);
  const std::string csv = sweep_csv(axes, {}, rs);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "l,status,message,regime,beta_tau_max,locally_stable,non_oscillatory,string_stable,convergence_rate,"
            "critical_vehicle,peak_gain,worst_speed,worst_spacing,needs_simulation");
  EXPECT_NE(csv.find("\n1,ok,,on the Hopf boundary,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\n1.2,ok,,\"stable, oscillatory, string unstable\","), std::string::npos) << csv;
  EXPECT_NE(csv.find("\nx,invalid,--set: l = x: must be a number,"), std::string::npos) << csv;
  const nlohmann::json doc = nlohmann::json::parse(sweep_json(base, axes, {}, rs));
  EXPECT_EQ(doc["points"][0]["l"], 1.0);
  EXPECT_EQ(doc["points"][1]["l"], "x");
  EXPECT_TRUE(doc["points"][1]["regime"].is_null());
  EXPECT_EQ(doc["axes"][0]["key"], "l");
  EXPECT_TRUE(doc.contains("provenance"));
}

TEST(ParameterSweep, BifurcationPointTextRoundTripsExactly) {
  BifurcationPoint p;
  p.kappa = 1.0 / 3;
  p.peak_relative_speed = std::ldexp(0.7, -30);
  p.window_amplitude = 1e-300;
  p.final_headway = 20.000000000000004;
  p.headway_shift = -0.1;
  p.settled = true;
  p.duration = 1234.5;
  p.stop = StopCause::Collision;
  p.predicted_peak = 0.3;
  p.critical_peaks = {{3, 0.25}, {4, 1.0 / 7}};
  const BifurcationPoint q = bifurcation_point_from_text(bifurcation_point_text(p));
  EXPECT_EQ(bifurcation_point_text(q), bifurcation_point_text(p));
  EXPECT_EQ(q.kappa, p.kappa);
  EXPECT_EQ(q.window_amplitude, p.window_amplitude);
  EXPECT_EQ(q.stop, p.stop);
  EXPECT_FALSE(q.predicted_amplitude);
  EXPECT_EQ(q.critical_peaks, p.critical_peaks);
}

TEST(ParameterSweep, VerdictsAreOverTheRunNotAtTheNominalPoint) {
  // Issue 30: brake6's points were labelled string stable at the nominal 28 m while
  // their runs collided. Each row's verdicts are the operating range's (the spacings
  // the m = 0 invariant gives at 12 m/s), and say that a simulation is needed.
  const Scenario base = load_scenario(CCFM_TEST_DATA_DIR "/brake6.toml");
  const std::vector<SweepAxis> axes{parse_sweep_axis("vehicle.*.alpha=10,14")};
  ThreadExecutor ex(1);
  SweepOptions opt;
  opt.simulate = true;
  const auto rs = run_sweep(study_case(base), axes, opt, ex);
  ASSERT_EQ(rs.size(), 2u);
  for (std::size_t j = 0; j < 2; ++j) {
    const Scenario s = apply_overrides(base, {{"vehicle.*.alpha", j == 0 ? "10" : "14"}});
    const OperatingRange r = analyze_operating_range(s);
    EXPECT_EQ(*rs[j].string_stable, r.string_stable) << j;
    EXPECT_EQ(*rs[j].locally_stable, r.locally_stable) << j;
    EXPECT_EQ(*rs[j].needs_simulation, r.needs_simulation) << j;
    EXPECT_EQ(*rs[j].worst_spacing, r.worst_spacing) << j;
    EXPECT_NEAR(*rs[j].beta_tau_max, r.worst_beta_tau, 1e-15) << j;
    // A run that collided is never a row that called itself safe.
    if (rs[j].status == "collision") {
      EXPECT_TRUE(!*rs[j].string_stable || *rs[j].needs_simulation) << j;
    }
  }
  EXPECT_FALSE(*rs[1].string_stable);
  EXPECT_EQ(rs[1].status, "collision");
}
