// The custom law: the expression engine against C++ written out, the built-in
// laws written as expressions against the compiled ones (analysis and
// simulation to 1e-12, so that each checks the other), and the delayed OVM in
// Bando's form a = alpha (V(s(t - tau)) - v(t)), whose Hopf boundary follows in
// closed form from the law alone: D(lambda) = lambda^2 + alpha lambda + alpha V' e^{-lambda tau},
// at j w: w^4 + alpha^2 w^2 = (alpha V')^2 and w tau = atan(alpha / w); with kappa
// scaling the law the crossing frequency solves w = V' sin(w tau), whatever kappa.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "ccfm/core/error.hpp"
#include "ccfm/core/expression.hpp"
#include "ccfm/io/scenario.hpp"
#include "ccfm/linear/law_analysis.hpp"
#include "ccfm/nonlinear/boundary.hpp"
#include "ccfm/sim/output.hpp"

using namespace ccfm;

namespace {
double eval(const std::string& text, std::vector<double> x = {}) {
  std::vector<std::string> names;
  for (std::size_t i = 0; i < x.size(); ++i) names.push_back(std::string(1, static_cast<char>('a' + i)));
  return Expression(text, names).evaluate(x.data());
}
std::string error_of(const std::string& text) {
  try {
    Expression(text, {"s", "v"});
  } catch (const ExpressionError& e) {
    return e.what();
  }
  return "(no error)";
}
}  // namespace

TEST(Expression, PrecedenceAssociativityAndFunctions) {
  EXPECT_DOUBLE_EQ(eval("1 + 2 * 3"), 7);
  EXPECT_DOUBLE_EQ(eval("(1 + 2) * 3"), 9);
  EXPECT_DOUBLE_EQ(eval("2 ^ 3 ^ 2"), 512);  // right-associative
  EXPECT_DOUBLE_EQ(eval("-2 ^ 2"), -4);      // -(2^2)
  EXPECT_DOUBLE_EQ(eval("8 / 4 / 2"), 1);    // left-associative
  EXPECT_DOUBLE_EQ(eval("1 - 2 - 3"), -4);
  EXPECT_DOUBLE_EQ(eval("2e-1 * 10"), 2);
  EXPECT_DOUBLE_EQ(eval("a * tanh(b) + exp(a) - log(b) + sqrt(a) + abs(-b)", {0.3, 1.7}),
                   0.3 * std::tanh(1.7) + std::exp(0.3) - std::log(1.7) + std::sqrt(0.3) + 1.7);
  EXPECT_DOUBLE_EQ(eval("min(a, b) + max(a, b) + pow(b, a)", {0.3, 1.7}), 0.3 + 1.7 + std::pow(1.7, 0.3));
  EXPECT_DOUBLE_EQ(eval("a^2", {-3}), 9);  // a constant exponent keeps a negative base
}

TEST(Expression, DualNumbersDifferentiateExactly) {
  const Expression e("s^2 * tanh(v) / (1 + s)", {"s", "v"});
  const double s = 1.3, v = 0.4;
  const Dual3 x[2] = {Dual3::variable(s, 1, 0, 0), Dual3::variable(v, 0, 1, 0)};
  const Dual3 r = e.evaluate(x);
  const double t = std::tanh(v);
  EXPECT_NEAR(r.value(), s * s * t / (1 + s), 1e-15);
  EXPECT_NEAR(r[1], t * (2 * s * (1 + s) - s * s) / ((1 + s) * (1 + s)), 1e-14);            // d/ds
  EXPECT_NEAR(r[2], s * s * (1 - t * t) / (1 + s), 1e-14);                                  // d/dv
  EXPECT_NEAR(r[3], (2 * s * (1 + s) - s * s) / ((1 + s) * (1 + s)) * (1 - t * t), 1e-14);  // d2/ds dv
}

TEST(Expression, ErrorsNameTheColumnAndTheKnownNames) {
  EXPECT_EQ(error_of("s + "), "column 5: expected a number, a name or '(' here, found the end");
  EXPECT_EQ(error_of("s * (v + 1"), "column 5: this '(' is not closed");
  EXPECT_EQ(error_of("s $ v"), "column 3: unexpected '$' after a complete expression");
  EXPECT_NE(error_of("2*q").find("column 3: unknown name \"q\" (known: s, v, tanh(), exp()"), std::string::npos);
  EXPECT_NE(error_of("foo(s)").find("column 1: unknown function \"foo\""), std::string::npos);
  EXPECT_NE(error_of("min(s)").find("min() takes 2 arguments"), std::string::npos);
  EXPECT_EQ(error_of("   "), "column 1: empty expression");
}

namespace {
// Each built-in law and the same law as an expression, in one scenario text each.
struct Pair {
  std::string builtin, custom;
};
const std::string kLeader =
    "[leader]\nprofile = \"dip\"\nspeed = 20\ndepth = 2\n[simulation]\nduration = 40\nstep = 0.01\n";
const std::vector<Pair> kPairs{
    {"[model]\nlaw = \"acc\"\n" + kLeader +
         "[[vehicle]]\ncount = 3\nk1 = 0.2\nk2 = 0.6\ns0 = 3\ntime_headway = 1.4\ntau = 0.3\n",
     "[model]\nlaw = \"custom\"\nacceleration = \"k1*(s - s0 - th*v) + k2*dv\"\n[model.parameters]\nk1 = 0.2\n"
     "k2 = 0.6\ns0 = 3\nth = 1.4\n" +
         kLeader + "[[vehicle]]\ncount = 3\ntau = 0.3\n"},
    {"[model]\nlaw = \"ovm\"\n" + kLeader +
         "[[vehicle]]\ncount = 3\nalpha = 1.5\nv_max = 30\ns_c = 20\nw = 15\ntau = 0.3\n",
     "[model]\nlaw = \"custom\"\nacceleration = \"alpha*(vm/2*(tanh((s - sc)/w) + tanh(sc/w)) - v)\"\n"
     "[model.parameters]\nalpha = 1.5\nvm = 30\nsc = 20\nw = 15\n" +
         kLeader + "[[vehicle]]\ncount = 3\ntau = 0.3\n"},
    {"[model]\nlaw = \"idm\"\n" + kLeader +
         "[[vehicle]]\ncount = 3\na_max = 1.2\nb_comf = 1.8\nv0 = 30\ntime_headway = 1.2\ns0 = 3\ntau = 0.3\n",
     "[model]\nlaw = \"custom\"\nacceleration = \"a*(1 - (v/v0)^4 - ((s0 + v*T - v*dv/(2*sqrt(a*b)))/s)^2)\"\n"
     "[model.parameters]\na = 1.2\nb = 1.8\nv0 = 30\nT = 1.2\ns0 = 3\n" +
         kLeader + "[[vehicle]]\ncount = 3\ntau = 0.3\n"},
};
double rel(double a, double b) { return std::abs(a - b) / std::max(1.0, std::abs(b)); }
}  // namespace

TEST(CustomLaw, EachBuiltinLawAsAnExpressionAnalysesAlike) {
  for (const Pair& p : kPairs) {
    const Scenario a = parse_scenario(p.builtin, "a.toml"), b = parse_scenario(p.custom, "b.toml");
    EXPECT_EQ(b.platoon.law_name(), "custom");
    EXPECT_NEAR(b.platoon.follower(1).headway, a.platoon.follower(1).headway, 1e-12 * a.platoon.follower(1).headway);
    const PlatoonLawLinear x = analyze_law_linear(a.platoon, 20), y = analyze_law_linear(b.platoon, 20);
    for (std::size_t i = 0; i < 3; ++i) {
      const VehicleLawLinear &u = x.vehicles[i], &w = y.vehicles[i];
      EXPECT_LT(rel(w.equilibrium_spacing, u.equilibrium_spacing), 1e-12) << a.platoon.law_name();
      EXPECT_LT(rel(w.partials.s, u.partials.s), 1e-12) << a.platoon.law_name();
      EXPECT_LT(rel(w.partials.v, u.partials.v), 1e-12) << a.platoon.law_name();
      EXPECT_LT(rel(w.partials.dv, u.partials.dv), 1e-12) << a.platoon.law_name();
      EXPECT_LT(rel(w.loop.rightmost_root.real(), u.loop.rightmost_root.real()), 1e-12) << a.platoon.law_name();
      ASSERT_EQ(w.kappa_cr.has_value(), u.kappa_cr.has_value());
      if (u.kappa_cr) {
        EXPECT_LT(rel(*w.kappa_cr, *u.kappa_cr), 1e-12) << a.platoon.law_name();
      }
    }
    const BoundaryAnalysis ba = analyze_boundary(a.platoon, 20), bb = analyze_boundary(b.platoon, 20);
    EXPECT_LT(std::abs(bb.c1 - ba.c1), 1e-12 * std::max(1.0, std::abs(ba.c1))) << a.platoon.law_name();
  }
}

// Same steps, same law: the trajectories agree to 1e-12 (m, m/s) at every sample.
TEST(CustomLaw, EachBuiltinLawAsAnExpressionSimulatesAlike) {
  for (const Pair& p : kPairs) {
    const Scenario a = parse_scenario(p.builtin, "a.toml"), b = parse_scenario(p.custom, "b.toml");
    TrajectoryRecorder ra(0.1), rb(0.1);
    ASSERT_EQ(simulate(a, ra).stop.cause, StopCause::Completed);
    ASSERT_EQ(simulate(b, rb).stop.cause, StopCause::Completed);
    ASSERT_EQ(ra.time.size(), rb.time.size());
    double worst = 0;
    for (std::size_t k = 0; k < ra.position.size(); ++k)
      worst = std::max({worst, std::abs(ra.position[k] - rb.position[k]), std::abs(ra.speed[k] - rb.speed[k])});
    EXPECT_LT(worst, 1e-12) << a.platoon.law_name();
  }
}

TEST(CustomLaw, BandosDelayedOvmHasItsClosedFormHopfBoundary) {
  const double alpha = 1.2, vm = 30, sc = 20, w = 15, U = 18;
  const std::string text =
      "[model]\nlaw = \"custom\"\nacceleration = \"alpha*(vm/2*(tanh((s - sc)/w) + tanh(sc/w)) - v_now)\"\n"
      "[model.parameters]\nalpha = 1.2\nvm = 30\nsc = 20\nw = 15\n[leader]\nspeed = 18\n[[vehicle]]\ntau = 0.3\n";
  const Scenario s = parse_scenario(text, "bando.toml");
  const double z = 2 * U / vm - std::tanh(sc / w), sstar = sc + w * std::atanh(z);
  const double c = std::cosh((sstar - sc) / w), V1 = vm / (2 * w * c * c);
  // tau_cr at kappa = 1.
  const double om = std::sqrt((-alpha * alpha + std::sqrt(std::pow(alpha, 4) + 4 * alpha * alpha * V1 * V1)) / 2);
  const double tau_cr = std::atan(alpha / om) / om;
  const PlatoonLawLinear r = analyze_law_linear(s.platoon, U);
  EXPECT_NEAR(r.vehicles[0].equilibrium_spacing, sstar, 1e-9);
  EXPECT_NEAR(r.vehicles[0].partials.v_now, -alpha, 1e-14);
  ASSERT_TRUE(r.vehicles[0].tau_cr);
  EXPECT_NEAR(*r.vehicles[0].tau_cr, tau_cr, 1e-10 * tau_cr);
  // With kappa scaling the law, the crossing frequency does not depend on kappa:
  // w = V' sin(w tau), which has a root only for V' tau > 1. Here V' tau < 1: small
  // gains are stable (damping kappa alpha (1 - V' tau)) and no gain crosses, so
  // there is no kappa_cr and no Hopf point, however large kappa.
  ASSERT_LT(V1 * 0.3, 1.0);
  EXPECT_FALSE(r.vehicles[0].kappa_cr);
  for (const double kappa : {1e-3, 1.0, 1e3})
    EXPECT_TRUE(analyze_law_linear(Platoon(*s.platoon.other_law(), kappa, s.platoon.followers()), U).locally_stable);
  EXPECT_THROW(analyze_boundary(s.platoon, U), InputError);
  // With tau = 1.5 (V' tau > 1) small gains are unstable, and above the crossing
  // c* = w^2 / (alpha V' cos(w tau)), w = V' sin(w tau), the loop is stable: a
  // crossing that stabilises, which is not a kappa_cr.
  const double tau = 1.5;
  ASSERT_GT(V1 * tau, 1.0);
  double lo = 1e-6, hi = std::numbers::pi / tau;  // w - V' sin(w tau): < 0 just above 0, > 0 at pi / tau
  for (int it = 0; it < 200; ++it) {
    const double m = 0.5 * (lo + hi);
    (m - V1 * std::sin(m * tau) < 0 ? lo : hi) = m;
  }
  const double wc = 0.5 * (lo + hi), cstar = wc * wc / (alpha * V1 * std::cos(wc * tau));
  ASSERT_GT(cstar, 0.0);
  std::vector<Vehicle> slow = s.platoon.followers();
  slow[0].tau = tau;
  auto at = [&](double kappa) {
    return analyze_law_linear(Platoon(*s.platoon.other_law(), kappa, slow), U).vehicles[0];
  };
  EXPECT_FALSE(at(1e-3).loop.locally_stable);
  EXPECT_FALSE(at(cstar * (1 - 1e-3)).loop.locally_stable);
  EXPECT_TRUE(at(cstar * (1 + 1e-3)).loop.locally_stable);
  EXPECT_FALSE(at(1.0).kappa_cr);
}

// The same law simulated: v_now is the speed at the stage's own time, not
// delayed. Linearised at s*, a follower's speed deviation obeys
//   lambda^2 + alpha lambda + alpha V' e^{-lambda tau} = 0,
// solved here by Newton from the undelayed pair (the root the delay moves
// continuously from: the rightmost at tau = 0.3 s). Taking v_now delayed would
// put e^{-lambda tau} on alpha lambda too: another root (measured: Re 0.20
// apart). A 1 cm/s kick leaves the linear regime's rate and frequency in the
// first two peaks of the speed deviation after 4 s (the kick's quadratic
// terms, 1e-2 of the amplitude, decay twice as fast): measured 1.2e-6 of
// |lambda| with rk4, 3.2e-6 adaptive, 3.8e-4 euler at 0.001 s (first order);
// tolerances 2e-5 and 2e-3.
TEST(CustomLaw, VNowIsTheUndelayedSpeedInEverySimulation) {
  const double alpha = 1.2, vm = 30, sc = 20, w = 15, U = 18, tau = 0.3;
  const double z = 2 * U / vm - std::tanh(sc / w), c = std::cosh(std::atanh(z));
  const double V1 = vm / (2 * w * c * c);
  using cd = std::complex<double>;
  cd lam = cd(-alpha, std::sqrt(4 * alpha * V1 - alpha * alpha)) / 2.0;
  for (int it = 0; it < 50; ++it) {
    const cd E = std::exp(-lam * tau);
    const cd f = lam * lam + alpha * lam + alpha * V1 * E, df = 2.0 * lam + alpha - tau * alpha * V1 * E;
    lam -= f / df;
  }
  ASSERT_LT(std::abs(lam * lam + alpha * lam + alpha * V1 * std::exp(-lam * tau)), 1e-13);
  for (const std::string method : {"rk4", "adaptive", "euler"}) {
    SCOPED_TRACE(method);
    const std::string text =
        "[model]\nlaw = \"custom\"\nacceleration = \"alpha*(vm/2*(tanh((s - sc)/w) + tanh(sc/w)) - v_now)\"\n"
        "[model.parameters]\nalpha = 1.2\nvm = 30\nsc = 20\nw = 15\n[leader]\nspeed = 18\n[[vehicle]]\ntau = 0.3\n"
        "[simulation]\nduration = 30\ntolerance = 1e-11\nmethod = \"" +
        method + "\"\nstep = " + (method == "euler" ? "0.001" : "0.01") +
        "\nperturbation = { vehicle = 1, speed = -0.01 }\n";
    const Scenario s = parse_scenario(text, "v_now.toml");
    TrajectoryRecorder rec(method == "euler" ? 0.001 : 0.01);
    ASSERT_EQ(simulate(s, rec).stop.cause, StopCause::Completed);
    // The maxima of the deviation |e| after the first 4 s, each refined by a parabola through its samples.
    const std::size_t V = rec.vehicles();
    std::vector<double> t_peak, e_peak;
    for (std::size_t k = 1; k + 1 < rec.time.size(); ++k) {
      const double a = rec.speed[(k - 1) * V + 1] - U, b = rec.speed[k * V + 1] - U, d = rec.speed[(k + 1) * V + 1] - U;
      if (rec.time[k] < 4 || !(b > a && b >= d)) continue;
      const double h = rec.time[k + 1] - rec.time[k], off = 0.5 * (a - d) / (a - 2 * b + d);
      t_peak.push_back(rec.time[k] + off * h);
      e_peak.push_back(b - 0.25 * (a - d) * off);
    }
    ASSERT_GE(t_peak.size(), 2u);
    const double period = t_peak[1] - t_peak[0], rate = std::log(e_peak[1] / e_peak[0]) / period;
    const double tol = method == "euler" ? 2e-3 : 2e-5;
    EXPECT_NEAR(rate, lam.real(), tol * std::abs(lam));
    EXPECT_NEAR(2 * std::numbers::pi / period, lam.imag(), tol * std::abs(lam));
  }
}

TEST(CustomLaw, ScenarioErrorsAndTheWrittenFormReadBack) {
  const std::string ok = kPairs[0].custom;
  const Scenario s = parse_scenario(ok, "c.toml");
  const Scenario r = parse_scenario(to_toml(s), "r.toml");
  EXPECT_EQ(to_toml(r), to_toml(s));
  EXPECT_EQ(r.platoon.followers(), s.platoon.followers());
  auto error = [](const std::string& text) {
    try {
      parse_scenario(text, "c.toml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  std::string typo = ok;
  typo.replace(typo.find("k2*dv"), 5, "k2*dx");
  EXPECT_NE(error(typo).find("c.toml:3:41: model.acceleration = k1*(s - s0 - th*v) + k2*dx: unknown name \"dx\""),
            std::string::npos)
      << error(typo);
  std::string range = ok;
  range.replace(range.find("k1 = 0.2"), 8, "k1 = { default = 0.2, min = 0.5 }");
  EXPECT_NE(error(range).find("c.toml:5:18: model.parameters.k1.default = 0.2: must be >= 0.5"), std::string::npos)
      << error(range);
  std::string taken = ok;
  taken.replace(taken.find("k1 = 0.2"), 8, "tau = 0.2");
  EXPECT_NE(error(taken).find("model.parameters.tau: the name is taken"), std::string::npos) << error(taken);
  EXPECT_EQ(error(ok + "k1 = -1\n"), "(no error)");  // a vehicle's own k1, any value: no range declared
  EXPECT_NE(
      error("[model]\nlaw = \"custom\"\n" + kLeader + "[[vehicle]]\ntau = 0.3\n").find("model.acceleration: missing"),
      std::string::npos);
}
