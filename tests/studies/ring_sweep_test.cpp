// ccfm sweep on a ring road: each point's verdict is the closed loop's at its
// uniform flow, re-solved at the point (road.length is a key like any other).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "ccfm/core/parallel.hpp"
#include "ccfm/io/scenario.hpp"
#include "ccfm/model/laws/ovm.hpp"
#include "ccfm/studies/parameter_sweep.hpp"

using namespace ccfm;

// GHR with m = 0, l = 1 on a ring of N cars spaced b = L / N: beta* = kappa alpha / b,
// and the ring loses stability at beta* tau = x / (2 sin x), x = pi / N (docs/ring.md).
TEST(RingSweep, KappaAxisFlipsAtTheRingsClosedForm) {
  const Scenario base = parse_scenario(R"(m = 0
l = 1
[road]
kind = "ring"
length = 100
speed = 10
[[vehicle]]
count = 5
alpha = 1
tau = 0.5
)",
                                       "ring.toml");
  const double x = std::numbers::pi / 5, kappa_cr = x / (2 * std::sin(x)) * 20.0 / 0.5;
  ThreadExecutor ex(2);
  const auto rs = run_sweep(
      study_case(base),
      {parse_sweep_axis("kappa=" + std::to_string(0.98 * kappa_cr) + "," + std::to_string(1.02 * kappa_cr))}, {}, ex);
  ASSERT_EQ(rs.size(), 2u);
  EXPECT_TRUE(*rs[0].locally_stable);
  EXPECT_FALSE(*rs[1].locally_stable);
  EXPECT_EQ(*rs[1].regime, "unstable");
  EXPECT_FALSE(rs[0].string_stable.has_value());  // a ring has no leader to amplify
  EXPECT_NEAR(*rs[0].worst_spacing, 20.0, 1e-12);
}

// Delay-free OVM: stable iff V'(L/N) < alpha / (1 + cos(2 pi / N)); a longer ring
// moves the spacing off V's steepest point and the flow turns stable.
TEST(RingSweep, LengthAxisReSolvesTheFlow) {
  const Scenario base = parse_scenario(R"([model]
law = "ovm"
[road]
kind = "ring"
length = 100
[[vehicle]]
count = 10
alpha = 2
v_max = 16
s_c = 10
w = 4
tau = 0
)",
                                       "ovm.toml");
  ThreadExecutor ex(2);
  const auto rs = run_sweep(study_case(base), {parse_sweep_axis("road.length=100:200:11")}, {}, ex);
  ASSERT_EQ(rs.size(), 11u);
  int stable = 0;  // the axis crosses the condition: both verdicts occur
  for (std::size_t j = 0; j < rs.size(); ++j) {
    ASSERT_EQ(rs[j].status, "ok") << rs[j].message;
    stable += *rs[j].locally_stable;
    const double s = (100.0 + 10.0 * static_cast<double>(j)) / 10.0, c = 1 / std::cosh((s - 10) / 4);
    const double Vp = 16.0 / 8.0 * c * c, bound = 2.0 / (1 + std::cos(2 * std::numbers::pi / 10));
    EXPECT_NEAR(*rs[j].worst_spacing, s, 1e-9);
    EXPECT_NEAR(*rs[j].worst_speed, laws::bando_velocity(16.0, 10.0, 4.0, s), 1e-9);
    if (std::abs(Vp - bound) > 1e-6) {
      EXPECT_EQ(*rs[j].locally_stable, Vp < bound) << "s = " << s;
    }
  }
  EXPECT_GT(stable, 0);
  EXPECT_LT(stable, 11);
}

// `count` is a study's key too: the number of cars of a ring whose cars come
// from one [[vehicle]] table. GHR with m = l = 0 has beta* = kappa alpha at any
// spacing, and mode 1 of N cars loses stability at beta* tau = x / (2 sin x),
// x = pi / N, which falls with N: at beta* tau = 0.52 rings of up to 6 cars are
// stable (N = 6: 0.5236) and from 7 on unstable (N = 7: 0.5172).
TEST(RingSweep, CountAxisFlipsWhereTheModeOneThresholdFallsBelowTheGain) {
  const Scenario base = parse_scenario(R"(m = 0
l = 0
[road]
kind = "ring"
length = 100
speed = 10
[[vehicle]]
count = 5
alpha = 1.04
tau = 0.5
)",
                                       "ring.toml");
  ThreadExecutor ex(2);
  const auto rs = run_sweep(study_case(base), {parse_sweep_axis("count=3:12:10")}, {}, ex);
  ASSERT_EQ(rs.size(), 10u);
  for (std::size_t j = 0; j < rs.size(); ++j) {
    const std::size_t N = 3 + j;
    const double x = std::numbers::pi / static_cast<double>(N);
    ASSERT_EQ(rs[j].status, "ok") << rs[j].message;
    EXPECT_EQ(*rs[j].locally_stable, 0.52 < x / (2 * std::sin(x))) << "N = " << N;
    EXPECT_NEAR(*rs[j].worst_spacing, 100.0 / static_cast<double>(N), 1e-12);
  }
  // The scenario's one table's count; with two tables it would not say which.
  EXPECT_EQ(apply_overrides(base, {{"count", "30"}}).platoon.size(), 30u);
  const Scenario two = parse_scenario(R"(m = 0
l = 0
[road]
kind = "ring"
length = 100
speed = 10
[[vehicle]]
count = 5
alpha = 1
tau = 0.5
[[vehicle]]
alpha = 2
tau = 0.5
)",
                                      "two.toml");
  try {
    apply_overrides(two, {{"count", "30"}});
    ADD_FAILURE() << "count on two tables";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("this one has 2 (give each table its count in the file)"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(apply_overrides(base, {{"count", "2.5"}}), InputError);
}
