#include "ccfm/linear/design.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "ccfm/core/error.hpp"
#include "ccfm/linear/linear.hpp"

using namespace ccfm;

// Each range's edge, fed back through the linear analysis, lands on its regime boundary.
TEST(Design, RangesAreTheRegimeBoundaries) {
  const DesignQuery q{0.45, 10.0, 20.0, 2.0, 1.0};
  const SensitivityRanges r = design_sensitivity(q);
  auto regime = [&](double alpha) {
    const Platoon p(q.m, q.l, 1.0, {Vehicle(alpha, q.tau, q.headway)});
    return analyze_linear(p, q.speed).vehicles[0].regime;
  };
  EXPECT_EQ(regime(r.non_oscillatory_max * (1 - 1e-9)), Regime::NonOscillatory);
  EXPECT_EQ(regime(r.non_oscillatory_max * (1 + 1e-9)), Regime::OscillatoryStringStable);
  EXPECT_EQ(regime(r.string_stable_max * (1 - 1e-9)), Regime::OscillatoryStringStable);
  EXPECT_EQ(regime(r.string_stable_max * (1 + 1e-9)), Regime::OscillatoryStringUnstable);
  EXPECT_EQ(regime(r.stable_max * (1 - 1e-9)), Regime::OscillatoryStringUnstable);
  EXPECT_EQ(regime(r.stable_max * (1 + 1e-9)), Regime::Unstable);
  // The fastest alpha beats its neighbours (scan), and its rate is 1/tau.
  const auto rate = [&](double alpha) { return convergence_rate({alpha * 5.0, q.tau}); };
  EXPECT_GT(rate(r.fastest_alpha), rate(r.fastest_alpha * 0.99));
  EXPECT_GT(rate(r.fastest_alpha), rate(r.fastest_alpha * 1.01));
  EXPECT_NEAR(r.fastest_rate, 1 / q.tau, 1e-6);
}

TEST(Design, RejectsBadInputNamingTheField) {
  try {
    design_sensitivity({0.0, 10, 20, 2, 1});
    FAIL();
  } catch (const ValidationError& e) {
    EXPECT_EQ(e.field(), "tau");
    EXPECT_STREQ(e.what(), "tau = 0: must be in [1e-06, 1000]");
  }
  EXPECT_THROW(design_sensitivity({0.4, 10, 20, 3, 1}), ValidationError);  // m > 2
}
