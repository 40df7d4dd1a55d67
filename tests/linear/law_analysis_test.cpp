// A platoon's verdicts under the OVM and ACC laws (law_analysis.hpp) against
// results derived without ccfm's linearisation:
// - with no delay, Bando et al. (1995): an OVM platoon is string stable iff
//   V'(s*) <= alpha / 2; the linear ACC law iff k1 h^2 + 2 k2 h >= 2;
// - with a delay tau, both loops are lambda^2 + e^{-lambda tau} (a lambda + b) = 0
//   (OVM: a = alpha, b = alpha V'(s*); ACC: a = k1 h + k2, b = k1), which loses
//   stability at the one crossing frequency w^2 = (a^2 + sqrt(a^4 + 4 b^2)) / 2,
//   first at tau_cr = atan2(a w^3, b w^2) / w (written out in docs/laws.md);
// - and an OVM platoon simulated by ccfm's Euler against one written here.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <utility>

#include "ccfm/core/error.hpp"
#include "ccfm/io/scenario.hpp"
#include "ccfm/linear/law_analysis.hpp"
#include "ccfm/linear/law_critical.hpp"
#include "ccfm/linear/linear.hpp"
#include "ccfm/nonlinear/operating_range.hpp"
#include "ccfm/sim/output.hpp"
#include "ccfm/sim/simulate.hpp"

using namespace ccfm;

namespace {

Platoon ovm_platoon(const laws::Ovm::Params& p, double tau, double U, std::size_t n = 1, double kappa = 1.0) {
  const double s = laws::Ovm{}.equilibrium(p, U).spacing;
  return Platoon(OtherLaw{LawFollowers<laws::Ovm>{{}, std::vector(n, p)}}, kappa, std::vector(n, Vehicle(1.0, tau, s)));
}
Platoon acc_platoon(const laws::Acc::Params& p, double tau, double U) {
  return Platoon(OtherLaw{LawFollowers<laws::Acc>{{}, {p}}}, 1.0, {Vehicle(1.0, tau, p.s0 + p.time_headway * U)});
}

// V'(s) of Bando's function, by hand.
double ovm_slope(const laws::Ovm::Params& p, double s) {
  const double c = std::cosh((s - p.s_c) / p.w);
  return p.v_max / (2 * p.w * c * c);
}

double hand_critical_delay(double a, double b) {
  const double w = std::sqrt((a * a + std::sqrt(a * a * a * a + 4 * b * b)) / 2);
  return std::atan2(a * w * w * w, b * w * w) / w;
}

}  // namespace

// 300 random OVM drivers and speeds, no delay, away from the criterion's edge
// by 1%: the verdict is Bando's.
TEST(LawAnalysis, OvmWithoutDelayIsStringStableIffTheSlopeIsAtMostHalfAlpha) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> alpha(0.3, 3), vmax(10, 40), sc(5, 40), w(2, 20), frac(0.05, 0.95);
  int stable = 0, unstable = 0;
  for (int k = 0; k < 300; ++k) {
    const laws::Ovm::Params p{alpha(rng), vmax(rng), sc(rng), w(rng)};
    const double top = p.v_max / 2 * (1 + std::tanh(p.s_c / p.w));
    const double U = frac(rng) * top;
    const Platoon pl = ovm_platoon(p, 0.0, U);
    const double slope = ovm_slope(p, pl.follower(1).headway);
    if (std::abs(slope - p.alpha / 2) < 0.01 * p.alpha) continue;
    const PlatoonLawLinear r = analyze_law_linear(pl, U);
    ASSERT_TRUE(r.locally_stable);  // alpha (lambda + ...) : every root left of 0 without delay
    EXPECT_EQ(r.string_stable, slope <= p.alpha / 2) << "alpha " << p.alpha << " V' " << slope;
    EXPECT_NEAR(r.vehicles[0].partials.s, p.alpha * slope, 1e-12 * p.alpha * slope);
    (slope <= p.alpha / 2 ? stable : unstable)++;
  }
  EXPECT_GT(stable, 30);
  EXPECT_GT(unstable, 30);
}

TEST(LawAnalysis, AccWithoutDelayIsStringStableIffK1H2Plus2K2HIsAtLeast2) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> k1(0.02, 1.5), k2(0.05, 1.5), h(0.3, 3), U(1, 35);
  int stable = 0, unstable = 0;
  for (int k = 0; k < 300; ++k) {
    const laws::Acc::Params p{k1(rng), k2(rng), 3.0, h(rng)};
    const double crit = p.k1 * p.time_headway * p.time_headway + 2 * p.k2 * p.time_headway;
    if (std::abs(crit - 2) < 0.02) continue;
    const PlatoonLawLinear r = analyze_law_linear(acc_platoon(p, 0.0, U(rng)), 20.0);
    ASSERT_TRUE(r.locally_stable);
    EXPECT_EQ(r.string_stable, crit >= 2) << "k1 h^2 + 2 k2 h = " << crit;
    (crit >= 2 ? stable : unstable)++;
  }
  EXPECT_GT(stable, 30);
  EXPECT_GT(unstable, 30);
}

// 0.1% either side of the closed-form tau_cr the verdict flips; at it the
// rightmost root is +-j w (to the spectrum engine's 1e-6, ample for a
// 1e-3 step in tau, which moves Re by ~1e-3 |d lambda / d tau|).
TEST(LawAnalysis, DelayedLoopsLoseStabilityAtTheClosedFormCriticalDelay) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (int k = 0; k < 40; ++k) {
    double a, b, U;
    Platoon at = ovm_platoon({1, 1, 1, 1}, 0.0, 0.5);
    std::function<Platoon(double)> make;
    if (k % 2 == 0) {
      const laws::Ovm::Params p{0.5 + 2 * u(rng), 20 + 20 * u(rng), 10 + 20 * u(rng), 3 + 10 * u(rng)};
      U = (0.2 + 0.6 * u(rng)) * p.v_max / 2 * (1 + std::tanh(p.s_c / p.w));
      a = p.alpha;
      b = p.alpha * ovm_slope(p, laws::Ovm{}.equilibrium(p, U).spacing);
      make = [p, U](double tau) { return ovm_platoon(p, tau, U); };
    } else {
      const laws::Acc::Params p{0.05 + u(rng), 0.1 + u(rng), 2.0, 0.5 + 2 * u(rng)};
      U = 5 + 25 * u(rng);
      a = p.k1 * p.time_headway + p.k2;
      b = p.k1;
      make = [p, U](double tau) { return acc_platoon(p, tau, U); };
    }
    const double tc = hand_critical_delay(a, b);
    if (tc > 50) continue;
    EXPECT_TRUE(analyze_law_linear(make(tc * 0.999), U).locally_stable) << "case " << k << " tau_cr " << tc;
    EXPECT_FALSE(analyze_law_linear(make(tc * 1.001), U).locally_stable) << "case " << k << " tau_cr " << tc;
    const PlatoonLawLinear on = analyze_law_linear(make(tc), U);
    const double w = std::sqrt((a * a + std::sqrt(a * a * a * a + 4 * b * b)) / 2);
    EXPECT_NEAR(std::abs(on.vehicles[0].loop.rightmost_root.imag()), w, 1e-6 * w) << "case " << k;
    EXPECT_NEAR(on.vehicles[0].loop.rightmost_root.real(), 0.0, 1e-6 * w) << "case " << k;
  }
}

// The platoon's verdicts are its vehicles'; the slowest vehicle is the one with
// the smallest rate; a `count` run's copies share one analysis, bit for bit.
TEST(LawAnalysis, PlatoonVerdictsAreTheVehiclesAndRunsAreAnalysedAlike) {
  const laws::Acc::Params calm{0.1, 0.6, 4, 1.5}, sharp{0.25, 0.4, 4, 1.2};
  std::vector<laws::Acc::Params> ps{calm, calm, sharp, calm};
  std::vector<Vehicle> vs;
  for (std::size_t i = 0; i < ps.size(); ++i) vs.emplace_back(1.0, i == 2 ? 0.4 : 0.2, 30.0);
  const Platoon p(OtherLaw{LawFollowers<laws::Acc>{{}, ps}}, 1.0, vs);
  const PlatoonLawLinear r = analyze_law_linear(p, 24.0);
  ASSERT_EQ(r.vehicles.size(), 4u);
  const PlatoonLawLinear alone = analyze_law_linear(acc_platoon(sharp, 0.4, 24.0), 24.0);
  EXPECT_EQ(r.vehicles[2].loop.rightmost_root, alone.vehicles[0].loop.rightmost_root);
  EXPECT_EQ(r.vehicles[1].loop.rightmost_root, r.vehicles[0].loop.rightmost_root);
  bool all_ss = true;
  std::size_t slowest = 1;
  for (const auto& v : r.vehicles) {
    all_ss = all_ss && v.loop.string_stable;
    if (v.loop.convergence_rate < r.vehicles[slowest - 1].loop.convergence_rate) slowest = v.index;
    EXPECT_DOUBLE_EQ(v.equilibrium_spacing, ps[v.index - 1].s0 + ps[v.index - 1].time_headway * 24.0);
  }
  EXPECT_EQ(r.string_stable, all_ss);
  EXPECT_EQ(r.slowest_vehicle, slowest);
  EXPECT_EQ(r.convergence_rate, r.vehicles[slowest - 1].loop.convergence_rate);
  EXPECT_EQ(r.law, "acc");
}

TEST(LawAnalysis, NoSteadyFlowAtTheSpeedIsAnErrorNamingIt) {
  const Platoon p = ovm_platoon({1, 30, 20, 10}, 0.2, 10.0);
  try {
    analyze_law_linear(p, 29.9);  // above V(inf) = 15 (1 + tanh 2) = 29.46 m/s
    FAIL() << "no error";
  } catch (const ValidationError& e) {
    EXPECT_EQ(e.field(), "leader.speed");
    EXPECT_NE(std::string(e.what()).find("vehicle 1's ovm law"), std::string::npos) << e.what();
  }
}

// The paper's Euler scheme written again here, with Bando's V by hand, on a
// 10-car OVM platoon behind a leader's dip: every sample to 1e-9 m and m/s.
TEST(LawAnalysis, OvmSimulationMatchesAnEulerSchemeWrittenHere) {
  const laws::Ovm::Params p{1.2, 30, 25, 10};
  const double tau = 0.2, Ts = 0.01, kappa = 0.9, U = 15;
  const std::size_t n = 10, d = 20, steps = 4000;
  SimulationCase c{ovm_platoon(p, tau, U, n, kappa), LeaderProfile(SpeedDip{U, 1.0, 5.0, 3.0}), {}};
  c.simulation.method = Method::Euler;
  c.simulation.step = Ts;
  c.simulation.duration = Ts * static_cast<double>(steps);
  c.simulation.sample_every = Ts;
  TrajectoryRecorder rec(Ts);
  ASSERT_EQ(simulate(c, rec).stop.cause, StopCause::Completed);

  const double s0 = c.platoon.follower(1).headway;
  std::vector<std::vector<double>> x(steps + 1, std::vector<double>(n + 1)), v = x;
  for (std::size_t i = 0; i <= n; ++i) x[0][i] = -static_cast<double>(i) * s0, v[0][i] = U;
  auto V = [&](double s) { return p.v_max / 2 * (std::tanh((s - p.s_c) / p.w) + std::tanh(p.s_c / p.w)); };
  auto acc = [&](std::size_t k, std::size_t i) {
    const std::size_t r = k >= d ? k - d : 0;  // the history before t = 0 is the initial state
    return kappa * p.alpha * (V(x[r][i - 1] - x[r][i]) - v[r][i]);
  };
  for (std::size_t k = 0; k < steps; ++k) {
    for (std::size_t i = 0; i <= n; ++i) x[k + 1][i] = x[k][i] + Ts * v[k][i];
    v[k + 1][0] = c.leader.speed(Ts * static_cast<double>(k + 1));
    for (std::size_t i = 1; i <= n; ++i) v[k + 1][i] = v[k][i] + Ts * acc(k, i);
  }
  const std::size_t W = rec.vehicles();
  ASSERT_EQ(rec.time.size(), steps + 1);
  double worst = 0;
  for (std::size_t k = 0; k <= steps; ++k)
    for (std::size_t i = 1; i <= n; ++i) {
      worst = std::max(worst, std::abs(rec.position[k * W + i] - x[k][i]));
      worst = std::max(worst, std::abs(rec.speed[k * W + i] - v[k][i]));
    }
  EXPECT_LT(worst, 1e-9);
  // The dip grows down this string-unstable platoon: the test is not of a platoon at rest.
  EXPECT_FALSE(analyze_law_linear(c.platoon, U).string_stable);
  EXPECT_GT(std::abs(v[steps / 2][n] - U), 0.5);
}

namespace {
template <class L>
Platoon one_follower(const typename L::Params& p, double tau, double U) {
  const double s = L{}.equilibrium(p, U).spacing;
  return Platoon(OtherLaw{LawFollowers<L>{{}, {p}}}, 1.0, {Vehicle(1.0, tau, s)});
}
}  // namespace

// FVDM (Jiang, Wu, Zhu 2001) without delay: string stable iff V'(s*) <= alpha / 2 + lambda.
TEST(LawAnalysis, FvdmWithoutDelayIsStringStableIffTheSlopeIsAtMostHalfAlphaPlusLambda) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> alpha(0.2, 2), lambda(0, 1), vmax(10, 40), sc(5, 40), w(2, 20),
      frac(0.05, 0.95);
  int stable = 0, unstable = 0;
  for (int k = 0; k < 300; ++k) {
    const laws::Fvdm::Params p{alpha(rng), vmax(rng), sc(rng), w(rng), lambda(rng)};
    const double U = frac(rng) * p.v_max / 2 * (1 + std::tanh(p.s_c / p.w));
    const Platoon pl = one_follower<laws::Fvdm>(p, 0.0, U);
    const double slope = ovm_slope({p.alpha, p.v_max, p.s_c, p.w}, pl.follower(1).headway);
    const double edge = p.alpha / 2 + p.lambda;
    if (std::abs(slope - edge) < 0.01 * edge) continue;
    const PlatoonLawLinear r = analyze_law_linear(pl, U);
    ASSERT_TRUE(r.locally_stable);
    EXPECT_EQ(r.string_stable, slope <= edge) << "V' " << slope << " alpha/2 + lambda " << edge;
    EXPECT_NEAR(r.vehicles[0].partials.dv, p.lambda, 1e-15);
    (slope <= edge ? stable : unstable)++;
  }
  EXPECT_GT(stable, 30);
  EXPECT_GT(unstable, 30);
}

// IDM (Treiber et al. 2000): the partials against their derivatives by hand,
// and without delay the long-wavelength condition of Wilson and Ward (2011),
// f_v^2 / 2 - f_dv f_v - f_s >= 0, decides the verdict at every speed of a
// standard driver and of random ones.
TEST(LawAnalysis, IdmPartialsAndTheLongWavelengthStringCondition) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(0, 1);
  int stable = 0, unstable = 0;
  for (int k = 0; k < 300; ++k) {
    const laws::Idm::Params p = k == 0 ? laws::Idm::Params{1.0, 1.5, 33.3, 1.5, 2.0, 4.0}
                                       : laws::Idm::Params{0.3 + 2 * u(rng),   0.5 + 2.5 * u(rng), 15 + 25 * u(rng),
                                                           0.5 + 1.5 * u(rng), 1 + 4 * u(rng),     1 + 5 * u(rng)};
    const double U = (0.05 + 0.9 * u(rng)) * p.v0;
    const Platoon pl = one_follower<laws::Idm>(p, 0.0, U);
    const double s = pl.follower(1).headway, ss = p.s0 + U * p.time_headway, root_ab = std::sqrt(p.a_max * p.b_comf);
    // By hand: a = A (1 - (v/v0)^d - (s*/s)^2), s* = s0 + v T - v dv / (2 sqrt(A B)).
    const double fs = 2 * p.a_max * ss * ss / (s * s * s);
    const double fv = -p.a_max * (p.delta * std::pow(U / p.v0, p.delta - 1) / p.v0 + 2 * ss * p.time_headway / (s * s));
    const double fdv = p.a_max * ss * U / (s * s * root_ab);
    const PlatoonLawLinear r = analyze_law_linear(pl, U);
    const LawPartials& d = r.vehicles[0].partials;
    EXPECT_NEAR(d.s, fs, 1e-12 * std::abs(fs));
    EXPECT_NEAR(d.v, fv, 1e-12 * std::abs(fv));
    EXPECT_NEAR(d.dv, fdv, 1e-12 * std::abs(fdv));
    EXPECT_EQ(d.v_now, 0.0);
    const double lw = fv * fv / 2 - fdv * fv - fs;
    if (std::abs(lw) < 1e-3 * fs) continue;
    ASSERT_TRUE(r.locally_stable);
    EXPECT_EQ(r.string_stable, lw >= 0) << "k " << k << " U " << U << " condition " << lw;
    (lw >= 0 ? stable : unstable)++;
  }
  EXPECT_GT(stable, 30);
  EXPECT_GT(unstable, 30);
}

// An IDM platoon through a leader's dip with a reaction delay, simulated by
// ccfm's Euler scheme, against the same scheme and Treiber's formula written
// here: every sample to 1e-9 m and m/s.
TEST(LawAnalysis, IdmSimulationMatchesAnEulerSchemeWrittenHere) {
  const laws::Idm::Params p{1.2, 1.8, 30, 1.2, 3, 4};
  const double tau = 0.3, Ts = 0.01, U = 20;
  const std::size_t n = 8, d = 30, steps = 5000;
  const double s_eq = laws::Idm{}.equilibrium(p, U).spacing;
  SimulationCase c{
      Platoon(OtherLaw{LawFollowers<laws::Idm>{{}, std::vector(n, p)}}, 1.0, std::vector(n, Vehicle(1.0, tau, s_eq))),
      LeaderProfile(SpeedDip{U, 6.0, 5.0, 4.0}),
      {}};
  c.simulation.method = Method::Euler;
  c.simulation.step = Ts;
  c.simulation.duration = Ts * static_cast<double>(steps);
  c.simulation.sample_every = Ts;
  TrajectoryRecorder rec(Ts);
  ASSERT_EQ(simulate(c, rec).stop.cause, StopCause::Completed);
  std::vector<std::vector<double>> x(steps + 1, std::vector<double>(n + 1)), v = x;
  for (std::size_t i = 0; i <= n; ++i) x[0][i] = -static_cast<double>(i) * s_eq, v[0][i] = U;
  auto acc = [&](std::size_t k, std::size_t i) {
    const std::size_t r = k >= d ? k - d : 0;
    const double s = x[r][i - 1] - x[r][i], vi = v[r][i], dv = v[r][i - 1] - vi;
    const double star = p.s0 + vi * p.time_headway - vi * dv / (2 * std::sqrt(p.a_max * p.b_comf));
    return p.a_max * (1 - std::pow(vi / p.v0, p.delta) - (star / s) * (star / s));
  };
  for (std::size_t k = 0; k < steps; ++k) {
    for (std::size_t i = 0; i <= n; ++i) x[k + 1][i] = x[k][i] + Ts * v[k][i];
    v[k + 1][0] = c.leader.speed(Ts * static_cast<double>(k + 1));
    for (std::size_t i = 1; i <= n; ++i) v[k + 1][i] = v[k][i] + Ts * acc(k, i);
  }
  const std::size_t W = rec.vehicles();
  double worst = 0;
  for (std::size_t k = 0; k <= steps; ++k)
    for (std::size_t i = 1; i <= n; ++i)
      worst = std::max({worst, std::abs(rec.position[k * W + i] - x[k][i]), std::abs(rec.speed[k * W + i] - v[k][i])});
  EXPECT_LT(worst, 1e-9);
  EXPECT_GT(std::abs(v[1500][n] - U), 0.5);  // the dip reached the tail: the test is not of a platoon at rest
}

// The generic crossings on GHR's loops (neutral spacing, with and without an
// actuator lag) against GHR's closed forms: kappa_cr and tau_cr to 1e-10.
TEST(LawCritical, GhrLoopsGiveTheClosedFormCriticalGainAndDelay) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(0, 1);
  for (int k = 0; k < 30; ++k) {
    std::vector<Vehicle> vs;
    for (int i = 0; i < 3; ++i)
      vs.emplace_back(0.2 + u(rng), 0.1 + 0.8 * u(rng), 10 + 30 * u(rng), k % 2 ? 0.05 + 0.5 * u(rng) : 0.0);
    const Platoon p(u(rng) * 2, u(rng) * 2, 0.5 + u(rng), vs);
    const double U = 5 + 20 * u(rng);
    const PlatoonLinear closed = analyze_linear(p, U);
    const std::vector<FollowerLoop> loops = follower_loops(p, U);
    for (std::size_t i = 0; i < 3; ++i) {
      const VehicleLinear& v = closed.vehicles[i];
      const auto c = critical_gain_scale(loops[i]);
      ASSERT_TRUE(c && v.kappa_cr) << "case " << k;
      EXPECT_NEAR(p.kappa() * c->value, *v.kappa_cr, 1e-10 * *v.kappa_cr) << "case " << k << " vehicle " << i + 1;
      if (v.tau_cr_s) {
        const auto t = critical_loop_delay(loops[i]);
        ASSERT_TRUE(t);
        EXPECT_NEAR(t->value, *v.tau_cr_s, 1e-10 * *v.tau_cr_s) << "case " << k << " vehicle " << i + 1;
      }
    }
  }
}

// OVM and ACC with a delay: lambda^2 + c e^{-lambda tau} (a lambda + b) (c the
// gain's scale). tau_cr is the header's formula; for tau < a / b, c_cr solves,
// by bisection here, the phase condition w tau = atan2(a w, b) (w tau in
// (0, pi / 2): w tau - atan2 rises from below 0 there), with c = w^2 / |b + j a w|.
TEST(LawCritical, DelayedOvmAndAccLoopsAgainstTheirScalarEquations) {
  std::mt19937_64 rng(19);
  std::uniform_real_distribution<double> u(0, 1);
  int with_gain = 0, without = 0;
  for (int k = 0; k < 40; ++k) {
    double a, b, U, tau = 0.1 + u(rng);
    Platoon pl = ovm_platoon({1, 1, 1, 1}, 0.0, 0.5);
    if (k % 2 == 0) {
      const laws::Ovm::Params p{0.5 + 2 * u(rng), 20 + 20 * u(rng), 10 + 20 * u(rng), 3 + 10 * u(rng)};
      U = (0.2 + 0.6 * u(rng)) * p.v_max / 2 * (1 + std::tanh(p.s_c / p.w));
      a = p.alpha;
      b = p.alpha * ovm_slope(p, laws::Ovm{}.equilibrium(p, U).spacing);
      pl = ovm_platoon(p, tau, U);
    } else {
      const laws::Acc::Params p{0.05 + u(rng), 0.1 + u(rng), 2.0, 0.5 + 2 * u(rng)};
      U = 5 + 25 * u(rng);
      a = p.k1 * p.time_headway + p.k2;
      b = p.k1;
      pl = acc_platoon(p, tau, U);
    }
    const PlatoonLawLinear r = analyze_law_linear(pl, U);
    ASSERT_TRUE(r.vehicles[0].tau_cr) << "case " << k;
    const double tc = hand_critical_delay(a, b);
    EXPECT_NEAR(*r.vehicles[0].tau_cr, tc, 1e-10 * tc) << "case " << k;
    const auto at = [&](double kappa) {
      return analyze_law_linear(Platoon(*pl.other_law(), kappa, pl.followers()), U).locally_stable;
    };
    // Small gains damp by c (a - b tau): with tau > a / b the loop is unstable
    // for every small kappa, and there is no critical gain to report.
    if (std::abs(tau - a / b) < 1e-3 * tau) continue;
    if (tau > a / b) {
      EXPECT_FALSE(r.vehicles[0].kappa_cr) << "case " << k;
      EXPECT_FALSE(at(1e-3)) << "case " << k;
      ++without;
      continue;
    }
    ++with_gain;
    ASSERT_TRUE(r.vehicles[0].kappa_cr) << "case " << k;
    double lo = 0, hi = std::numbers::pi / (2 * tau);
    for (int it = 0; it < 200; ++it) {
      const double w = 0.5 * (lo + hi);
      (w * tau < std::atan2(a * w, b) ? lo : hi) = w;
    }
    const double w = 0.5 * (lo + hi), c = w * w / std::hypot(b, a * w);
    EXPECT_NEAR(*r.vehicles[0].kappa_cr, c, 1e-9 * c) << "case " << k;
    EXPECT_NEAR(*r.vehicles[0].omega0, w, 1e-9 * w) << "case " << k;
    // Just below and above it, the spectrum agrees.
    EXPECT_TRUE(at(c * (1 - 1e-3))) << "case " << k;
    EXPECT_FALSE(at(c * (1 + 1e-3))) << "case " << k;
  }
  EXPECT_GT(with_gain, 8);
  EXPECT_GT(without, 8);
}

// A leader's oscillation down the platoon: for a run of equal loops the
// amplification at vehicle i is the loop's peak to the power i; for a mixed
// platoon it matches a dense scan of the product written here.
TEST(LawCritical, LeaderAmplificationIsTheProductOfTheTransfers) {
  const laws::Ovm::Params p{1.2, 30, 25, 10};
  const PlatoonLawLinear same = analyze_law_linear(ovm_platoon(p, 0.2, 15, 6), 15);
  for (const auto& v : same.vehicles)
    EXPECT_NEAR(*v.leader_amplification, std::pow(v.loop.peak->gain, static_cast<double>(v.index)),
                1e-9 * std::pow(v.loop.peak->gain, static_cast<double>(v.index)));
  const std::vector<laws::Acc::Params> ps{{0.1, 0.6, 4, 1.5}, {0.25, 0.4, 4, 1.2}, {0.4, 0.3, 3, 0.9}};
  std::vector<Vehicle> vs{Vehicle(1, 0.2, 30), Vehicle(1, 0.4, 30), Vehicle(1, 0.3, 30)};
  const Platoon mixed(OtherLaw{LawFollowers<laws::Acc>{{}, ps}}, 1.0, vs);
  const PlatoonLawLinear r = analyze_law_linear(mixed, 24);
  const std::vector<FollowerLoop> loops = follower_loops(mixed, 24);
  for (std::size_t i = 0; i < 3; ++i) {
    ASSERT_TRUE(r.vehicles[i].leader_amplification);
    double best = 1.0;  // the w -> 0 limit
    for (int k = 1; k <= 400000; ++k) {
      const double w = 1e-5 * k;
      double prod = 1;
      for (std::size_t j = 0; j <= i; ++j) prod *= std::abs(speed_transfer(loops[j], {0, w}));
      best = std::max(best, prod);
    }
    EXPECT_NEAR(*r.vehicles[i].leader_amplification, best, 1e-9 * best) << "vehicle " << i + 1;
  }
}

// The operating range under a law: the verdicts at every steady flow of the
// leader's profile, each follower at its s*(v). IDM's string stability is the
// Wilson-Ward condition above, which for the standard driver fails below
// about 18.6 m/s and holds above: a dip from 24 to 16 m/s crosses it, one
// from 28 to 21 m/s does not. The range's verdict must be the condition's on
// its 33-speed grid (by hand), while the steady flow at U = 24 alone passes.
TEST(LawAnalysis, IdmOperatingRangeFollowsTheConditionAtEverySpeedOnTheWay) {
  const laws::Idm::Params p{1.0, 1.5, 33.3, 1.5, 2.0, 4.0};
  const auto condition = [&](double U) {
    const double ss = p.s0 + U * p.time_headway, s = ss / std::sqrt(1 - std::pow(U / p.v0, p.delta));
    const double fs = 2 * p.a_max * ss * ss / (s * s * s);
    const double fv = -p.a_max * (p.delta * std::pow(U / p.v0, p.delta - 1) / p.v0 + 2 * ss * p.time_headway / (s * s));
    const double fdv = p.a_max * ss * U / (s * s * std::sqrt(p.a_max * p.b_comf));
    return fv * fv / 2 - fdv * fv - fs;
  };
  for (const auto& [top, depth] : {std::pair{24.0, 8.0}, std::pair{28.0, 7.0}}) {
    const Scenario s =
        parse_scenario("[model]\nlaw = \"idm\"\n[leader]\nprofile = \"dip\"\nspeed = " + std::to_string(top) +
                           "\ndepth = " + std::to_string(depth) +
                           "\n[[vehicle]]\ncount = 2\na_max = 1\nb_comf = 1.5\nv0 = 33.3\n"
                           "time_headway = 1.5\ns0 = 2\ndelta = 4\ntau = 0\n",
                       "idm.toml");
    const OperatingRange r = analyze_law_operating_range(s);
    bool holds = true;
    for (int k = 0; k < 33; ++k) holds = holds && condition(top - depth + depth * k / 32.0) >= 0;
    EXPECT_EQ(r.string_stable, holds) << top;
    EXPECT_EQ(r.min_speed, top - depth);
    EXPECT_EQ(r.max_speed, top);
    EXPECT_TRUE(r.transient);  // a dip
    EXPECT_EQ(r.needs_simulation, !(r.locally_stable && r.non_oscillatory && r.string_stable));
    EXPECT_EQ(r.basis, SpacingBasis::Law);
    // The steady flow at the final speed alone is string stable in both.
    EXPECT_TRUE(analyze_law_linear(s.platoon, top).string_stable) << top;
    // The worst point's spacing is the law's s* at the worst speed.
    EXPECT_NEAR(r.worst_spacing, laws::Idm{}.equilibrium(p, r.worst_speed).spacing, 1e-9);
  }
}
