// The Hopf analysis under laws other than GHR (analyze_law_boundary) against
// routes that do not use the normal form: the crossing's speed Re dlambda/dkappa
// against a central difference of the spectrum engine's rightmost root, and the
// limit cycle's amplitude against direct simulation (bifurcation_sweep).
#include <gtest/gtest.h>

#include <cmath>

#include "ccfm/core/error.hpp"
#include "ccfm/io/scenario.hpp"
#include "ccfm/linear/law_analysis.hpp"
#include "ccfm/nonlinear/boundary.hpp"
#include "ccfm/nonlinear/sweep.hpp"

using namespace ccfm;

namespace {
const std::string kIdm = R"([model]
law = "idm"
[leader]
speed = 20
[[vehicle]]
a_max = 1.2
b_comf = 1.8
v0 = 30
time_headway = 1.2
s0 = 3
tau = 0.3
[simulation]
duration = 600
step = 0.01
window = 20
)";
const std::string kAcc = R"([model]
law = "acc"
[leader]
speed = 24
[[vehicle]]
k1 = 0.25
k2 = 0.4
s0 = 4
time_headway = 1.2
tau = 0.4
)";

// Re of the rightmost root at kappa, from the spectrum engine.
double rightmost(const Platoon& p, double kappa, double U) {
  return analyze_law_linear(Platoon(*p.other_law(), kappa, p.followers()), U)
      .vehicles.front()
      .loop.rightmost_root.real();
}
}  // namespace

// h = 1e-4 relative: the difference errs by O(h^2) ~ 1e-8, the spectrum by ~1e-12 / h.
TEST(LawHopf, CrossingSpeedIsTheSpectrumsDerivative) {
  for (const std::string& text : {kIdm, kAcc}) {
    const Scenario s = parse_scenario(text, "law.toml");
    const double U = s.leader.final_speed();
    const BoundaryAnalysis b = analyze_boundary(s.platoon, U);
    const double h = 1e-4 * b.kappa_cr;
    const double fd = (rightmost(s.platoon, b.kappa_cr + h, U) - rightmost(s.platoon, b.kappa_cr - h, U)) / (2 * h);
    EXPECT_NEAR(b.alpha_prime, fd, 1e-6 * std::abs(fd)) << b.law;
    EXPECT_GT(b.alpha_prime, 0);
    EXPECT_NEAR(std::abs(rightmost(s.platoon, b.kappa_cr, U)), 0.0, 1e-9) << b.law;
  }
}

// The linear ACC law has no nonlinearity: c1 = 0 exactly (its second and third
// derivatives vanish on the dual numbers), a degenerate point with no cycle.
TEST(LawHopf, ALinearLawIsDegenerate) {
  const Scenario s = parse_scenario(kAcc, "acc.toml");
  const BoundaryAnalysis b = analyze_boundary(s.platoon, 24);
  EXPECT_EQ(b.c1, std::complex<double>(0.0, 0.0));
  EXPECT_EQ(b.classification, BoundaryClass::Degenerate);
  EXPECT_FALSE(b.amplitude_coefficient);
  EXPECT_EQ(b.law, "acc");
  EXPECT_DOUBLE_EQ(b.critical_spacing, 4 + 1.2 * 24);
}

// IDM's Hopf point is supercritical; simulated 0.6% and 1.8% past kappa_cr,
// from a disturbance of 0.3 m/s, the relative speed settles on a cycle whose
// amplitude is K sqrt(kappa - kappa_cr) to 1% (measured: 0.1% and 0.4%; the
// expansion's next order is O(kappa - kappa_cr)); below kappa_cr it decays.
TEST(LawHopf, IdmLimitCycleAmplitudeMatchesSimulation) {
  const Scenario s = parse_scenario(kIdm, "idm.toml");
  const BoundaryAnalysis b = analyze_boundary(s.platoon, 20);
  ASSERT_EQ(b.classification, BoundaryClass::Supercritical);
  ASSERT_TRUE(b.amplitude_coefficient && b.prediction_range);
  const double kc = b.kappa_cr;
  ASSERT_GT(*b.prediction_range, 0.02 * kc);
  const auto pts = bifurcation_sweep(s, {0.99 * kc, 1.006 * kc, 1.018 * kc}, {-0.3, false, 1});
  ASSERT_EQ(pts.size(), 3u);
  EXPECT_TRUE(pts[0].settled);
  for (std::size_t j = 1; j < 3; ++j) {
    ASSERT_TRUE(pts[j].window_amplitude && pts[j].predicted_amplitude) << j;
    const double predicted = *b.amplitude_coefficient * std::sqrt(pts[j].kappa - kc);
    EXPECT_NEAR(*pts[j].predicted_amplitude, predicted, 1e-12 * predicted);
    EXPECT_NEAR(*pts[j].window_amplitude, predicted, 0.01 * predicted) << pts[j].kappa;
  }
}

TEST(LawHopf, NoBoundaryIsAnErrorThatSaysWhy) {
  // No delay and no lag: the ACC loop is stable at every kappa.
  std::string stable = kAcc;
  stable.replace(stable.find("tau = 0.4"), 9, "tau = 0");
  try {
    analyze_boundary(parse_scenario(stable, "acc.toml").platoon, 24);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no follower of this acc platoon loses stability as kappa grows"),
              std::string::npos)
        << e.what();
  }
}
