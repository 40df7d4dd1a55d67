// design --parameter for a law: the edges of each verdict's interval against
// the conditions derived without ccfm (the no-delay string-stability
// criteria, the delayed loop's closed-form tau_cr; tests/linear/law_analysis_test.cpp
// derives them).
#include "ccfm/linear/law_design.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "ccfm/core/error.hpp"
#include "ccfm/linear/law_linearisation.hpp"

using namespace ccfm;

namespace {
Platoon acc(const laws::Acc::Params& p, double tau, double U) {
  return Platoon(OtherLaw{LawFollowers<laws::Acc>{{}, {p}}}, 1.0, {Vehicle(1.0, tau, p.s0 + p.time_headway * U)});
}
}  // namespace

// No delay: string stable iff k1 h^2 + 2 k2 h >= 2, i.e. k2 >= (2 - k1 h^2) / (2 h).
TEST(LawDesign, AccK2EdgeIsTheNoDelayCriterion) {
  const laws::Acc::Params p{0.2, 0.5, 3, 1.3};
  const ParameterDesign d = design_parameter(acc(p, 0.0, 20), 1, "k2", 20, 0.05, 2.0);
  ASSERT_EQ(d.string_stable.size(), 1u);
  const double edge = (2 - p.k1 * p.time_headway * p.time_headway) / (2 * p.time_headway);
  EXPECT_NEAR(d.string_stable[0].first, edge, 1e-8);
  EXPECT_EQ(d.string_stable[0].second, 2.0);
  EXPECT_EQ(d.locally_stable, (std::vector<std::pair<double, double>>{{0.05, 2.0}}));
  EXPECT_EQ(d.value, 0.5);
  EXPECT_EQ(d.unit, "1/s");
}

// With the delay as the parameter, the stable interval ends at
// tau_cr = atan2(a w^3, b w^2) / w, w^2 = (a^2 + sqrt(a^4 + 4 b^2)) / 2, a = k1 h + k2, b = k1.
TEST(LawDesign, AccDelayIsStableUpToTheClosedFormCriticalDelay) {
  const laws::Acc::Params p{0.25, 0.4, 4, 1.2};
  const ParameterDesign d = design_parameter(acc(p, 0.4, 24), 1, "tau", 24, 0.0, 3.0);
  const double a = p.k1 * p.time_headway + p.k2, b = p.k1;
  const double w = std::sqrt((a * a + std::sqrt(a * a * a * a + 4 * b * b)) / 2);
  const double tc = std::atan2(a * w * w * w, b * w * w) / w;
  ASSERT_EQ(d.locally_stable.size(), 1u);
  EXPECT_EQ(d.locally_stable[0].first, 0.0);
  EXPECT_NEAR(d.locally_stable[0].second, tc, 1e-8);
  // The verdicts nest: string stable and non-oscillatory only where stable.
  for (const auto& [x0, x1] : d.string_stable) EXPECT_LE(x1, tc + 1e-8);
  // The fastest delay is not 0 here (an underdamped loop settles faster with some delay): no
  // delay in a dense scan does better than it.
  ASSERT_TRUE(d.fastest && d.fastest_rate);
  EXPECT_GT(*d.fastest, 0.1);
  double best = 0;
  for (int k = 0; k <= 150; ++k) {  // 0.02 s apart: the rate varies by ~1e-3 between them
    const double tau = 0.02 * k;
    if (tau >= tc) break;
    best = std::max(best, analyze_loop(follower_loops(acc(p, tau, 24), 24).front()).convergence_rate);
  }
  EXPECT_GE(*d.fastest_rate, best - 1e-9);
  EXPECT_NEAR(analyze_loop(follower_loops(acc(p, *d.fastest, 24), 24).front()).convergence_rate, *d.fastest_rate,
              1e-12);
}

// OVM without delay: string stable iff V'(s*) <= alpha / 2: alpha >= 2 V'.
TEST(LawDesign, OvmAlphaEdgeIsBandosCriterion) {
  const laws::Ovm::Params p{1.0, 30, 25, 10};
  const double U = 15, s = laws::Ovm{}.equilibrium(p, U).spacing, c = std::cosh((s - p.s_c) / p.w);
  const double slope = p.v_max / (2 * p.w * c * c);
  const Platoon pl(OtherLaw{LawFollowers<laws::Ovm>{{}, {p}}}, 1.0, {Vehicle(1.0, 0.0, s)});
  const ParameterDesign d = design_parameter(pl, 1, "alpha", U, 0.5, 10);
  ASSERT_EQ(d.string_stable.size(), 1u);
  EXPECT_NEAR(d.string_stable[0].first, 2 * slope, 1e-8);
  EXPECT_EQ(d.string_stable[0].second, 10.0);
}

TEST(LawDesign, BadQueriesAreNamed) {
  const Platoon p = acc({0.2, 0.5, 3, 1.3}, 0.2, 20);
  EXPECT_THROW(design_parameter(p, 1, "alpha", 20, 0.1, 1), ValidationError);
  EXPECT_THROW(design_parameter(p, 1, "k1", 20, -1, 1), ValidationError);  // k1 > 0
  EXPECT_THROW(design_parameter(p, 1, "k1", 20, 1, 0.5), ValidationError);
  EXPECT_THROW(design_parameter(Platoon(2, 1, 1, {Vehicle(0.5, 0.3, 20)}), 1, "alpha", 10, 0.1, 1), ValidationError);
  const auto [lo, hi] = default_design_range(p, 1, "k2");
  EXPECT_DOUBLE_EQ(lo, 0.125);
  EXPECT_DOUBLE_EQ(hi, 2.0);
}
