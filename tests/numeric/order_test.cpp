// Empirical orders of the steppers: error against a much finer run, ratio of
// errors when halving the step (as Boost.Odeint's test/numeric does).
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>

#include "../sim_helpers.hpp"
#include "ccfm/simulate.hpp"

using namespace ccfm;

namespace {
// A smooth case: two followers (tau 0.5 and 0.25 s, both multiples of every
// step used) behind a sine leader, from equilibrium.
Scenario smooth(double step, const std::string& method, double tol = 1e-8) {
  char buf[600];
  std::snprintf(buf, sizeof buf,
                "m = 2.0\nl = 1.0\n[leader]\nspeed = 10\nprofile = \"sine\"\namplitude = 1.0\nperiod = 5\n"
                "[[vehicle]]\nalpha = 0.5\ntau = 0.5\nheadway = 20\n[[vehicle]]\nalpha = 0.6\ntau = 0.25\n"
                "headway = 20\n[simulation]\nduration = 10\nstep = %.17g\nmethod = \"%s\"\ntolerance = %.17g\n",
                step, method.c_str(), tol);
  return test::make_scenario(buf);
}

// Speeds at multiples of 0.05 s.
std::map<long, std::vector<double>> speeds(const Scenario& s) {
  test::Trace tr(3);
  simulate(s, tr);
  std::map<long, std::vector<double>> out;
  for (std::size_t k = 0; k < tr.t.size(); ++k) {
    const double q = tr.t[k] / 0.05;
    if (std::abs(q - std::round(q)) < 1e-9) out[std::lround(q)] = {tr.u[1][k], tr.u[2][k]};
  }
  return out;
}

double max_error(const std::map<long, std::vector<double>>& a, const std::map<long, std::vector<double>>& ref) {
  double e = 0;
  for (const auto& [k, v] : a) {
    auto it = ref.find(k);
    if (it == ref.end()) continue;
    for (std::size_t j = 0; j < v.size(); ++j) e = std::max(e, std::abs(v[j] - it->second[j]));
  }
  return e;
}
}  // namespace

TEST(Order, Rk4IsFourthOrder) {
  const auto ref = speeds(smooth(0.5 / 512, "rk4"));
  const double e1 = max_error(speeds(smooth(0.05, "rk4")), ref);
  const double e2 = max_error(speeds(smooth(0.025, "rk4")), ref);
  const double e3 = max_error(speeds(smooth(0.0125, "rk4")), ref);
  const double p1 = std::log2(e1 / e2), p2 = std::log2(e2 / e3);
  RecordProperty("order_rk4", std::to_string(p2));
  EXPECT_GE(p1, 3.5) << e1 << " " << e2;
  EXPECT_GE(p2, 3.5) << e2 << " " << e3;
  EXPECT_LT(e3, 1e-6);
}

TEST(Order, PaperEulerIsFirstOrder) {
  const auto ref = speeds(smooth(0.5 / 512, "rk4"));
  const double e1 = max_error(speeds(smooth(0.0125, "euler")), ref);
  const double e2 = max_error(speeds(smooth(0.00625, "euler")), ref);
  const double e3 = max_error(speeds(smooth(0.003125, "euler")), ref);
  const double p1 = std::log2(e1 / e2), p2 = std::log2(e2 / e3);
  EXPECT_NEAR(p1, 1.0, 0.15) << e1 << " " << e2;
  EXPECT_NEAR(p2, 1.0, 0.15) << e2 << " " << e3;
}

TEST(Order, AdaptiveMeetsItsToleranceAndStepsOntoDiscontinuities) {
  // A delay that no fixed step divides (pi/7): the adaptive method steps onto
  // the jumps at k tau; compare with RK4 at a step that divides tau exactly.
  const double tau = std::numbers::pi / 7;
  std::map<double, double> err;
  test::Trace ref(2);
  simulate(test::make_scenario(test::single_follower(0.6, tau, 2, 1, -0.5, 20, tau / 400)), ref);
  for (double tol : {1e-6, 1e-9}) {
    std::string body = test::single_follower(0.6, tau, 2, 1, -0.5, 20, 0.01, "adaptive");
    char t[40];
    std::snprintf(t, sizeof t, "tolerance = %g", tol);
    body.replace(body.find("tolerance = 1e-10"), 17, t);
    test::Trace tr(2);
    const SimulationResult r = simulate(test::make_scenario(body), tr);
    // The final states at t = 20 s (the adaptive run ends exactly there).
    err[tol] = std::abs(tr.u[1].back() - ref.u[1].back());
    EXPECT_EQ(r.final_time, 20.0);
    EXPECT_LT(err[tol], 100 * tol) << tol;
  }
  EXPECT_LT(err[1e-9], err[1e-6]);
}
