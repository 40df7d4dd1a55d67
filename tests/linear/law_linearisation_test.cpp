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

#include "ccfm/linear/linear.hpp"
#include "ccfm/linear/string_stability.hpp"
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
