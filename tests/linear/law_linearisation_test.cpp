// A law's linearisation by dual numbers, and the loop it gives the spectrum
// engine, against independent routes: GHR's closed forms (Lambert W, the
// paper's transfer function, analyze_linear) on random platoons, and for laws
// with a spacing policy the characteristic equation written out by hand here,
// the roots of the quadratic without delay and the argument principle.
#include "ccfm/linear/law_linearisation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "ccfm/core/error.hpp"
#include "ccfm/core/ranges.hpp"
#include "ccfm/linear/linear.hpp"
#include "ccfm/linear/string_stability.hpp"
#include "ccfm/model/laws/acc.hpp"
#include "ccfm/model/laws/ghr.hpp"
#include "ccfm/numerics/lambert_w.hpp"
#include "ccfm/numerics/spectrum.hpp"

using namespace ccfm;
using cd = std::complex<double>;

namespace {

// Toy laws with a spacing policy, written only here: one file's worth each.
// The linear constant-time-headway ACC law a = k1 (s - s0 - h v) + k2 dv.
struct LinearAcc {
  static constexpr std::string_view kName = "test_acc";
  struct Params {
    double k1, k2, s0, h;
  };
  static std::span<const LawParameter<Params>> parameters() { return {}; }
  template <class T>
  T acceleration(const Params& p, const LawInputs<T>& x) const {
    return p.k1 * (x.s - T(p.s0) - p.h * x.v) + p.k2 * x.dv;
  }
  EquilibriumSpacing equilibrium(const Params& p, double v) const { return EquilibriumSpacing::at(p.s0 + p.h * v); }
};
static_assert(Law<LinearAcc>);

// A law with undelayed damping and a nonlinear spacing term: a = c (s - s0)^2 / s + k dv - d v_now.
struct Damped {
  static constexpr std::string_view kName = "test_damped";
  struct Params {
    double c, s0, k, d;
  };
  static std::span<const LawParameter<Params>> parameters() { return {}; }
  template <class T>
  T acceleration(const Params& p, const LawInputs<T>& x) const {
    const T e = x.s - T(p.s0);
    return p.c * e * e / x.s + p.k * x.dv - p.d * x.v_now;
  }
  EquilibriumSpacing equilibrium(const Params&, double) const { return EquilibriumSpacing::none(); }
};

double rel(cd a, cd b) { return std::abs(a - b) / std::max(1.0, std::abs(b)); }

cd rightmost(const FollowerLoop& loop) { return characteristic_roots(follower_system(loop)).front().lambda; }

struct RandomGhr {
  std::mt19937_64 rng{20261222};
  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }
};

}  // namespace

// The partials of GHR by dual numbers against the derivatives of
// kappa alpha v^m dv / s^l taken by hand, at points off the equilibrium
// (dv != 0), where f_s and f_v do not vanish. The dual route rounds
// differently (a few operations): 1e-14 relative.
TEST(LawLinearisation, GhrPartialsAreTheHandDerivatives) {
  RandomGhr r;
  for (int trial = 0; trial < 200; ++trial) {
    const double m = r.uniform(-2, 2), l = r.uniform(0, 3), kappa = r.uniform(0.1, 3), alpha = r.uniform(0.1, 20);
    const double s = r.uniform(2, 80), v = r.uniform(0.5, 40), dv = r.uniform(-5, 5);
    const laws::Ghr ghr(m, l, kappa);
    const LawPartials d = law_partials(ghr, {alpha}, {s, v, dv, v});
    const double a = kappa * alpha * std::pow(v, m) * dv / std::pow(s, l);
    const auto near = [](double x, double y) { return std::abs(x - y) <= 1e-14 * std::max(1e-300, std::abs(y)); };
    EXPECT_PRED2(near, d.s, -l * a / s);
    EXPECT_PRED2(near, d.v, m * a / v);
    EXPECT_PRED2(near, d.dv, a / dv);
    EXPECT_EQ(d.v_now, 0.0);
  }
}

// The law object and the kernels' ccfm_acceleration give the same bits, so that
// the kernels can be written in terms of the law without changing any output.
TEST(LawLinearisation, GhrLawIsTheKernelBitForBit) {
  RandomGhr r;
  for (double m : {0.0, 1.0, 2.0, -1.0, 0.7})
    for (double l : {0.0, 1.0, 2.0, 1.3})
      for (int trial = 0; trial < 50; ++trial) {
        const double kappa = r.uniform(0.1, 3), alpha = r.uniform(0.1, 20);
        const double xs = r.uniform(0, 1000), xl = xs + r.uniform(1, 60), us = r.uniform(0, 40), ul = r.uniform(0, 40);
        const laws::Ghr ghr(m, l, kappa);
        EXPECT_EQ(ghr.acceleration({alpha}, LawInputs<double>{xl - xs, us, ul - us, us}),
                  ccfm_acceleration(kappa * alpha, Power(m), Power(l), us, ul, xs, xl));
      }
}

// The generic route (partials -> LinearDde -> spectrum engine) against GHR's
// closed forms on random platoons: the rightmost root against Lambert W, the
// transfer function against the paper's H, and, with actuator lag, against
// analyze_linear (whose lag route is the loop in relative speed, a different
// system for the same roots). Agreement to 1e-12: both are polished to ~1e-15;
// products g tau within 0.02 of 1/e are skipped, where the double root's
// conditioning (sqrt(eps)) and not the route decides.
TEST(LawLinearisation, GhrGenericRouteMatchesClosedFormsOnRandomPlatoons) {
  RandomGhr r;
  int compared = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const double m = std::round(r.uniform(-1.49, 2.49)), l = r.uniform(0, 2.5), kappa = r.uniform(0.2, 2);
    const double U = r.uniform(2, 35);
    std::vector<Vehicle> vs;
    for (int i = 0; i < 5; ++i)
      vs.emplace_back(r.uniform(0.2, 15), r.uniform(0.05, 2.5), r.uniform(5, 60),
                      trial % 3 == 0 ? r.uniform(0.05, 1) : 0.0);
    const Platoon platoon(m, l, kappa, vs);
    const PlatoonLinear lin = analyze_linear(platoon, U);
    const laws::Ghr ghr(m, l, kappa);
    for (std::size_t i = 1; i <= platoon.size(); ++i) {
      const Vehicle& v = platoon.follower(i);
      const FollowerLoop loop = follower_loop(ghr, {v.alpha}, v.headway, U, v.tau, v.actuator_lag);
      ASSERT_TRUE(loop.neutral_spacing());
      const double g = lin.vehicles[i - 1].gain;
      ASSERT_NEAR(loop.d.dv - loop.d.v, g, 1e-14 * g);
      if (std::abs(g * v.tau - 1 / std::numbers::e) < 0.02) continue;
      const cd root = rightmost(loop);
      EXPECT_LE(rel(root, lin.vehicles[i - 1].rightmost_root), 1e-12) << "trial " << trial << " vehicle " << i;
      if (v.actuator_lag == 0.0) {
        EXPECT_LE(rel(root, lambert_w(cd(-g * v.tau, 0), 0) / v.tau), 1e-12);
      }
      const DelayLoop closed{g, v.tau, v.actuator_lag};
      for (double w : {0.01, 0.3, 1.0, 4.0})
        EXPECT_LE(rel(speed_transfer(loop, cd(0, w)), speed_transfer(closed, cd(0, w))), 1e-13);
      ++compared;
    }
  }
  EXPECT_GT(compared, 200);  // the skip near 1/e takes few
}

// The linear ACC law: its partials are its coefficients, exactly; without
// delay its roots are those of lambda^2 + (k2 + k1 h) lambda + k1; with delay
// the rightmost root found solves the characteristic equation written out
// here, lambda^2 + e^{-lambda tau} ((k2 + k1 h) lambda + k1) = 0, and no root
// lies to its right (argument principle).
TEST(LawLinearisation, SpacingPolicyLawAgainstItsHandWrittenEquation) {
  const LinearAcc acc;
  const LinearAcc::Params p{0.3, 0.6, 4.0, 1.5};
  const double v = 20.0, s = acc.equilibrium(p, v).spacing;
  EXPECT_EQ(s, 34.0);
  FollowerLoop loop = follower_loop(acc, p, s, v, 0.0);
  EXPECT_EQ(loop.d.s, 0.3);
  EXPECT_DOUBLE_EQ(loop.d.v, -p.k1 * p.h);
  EXPECT_EQ(loop.d.dv, 0.6);
  EXPECT_EQ(loop.d.v_now, 0.0);
  EXPECT_FALSE(loop.neutral_spacing());

  const double b = p.k2 + p.k1 * p.h, c = p.k1;  // lambda^2 + b lambda + c
  const cd disc = std::sqrt(cd(b * b - 4 * c, 0));
  const cd q1 = (-b + disc) / 2.0, q2 = (-b - disc) / 2.0;
  const auto roots = characteristic_roots(follower_system(loop));
  ASSERT_EQ(roots.size(), 2u);
  EXPECT_LE(std::min(rel(roots[0].lambda, q1), rel(roots[0].lambda, q2)), 1e-13);
  EXPECT_LE(std::min(rel(roots[1].lambda, q1), rel(roots[1].lambda, q2)), 1e-13);

  for (double tau : {0.2, 0.8, 1.6}) {
    loop.tau = tau;
    const cd z = rightmost(loop);
    const cd by_hand = z * z + std::exp(-z * tau) * (b * z + c);
    EXPECT_LE(std::abs(by_hand), 1e-12 * (std::norm(z) + std::abs(b * z) + c)) << tau;
    EXPECT_LE(std::abs(characteristic_function(loop, z)), 1e-12 * (std::norm(z) + std::abs(b * z) + c));
    const LinearDde sys = follower_system(loop);
    EXPECT_EQ(count_roots_in_box(sys, z.real() + 1e-6, z.real() + 5, -20, 20), 0) << tau;
  }
  // The speed transfer at w -> 0 is 1 (a steady predecessor's speed is matched) and has the hand form.
  loop.tau = 0.8;
  EXPECT_NEAR(std::abs(speed_transfer(loop, cd(0, 1e-9))), 1.0, 1e-8);
  const cd jw(0, 0.7), E = std::exp(-jw * 0.8);
  EXPECT_LE(rel(speed_transfer(loop, jw), E * (p.k2 * jw + p.k1) / (jw * jw + E * (b * jw + c))), 1e-14);
}

// Undelayed damping (f_vnow) and actuator lag together: the system has three
// states (y, w, a), and its rightmost root solves
// (1 + T l) l^2 - f_vnow l - e^{-l tau} ((f_v - f_dv) l - f_s) = 0 with the
// partials of c (s - s0)^2 / s + k dv - d v_now taken by hand.
TEST(LawLinearisation, UndelayedDampingAndLag) {
  const Damped law;
  const Damped::Params p{0.8, 5.0, 0.5, 0.4};
  const double s = 12.0, v = 10.0;
  const FollowerLoop loop = follower_loop(law, p, s, v, 0.6, 0.3);
  const double fs = p.c * (1 - p.s0 * p.s0 / (s * s));
  EXPECT_NEAR(loop.d.s, fs, 1e-15);
  EXPECT_EQ(loop.d.v, 0.0);
  EXPECT_EQ(loop.d.dv, p.k);
  EXPECT_EQ(loop.d.v_now, -p.d);
  const LinearDde sys = follower_system(loop);
  ASSERT_EQ(sys.states(), 3u);
  const cd z = characteristic_roots(sys).front().lambda;
  const double T = 0.3, tau = 0.6;
  const cd by_hand = (1.0 + T * z) * z * z + p.d * z - std::exp(-z * tau) * (-p.k * z - fs);
  EXPECT_LE(std::abs(by_hand), 1e-12 * (std::abs(z * z) * (1 + T * std::abs(z)) + 1));
  EXPECT_EQ(count_roots_in_box(sys, z.real() + 1e-6, z.real() + 5, -30, 30), 0);
}

// The generic verdicts against GHR's closed forms on random platoons with and
// without lag: local stability, non-oscillation and string stability, the
// rate, and sup |H| against peak_gain. Loops whose gain is within 1e-6
// (relative) of a threshold are skipped: there the verdict is the tolerance's.
TEST(LoopAnalysis, GhrVerdictsMatchTheClosedForms) {
  RandomGhr r;
  int compared = 0, string_unstable = 0, oscillatory = 0, unstable = 0;
  for (int trial = 0; trial < 80; ++trial) {
    const double m = std::round(r.uniform(-1.49, 2.49)), l = r.uniform(0, 2.5), kappa = r.uniform(0.2, 2);
    const double U = r.uniform(2, 35);
    std::vector<Vehicle> vs;
    for (int i = 0; i < 4; ++i)
      vs.emplace_back(r.uniform(0.2, 15), r.uniform(0.05, 2.5), r.uniform(5, 60),
                      trial % 2 == 0 ? r.uniform(0.05, 1) : 0.0);
    const Platoon platoon(m, l, kappa, vs);
    const PlatoonLinear lin = analyze_linear(platoon, U, LinearOptions{false});
    const laws::Ghr ghr(m, l, kappa);
    for (std::size_t i = 1; i <= platoon.size(); ++i) {
      const Vehicle& v = platoon.follower(i);
      const VehicleLinear& c = lin.vehicles[i - 1];
      const double T = v.actuator_lag;
      bool near = false;
      for (double th : {non_oscillatory_gain(v.tau, T), string_stable_gain(v.tau, T), critical_gain(v.tau, T)})
        near = near || std::abs(c.gain / th - 1) < 1e-6;
      if (near) continue;
      const LoopAnalysis a = analyze_loop(follower_loop(ghr, {v.alpha}, v.headway, U, v.tau, T));
      EXPECT_EQ(a.locally_stable, c.locally_stable) << trial << " " << i;
      EXPECT_EQ(a.non_oscillatory, c.non_oscillatory) << trial << " " << i;
      EXPECT_EQ(a.string_stable, c.string_stable) << trial << " " << i;
      EXPECT_NEAR(a.convergence_rate, c.convergence_rate, 1e-10 * std::max(1.0, std::abs(c.convergence_rate)));
      if (c.locally_stable) {
        ASSERT_TRUE(a.peak);
        const GainPeak closed = peak_gain({c.gain, v.tau, T});
        EXPECT_NEAR(a.peak->gain, closed.gain, 1e-9 * closed.gain) << trial << " " << i;
      } else {
        EXPECT_FALSE(a.peak);
      }
      ++compared;
      string_unstable += c.locally_stable && !c.string_stable;
      oscillatory += !c.non_oscillatory;
      unstable += !c.locally_stable;
    }
  }
  EXPECT_GT(compared, 300);
  EXPECT_GT(string_unstable, 20);  // every regime is exercised
  EXPECT_GT(oscillatory, 50);
  EXPECT_GT(unstable, 20);
}

// The linear ACC law without delay or lag, where everything is exact:
// D = lambda^2 + b lambda + k1 with b = k2 + k1 h, so the loop is stable for
// every positive gain, non-oscillatory iff b^2 >= 4 k1, and
// |D|^2 - |N|^2 = w^4 + w^2 (b^2 - 2 k1 - k2^2), so string stable iff
// b^2 - 2 k1 - k2^2 = k1 (k1 h^2 + 2 k2 h - 2) >= 0. The reported peak is a
// stationary point of |H|^2 = (k1^2 + k2^2 w^2) / ((k1 - w^2)^2 + b^2 w^2).
TEST(LoopAnalysis, SpacingPolicyVerdictsAreTheExactConditions) {
  RandomGhr r;
  int string_unstable = 0, oscillatory = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const LinearAcc::Params p{r.uniform(0.02, 2), r.uniform(0.02, 2), 4.0, r.uniform(0.1, 3)};
    const double b = p.k2 + p.k1 * p.h, margin = p.k1 * p.h * p.h + 2 * p.k2 * p.h - 2, disc = b * b - 4 * p.k1;
    if (std::abs(margin) < 1e-6 || std::abs(disc) < 1e-6 * b * b) continue;
    const LoopAnalysis a = analyze_loop(follower_loop(LinearAcc{}, p, p.s0 + p.h * 15, 15.0, 0.0));
    ASSERT_TRUE(a.locally_stable);
    EXPECT_EQ(a.non_oscillatory, disc >= 0) << trial;
    EXPECT_EQ(a.string_stable, margin >= 0) << trial << " margin " << margin;
    ASSERT_TRUE(a.peak);
    if (margin < 0) {
      const double w = a.peak->frequency, k1 = p.k1, k2 = p.k2;
      const double num = k1 * k1 + k2 * k2 * w * w, den = (k1 - w * w) * (k1 - w * w) + b * b * w * w;
      EXPECT_NEAR(a.peak->gain, std::sqrt(num / den), 1e-12);
      // d/dw (num / den) = 0 at the peak: num' den - num den' = 0.
      const double dnum = 2 * k2 * k2 * w, dden = -4 * w * (k1 - w * w) + 2 * b * b * w;
      EXPECT_NEAR((dnum * den - num * dden) / (den * den), 0.0, 1e-6 * num / den / w);
      EXPECT_GT(a.peak->gain, 1.0);
    } else {
      EXPECT_NEAR(a.peak->gain, 1.0, 1e-12);
    }
    string_unstable += margin < 0;
    oscillatory += disc < 0;
  }
  EXPECT_GT(string_unstable, 30);
  EXPECT_GT(oscillatory, 30);
}

// With delay the ACC loop's stability against the argument principle: no root
// in the right half-plane exactly when analyze_loop says stable.
TEST(LoopAnalysis, DelayedSpacingPolicyStabilityAgainstTheArgumentPrinciple) {
  RandomGhr r;
  int stable = 0, unstable = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const LinearAcc::Params p{r.uniform(0.05, 1.5), r.uniform(0.05, 1.5), 4.0, r.uniform(0.3, 2.5)};
    const FollowerLoop loop = follower_loop(LinearAcc{}, p, p.s0 + p.h * 15, 15.0, r.uniform(0.1, 1.5));
    const LoopAnalysis a = analyze_loop(loop);
    if (std::abs(a.rightmost_root.real()) < 1e-3) continue;  // the box edge would pass through a root
    const int right = count_roots_in_box(follower_system(loop), 0.0, 20.0, -40.0, 40.0);
    EXPECT_EQ(right == 0, a.locally_stable) << trial;
    (a.locally_stable ? stable : unstable)++;
  }
  EXPECT_GT(stable, 5);
  EXPECT_GT(unstable, 5);
}

// With delay, string stability is decided away from w = 0 too: the verdict and
// sup |H| against a dense linear scan (10^5 points up to 40 rad/s, beyond which
// |H| < 1 for these gains) of H written out by hand,
// H = E (k2 jw + k1) / (-w^2 + E ((k2 + k1 h) jw + k1)). Cases where the
// low-frequency condition k1 h^2 + 2 k2 h >= 2 holds but a resonance above 1
// appears (the delay's doing) must occur, so that the scan is what decides.
TEST(LoopAnalysis, DelayedSpacingPolicyStringStabilityAgainstADenseScan) {
  RandomGhr r;
  int decided_by_resonance = 0, compared = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const LinearAcc::Params p{r.uniform(0.05, 1.0), r.uniform(0.05, 1.5), 4.0, r.uniform(0.8, 3)};
    const double tau = r.uniform(0.05, 0.8), b = p.k2 + p.k1 * p.h;
    const LoopAnalysis a = analyze_loop(follower_loop(LinearAcc{}, p, p.s0 + p.h * 15, 15.0, tau));
    if (!a.locally_stable) continue;
    double sup = 1.0;
    for (int k = 1; k <= 100000; ++k) {
      const cd jw(0, 40.0 * k / 100000), E = std::exp(-jw * tau);
      sup = std::max(sup, std::abs(E * (p.k2 * jw + p.k1) / (jw * jw + E * (b * jw + p.k1))));
    }
    if (std::abs(sup - 1) < 1e-3) continue;  // the dense grid's own resolution decides there
    EXPECT_EQ(a.string_stable, sup <= 1) << trial << " sup " << sup;
    EXPECT_NEAR(a.peak->gain, sup, 1e-5 * sup) << trial;
    decided_by_resonance += sup > 1 && p.k1 * p.h * p.h + 2 * p.k2 * p.h >= 2;
    ++compared;
  }
  EXPECT_GT(compared, 50);
  EXPECT_GT(decided_by_resonance, 3);
}

// A law's table is what validation uses: GHR's alpha range is Vehicle's, and
// the ACC law's table refuses what Platoon refuses (a negative k1).
TEST(LawTable, RangesAreTheValidatedOnes) {
  const auto& alpha = laws::Ghr::parameters()[0];
  EXPECT_EQ(alpha.key, "alpha");
  for (double a : {ranges::kAlphaMin, 1.0, ranges::kAlphaMax}) {
    EXPECT_TRUE(alpha.admits(a)) << a;
    EXPECT_NO_THROW(Vehicle(a, 0.5, 20.0));
  }
  for (double a : {ranges::kAlphaMin / 2, 2 * ranges::kAlphaMax, 0.0, std::nan("")}) {
    EXPECT_FALSE(alpha.admits(a)) << a;
    EXPECT_THROW(Vehicle(a, 0.5, 20.0), ValidationError) << a;
  }
  const auto acc = laws::Acc::parameters();
  ASSERT_EQ(acc.size(), 4u);
  EXPECT_FALSE(acc[0].admits(0.0));  // k1 > 0: without it the spacing has no pull
  EXPECT_TRUE(acc[1].admits(0.0));   // k2 >= 0
  EXPECT_EQ(acc[2].default_value, 2.0);
}
