// The simulator with actuator lag (T a' = a_cmd - a) against independent
// computations: a closed-form solution, the limit T -> 0, and the empirical
// order of each method.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "ccfm/core/error.hpp"
#include "ccfm/io/scenario.hpp"
#include "ccfm/sim/simulate.hpp"
#include "sim_helpers.hpp"

using namespace ccfm;

namespace {
struct Accel : test::Trace {
  std::vector<double> a1;  // follower 1's acceleration at each step's end
  Accel() : Trace(2) {}
  void start(const StepData& s) override {
    Trace::start(s);
    a1.push_back(s.a1[1]);
  }
  void step(const StepData& s) override {
    Trace::step(s);
    a1.push_back(s.a1[1]);
  }
};

std::string lagged_follower(double alpha, double tau, double lag, double m, double l, double dv, double duration,
                            double step, const std::string& method) {
  std::string body = test::single_follower(alpha, tau, m, l, dv, duration, step, method);
  char extra[80];
  std::snprintf(extra, sizeof extra, "actuator_lag = %.17g\n", lag);
  body.insert(body.find("[simulation]"), extra);
  return body;
}
}  // namespace

// m = l = 0, tau = 0: the model is linear, and with the lag the relative speed
// obeys T v'' + v' + g v = 0 with v(0) = v0 and v'(0) = -a(0) = 0, solved in
// closed form (underdamped for 4 g T > 1). RK4 at h = 0.005 s errs by about
// h^4 |v''''| ~ 1e-9 of v0 per unit time; the adaptive run is held to 1e-10.
TEST(LagSimulation, LinearCaseMatchesTheClosedForm) {
  const double g = 1.0, T = 0.5, v0 = 0.8;  // 4 g T = 2: damped oscillation
  const double sigma = -1.0 / (2 * T), w = std::sqrt(4 * g * T - 1) / (2 * T);
  auto v_exact = [&](double t) { return v0 * std::exp(sigma * t) * (std::cos(w * t) - sigma / w * std::sin(w * t)); };
  // a = -v'
  auto a_exact = [&](double t) {
    return -v0 * std::exp(sigma * t) *
           (sigma * std::cos(w * t) - w * std::sin(w * t) - sigma * std::cos(w * t) -
            sigma * sigma / w * std::sin(w * t));
  };
  for (const std::string method : {"rk4", "adaptive"}) {
    Accel tr;
    simulate(test::make_scenario(lagged_follower(g, 0.0, T, 0, 0, -v0, 10, 0.005, method)), tr);
    double ev = 0, ea = 0;
    for (std::size_t k = 0; k < tr.t.size(); ++k) {
      ev = std::max(ev, std::abs(tr.v(1, k) - v_exact(tr.t[k])));
      ea = std::max(ea, std::abs(tr.a1[k] - a_exact(tr.t[k])));
    }
    EXPECT_LT(ev, 1e-8 * v0) << method;
    EXPECT_LT(ea, 1e-8 * v0) << method;
    EXPECT_EQ(tr.a1.front(), 0.0) << "the acceleration is a state: it starts at 0";
  }
}

// As T -> 0 the lagged run tends to the paper's model with an O(T) error
// (the command reaches the car about T late): halving T halves the largest
// gap in the relative speed over the run (same grid: the lag adds no cuts).
TEST(LagSimulation, VanishingLagTendsToThePapersModel) {
  auto run = [](double lag) {
    test::Trace tr(2);
    const std::string body = lag > 0 ? lagged_follower(0.2, 0.5, lag, 2, 1, -0.5, 8, 0.001, "rk4")
                                     : test::single_follower(0.2, 0.5, 2, 1, -0.5, 8, 0.001, "rk4");
    simulate(test::make_scenario(body), tr);
    return tr;
  };
  const test::Trace ref = run(0.0);
  auto gap = [&](double lag) {
    const test::Trace tr = run(lag);
    EXPECT_EQ(tr.t.size(), ref.t.size());
    double e = 0;
    for (std::size_t k = 0; k < std::min(tr.t.size(), ref.t.size()); ++k)
      e = std::max(e, std::abs(tr.v(1, k) - ref.v(1, k)));
    return e;
  };
  const double e1 = gap(0.02), e2 = gap(0.01), e3 = gap(0.005);
  EXPECT_NEAR(e1 / e2, 2.0, 0.2) << e1 << " " << e2;
  EXPECT_NEAR(e2 / e3, 2.0, 0.1) << e2 << " " << e3;
}

namespace {
// A smooth nonlinear case with lag: a sine leader, one delayed lagged follower,
// one lagged follower without delay behind it (the stage-coupled path), one
// without lag, and a delayed lagged tail (RK4's written-out path).
Scenario smooth_lagged(double step, const std::string& method, double tol = 1e-8) {
  char buf[900];
  std::snprintf(buf, sizeof buf,
                "m = 2.0\nl = 1.0\n[leader]\nspeed = 10\nprofile = \"sine\"\namplitude = 1.0\nperiod = 5\n"
                "[[vehicle]]\nalpha = 0.5\ntau = 0.5\nheadway = 20\nactuator_lag = 0.3\n"
                "[[vehicle]]\nalpha = 0.6\ntau = 0\nheadway = 20\nactuator_lag = 0.2\n"
                "[[vehicle]]\nalpha = 0.6\ntau = 0.25\nheadway = 20\n"
                "[[vehicle]]\nalpha = 0.5\ntau = 0.25\nheadway = 20\nactuator_lag = 0.1\n"
                "[simulation]\nduration = 10\nstep = %.17g\nmethod = \"%s\"\ntolerance = %.17g\n",
                step, method.c_str(), tol);
  return test::make_scenario(buf);
}

std::vector<double> final_speeds(const Scenario& s) {
  test::Trace tr(5);
  simulate(s, tr);
  return {tr.u[1].back(), tr.u[2].back(), tr.u[3].back(), tr.u[4].back()};
}

double max_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double e = 0;
  for (std::size_t i = 0; i < a.size(); ++i) e = std::max(e, std::abs(a[i] - b[i]));
  return e;
}
}  // namespace

TEST(LagSimulation, Rk4IsFourthOrderEulerFirstAndAdaptiveMeetsItsTolerance) {
  const auto ref = final_speeds(smooth_lagged(0.25 / 256, "rk4"));
  const double r1 = max_diff(final_speeds(smooth_lagged(0.05, "rk4")), ref);
  const double r2 = max_diff(final_speeds(smooth_lagged(0.025, "rk4")), ref);
  EXPECT_GE(std::log2(r1 / r2), 3.5) << r1 << " " << r2;
  const double e1 = max_diff(final_speeds(smooth_lagged(0.0125, "euler")), ref);
  const double e2 = max_diff(final_speeds(smooth_lagged(0.00625, "euler")), ref);
  EXPECT_NEAR(std::log2(e1 / e2), 1.0, 0.15) << e1 << " " << e2;
  // The adaptive method's tolerance is per unit time: 10 s at 1e-10.
  EXPECT_LT(max_diff(final_speeds(smooth_lagged(0.01, "adaptive", 1e-10)), ref), 1e-8);
}

TEST(LagSimulation, StepBeyondTheLagsStabilityIntervalIsRefused) {
  const std::string rk = lagged_follower(0.6, 0.5, 0.01, 2, 1, -0.5, 8, 0.03, "rk4");
  try {
    NullObserver none;
    simulate(test::make_scenario(rk), none);
    FAIL() << "accepted";
  } catch (const ValidationError& e) {
    EXPECT_NE(std::string(e.what()).find("actuator_lag"), std::string::npos) << e.what();
  }
  // The adaptive method chooses its own steps: the same lag runs.
  NullObserver none;
  const SimulationResult r =
      simulate(test::make_scenario(lagged_follower(0.6, 0.5, 0.01, 2, 1, -0.5, 8, 0.03, "adaptive")), none);
  EXPECT_EQ(r.stop.cause, StopCause::Completed);
}

// RK4 advances a delayed lagged follower by a written-out update unless the
// vehicle behind it has no delay (it then needs the stage states, and the
// generic stage loop runs). A trailing follower without delay cannot change
// the one ahead, so the two paths must agree to rounding.
TEST(LagSimulation, Rk4FastPathEqualsTheGenericStages) {
  const std::string one = lagged_follower(0.3, 0.45, 0.15, 2, 1, -0.8, 20, 0.01, "rk4");
  std::string two = one;
  two.insert(two.find("[simulation]"), "[[vehicle]]\nalpha = 0.4\ntau = 0\nheadway = 20\n");
  test::Trace a(2), b(3);
  simulate(test::make_scenario(one), a);
  simulate(test::make_scenario(two), b);
  ASSERT_EQ(a.t.size(), b.t.size());
  double e = 0;
  for (std::size_t k = 0; k < a.t.size(); ++k) e = std::max(e, std::abs(a.u[1][k] - b.u[1][k]));
  EXPECT_LT(e, 1e-12);
  EXPECT_GT(std::abs(a.u[1].back() - a.u[1].front()), 0.1);  // it moved
}

// A perturbed initial acceleration of a lagged follower: in the linear case
// (m = l = 0, tau = 0) v(0) = 0 and v'(0) = -a0, so v = -a0 e^{sigma t} sin(w t) / w.
TEST(LagSimulation, PerturbedInitialAccelerationMatchesTheClosedForm) {
  const double g = 1.0, T = 0.5, a0 = 0.3;
  const double sigma = -1.0 / (2 * T), w = std::sqrt(4 * g * T - 1) / (2 * T);
  std::string body = lagged_follower(g, 0.0, T, 0, 0, 0.0, 10, 0.005, "rk4");
  body.replace(body.find("speed = 0 }"), 11, "speed = 0, acceleration = 0.3 }");
  for (const std::string method : {"rk4", "adaptive", "euler"}) {
    std::string b = body;
    b.replace(b.find("method = \"rk4\""), 14, "method = \"" + method + "\"");
    Accel tr;
    simulate(test::make_scenario(b), tr);
    EXPECT_EQ(tr.a1.front(), a0) << method;
    double e = 0;
    for (std::size_t k = 0; k < tr.t.size(); ++k)
      e = std::max(e, std::abs(tr.v(1, k) + a0 * std::exp(sigma * tr.t[k]) * std::sin(w * tr.t[k]) / w));
    // Euler is first order: 0.005 s steps give ~1e-3 of a0 here.
    EXPECT_LT(e, method == "euler" ? 3e-3 * a0 : 1e-8 * a0) << method;
  }
  // Without a lag the acceleration is not a state: a located error.
  std::string nolag = test::single_follower(0.6, 0.5, 2, 1, 0.0, 8, 0.01, "rk4");
  nolag.replace(nolag.find("speed = 0 }"), 11, "speed = 0, acceleration = 0.3 }");
  NullObserver none;
  try {
    simulate(test::make_scenario(nolag), none);
    FAIL() << "accepted";
  } catch (const ValidationError& e) {
    EXPECT_NE(std::string(e.what()).find("simulation.perturbation.acceleration"), std::string::npos) << e.what();
  }
}
