// The ring's Hopf point (analyze_ring_boundary) against simulation: just on
// the unstable side of kappa_cr a supercritical ring settles on a wave whose
// spacing amplitude is K sqrt(|kappa - kappa_cr|), and on the stable side a
// kick dies out.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <utility>

#include "ccfm/core/error.hpp"
#include "ccfm/io/scenario.hpp"
#include "ccfm/nonlinear/boundary.hpp"
#include "ccfm/nonlinear/sweep.hpp"
#include "ccfm/sim/ring_metrics.hpp"

using namespace ccfm;

namespace {
// A delay-free FVDM ring of the Sugiyama size (an earlier examples/sugiyama.toml),
// and an OVM ring with a delay.
const std::string kFvdm = R"([model]
law = "fvdm"
[road]
kind = "ring"
length = 230
[[vehicle]]
count = 22
alpha = 0.8
v_max = 16.8
s_c = 10.45
w = 5
lambda = 0.5
tau = 0
[simulation]
step = 0.05
[simulation.perturbation]
vehicle = 1
speed = -1.5
)";
const std::string kOvm = R"([model]
law = "ovm"
[road]
kind = "ring"
length = 105
[[vehicle]]
count = 10
alpha = 2
v_max = 16.8
s_c = 11
w = 10
tau = 0.3
[simulation]
step = 0.02
[simulation.perturbation]
vehicle = 1
speed = -1
)";

double settled_amplitude(Scenario s, double kappa, double duration, double window) {
  s.platoon = s.platoon.with_kappa(kappa);
  s.simulation.duration = duration;
  s.simulation.window = window;
  RingMetricsObserver obs(s.platoon.size(), s.road.length, duration, window);
  const SimulationResult r = simulate(s, obs);
  EXPECT_EQ(r.stop.cause, StopCause::Completed) << r.stop.message;
  return obs.result().spacing_amplitude;
}
}  // namespace

TEST(RingHopf, SupercriticalWaveHasThePredictedAmplitude) {
  struct Case {
    std::string text;
    double duration;
  };
  for (const Case& c : {Case{kFvdm, 6000.0}, Case{kOvm, 3000.0}}) {
    const Scenario s = parse_scenario(c.text, "ring.toml");
    const BoundaryAnalysis b = analyze_ring_boundary(s.platoon, s.road);
    ASSERT_EQ(b.classification, BoundaryClass::Supercritical) << b.explanation;
    ASSERT_TRUE(b.amplitude_coefficient && b.ring_mode);
    const double side = b.limit_cycle_side == "above" ? 1.0 : -1.0;
    // 2% of kappa_cr into the unstable side. The normal form gives the first
    // harmonic to leading order; the measure is (max - min) / 2 of every spacing,
    // which the higher harmonics move by O(A / w) (measured: 0.3% for the FVDM
    // ring, 3.4% for the delayed OVM ring, saturated: the same at 8000 s). 5%.
    const double eps = 0.02 * b.kappa_cr, predicted = *b.amplitude_coefficient * std::sqrt(eps);
    EXPECT_NEAR(settled_amplitude(s, b.kappa_cr + side * eps, c.duration, 300.0), predicted, 0.05 * predicted)
        << s.platoon.law_name();
    // On the stable side the kick dies out.
    EXPECT_LT(settled_amplitude(s, b.kappa_cr - side * eps, c.duration, 300.0), 0.02 * predicted);
  }
}

// GHR with m = 0 on a ring of two cars: with y car 1's spacing deviation (car 2's
// is -y) the invariants v - kappa alpha G(s(t - tau)) leave the scalar equation
//   y' = -F(y(t - tau)),  F(y) = kappa alpha [G(b + y) - G(b - y)]
//      = a (y + c y^3 + O(y^5)),  a = 2 kappa alpha b^-l,  c = l (l + 1) / (6 b^2),
// whose Hopf point is a tau = pi / 2 (omega = pi / (2 tau)). F is odd, so the first
// harmonic balances exactly to leading order: x = A cos(omega t) gives the gain
// a (1 + 3 c A^2 / 4), and the cycle A^2 = (4 / 3c)(kappa_cr - kappa) / kappa_cr lies
// below kappa_cr (subcritical for every l > 0): K = sqrt(4 / (3 c kappa_cr)).
TEST(RingHopf, GhrTwoCarRingAgainstTheScalarEquationsClosedForm) {
  const double b = 20, alpha = 10, tau = 0.5;
  for (const double l : {0.5, 1.0, 2.0}) {
    const Scenario s = parse_scenario("m = 0\nl = " + std::to_string(l) +
                                          "\n[road]\nkind = \"ring\"\nlength = 40\nspeed = 10\n[[vehicle]]\ncount = 2\n"
                                          "alpha = 10\ntau = 0.5\n",
                                      "ghr.toml");
    const BoundaryAnalysis r = analyze_ring_boundary(s.platoon, s.road);
    const double kappa_cr = std::numbers::pi * std::pow(b, l) / (4 * alpha * tau), c = l * (l + 1) / (6 * b * b);
    EXPECT_NEAR(r.kappa_cr, kappa_cr, 1e-9 * kappa_cr) << l;
    EXPECT_NEAR(r.omega0, std::numbers::pi / (2 * tau), 1e-9) << l;
    EXPECT_EQ(r.classification, BoundaryClass::Subcritical) << l;
    EXPECT_EQ(r.limit_cycle_side, "below") << l;
    ASSERT_TRUE(r.amplitude_coefficient);
    EXPECT_NEAR(*r.amplitude_coefficient, std::sqrt(4 / (3 * c * kappa_cr)), 1e-7 * *r.amplitude_coefficient) << l;
    EXPECT_EQ(*r.ring_mode, 1u);
  }
}

// Where the invariants do not reduce a GHR ring (m != 0, a lag), hopf says why.
TEST(RingHopf, GhrRingBeyondTheInvariantsIsRefusedWithTheReason) {
  const std::string ring =
      "[road]\nkind = \"ring\"\nlength = 100\nspeed = 10\n[[vehicle]]\ncount = 4\nalpha = 1\n"
      "tau = 0.5\n";
  for (const auto& [text, why] : {std::pair<std::string, std::string>{"m = 1\nl = 1\n" + ring, "m != 0"},
                                  {"m = 0\nl = 1\n" + ring + "actuator_lag = 0.2\n", "an actuator lag"}}) {
    const Scenario s = parse_scenario(text, "ghr.toml");
    try {
      analyze_ring_boundary(s.platoon, s.road);
      ADD_FAILURE() << why;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
  }
}

// `bifurcation` on a ring: its points are car 1's relative speed (behind car
// N), whose amplitude is omega0 times the spacing's to the normal form's order.
// The measured amplitude's error against the prediction is O(eps) (the next
// order of the normal form, and the harmonics' weight in a derivative):
// measured 6.1% at eps = 2% of kappa_cr, 3.1% at 1%, 1.55% at 0.5%, 0.78% at
// 0.25%. The test asserts that order: the error halves with eps (to 15%), and
// is under 4% at 1%.
TEST(RingHopf, BifurcationPointsOnARingConvergeToTheNormalForm) {
  Scenario s = parse_scenario(kFvdm, "ring.toml");
  s.simulation.duration_given = true;
  s.simulation.window = 300;
  const BoundaryAnalysis b = analyze_ring_boundary(s.platoon, s.road);
  const double side = b.limit_cycle_side == "above" ? 1.0 : -1.0;
  BifurcationOptions opt;
  opt.perturbation = -0.5;
  std::vector<double> error;
  for (const double fraction : {0.02, 0.01}) {
    const double eps = fraction * b.kappa_cr;
    s.simulation.duration = 120.0 / fraction;  // 25 e-folds of alpha' eps, and more
    const auto points = bifurcation_sweep(s, b, {b.kappa_cr - side * eps, b.kappa_cr + side * eps}, opt);
    ASSERT_EQ(points.size(), 2u);
    const BifurcationPoint &dies = points[0], &cycle = points[1];
    ASSERT_EQ(cycle.stop, StopCause::Completed);
    ASSERT_TRUE(cycle.predicted_amplitude && cycle.window_amplitude);
    EXPECT_NEAR(*cycle.predicted_amplitude, b.omega0 * *b.amplitude_coefficient * std::sqrt(eps), 1e-12);
    error.push_back(std::abs(*cycle.window_amplitude / *cycle.predicted_amplitude - 1));
    // On the stable side no cycle is predicted and the kick dies.
    EXPECT_FALSE(dies.predicted_amplitude);
    EXPECT_LT(*dies.window_amplitude, 0.02 * *cycle.predicted_amplitude);
    // Car 1 ends somewhere on its cycle about the ring spacing L / N.
    EXPECT_NEAR(cycle.final_headway, 230.0 / 22, 1.1 * *b.amplitude_coefficient * std::sqrt(eps));
  }
  EXPECT_NEAR(error[0] / error[1], 2.0, 0.3);
  EXPECT_LT(error[1], 0.04);
}
