// Empirical orders of the steppers: error against a much finer run, ratio of
// errors when halving the step (as Boost.Odeint's test/numeric does).
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>

#include "ccfm/io/scenario.hpp"
#include "ccfm/sim/simulate.hpp"
#include "sim_helpers.hpp"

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

namespace {
// The paper's own leader: its speed jumps from 10 to 0 m/s at t = 0 and
// recovers as 10 (1 - e^{-10 t}); delays 0.5, 0.4, pi/7 and 0.3 s, so no grid
// step divides pi/7 and vehicle 1's acceleration jumps at t = 0.5 s.
std::vector<double> paper_speeds_at_3s(double step, const std::string& method = "rk4", double tol = 1e-8) {
  char b[200];
  std::snprintf(b, sizeof b, "%.17g", step);
  std::map<std::string, std::string> over{
      {"simulation.duration", "3"}, {"simulation.step", b}, {"simulation.method", method}};
  std::snprintf(b, sizeof b, "%.17g", tol);
  over["simulation.tolerance"] = b;
  std::vector<Override> ov;
  for (const auto& [k, v] : over) ov.push_back({k, v});
  test::Trace tr(5);
  simulate(default_scenario(ov), tr);
  return {tr.u[1].back(), tr.u[2].back(), tr.u[3].back(), tr.u[4].back()};
}

double max_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double e = 0;
  for (std::size_t i = 0; i < a.size(); ++i) e = std::max(e, std::abs(a[i] - b[i]));
  return e;
}

// One follower (tau = tau1) behind a leader whose speed steps from 12 to 8
// m/s at t = 1.03 s, seen until t = 2 s: no grid point lands on 1.03 + tau.
Scenario step_leader(double tau1, double step, const std::string& method) {
  char buf[700];
  std::snprintf(buf, sizeof buf,
                "m = 1.0\nl = 1.0\n[leader]\nprofile = \"step\"\ninitial_speed = 12\nspeed = 8\ntime = 1.03\n"
                "[[vehicle]]\nalpha = 0.8\ntau = %.17g\nheadway = 25\n[[vehicle]]\nalpha = 0.7\ntau = 0.37\n"
                "headway = 25\n[simulation]\nduration = 2\nstep = %.17g\nmethod = \"%s\"\ntolerance = 1e-12\n"
                "start = \"equilibrium\"\n",
                tau1, step, method.c_str());
  return test::make_scenario(buf);
}

std::vector<double> final_speeds(const Scenario& s) {
  test::Trace tr(3);
  simulate(s, tr);
  return {tr.u[1].back(), tr.u[2].back()};
}
}  // namespace

// Where the leader's speed jumps, the grid step is cut at the jump's images
// t_jump + sums of delays and the step ending there sees the left limit: RK4
// keeps its order. Before, it was first order (errors 1.55, 0.67, 0.29 m/s at
// 0.02, 0.01, 0.005 s) and disagreed with the adaptive method by 0.16 m/s.
TEST(Order, Rk4KeepsFourthOrderThroughTheLeadersJump) {
  const auto ref = paper_speeds_at_3s(0.01 / 16);
  const double e1 = max_diff(paper_speeds_at_3s(0.02), ref), e2 = max_diff(paper_speeds_at_3s(0.01), ref),
               e3 = max_diff(paper_speeds_at_3s(0.005), ref);
  EXPECT_GE(std::log2(e1 / e2), 3.5) << e1 << " " << e2;
  EXPECT_GE(std::log2(e2 / e3), 3.5) << e2 << " " << e3;
  // A second method: the adaptive Dormand-Prince run at tolerance 1e-12 agrees
  // to well below RK4's own error at 0.01 s.
  EXPECT_LT(max_diff(paper_speeds_at_3s(0.01, "adaptive", 1e-12), ref), 1e-6);
}

TEST(Order, Rk4KeepsItsOrderThroughAStepProfileJump) {
  for (double tau1 : {0.29, 0.0}) {  // a delayed first follower, and one without delay
    const auto ref = final_speeds(step_leader(tau1, 0.01 / 16, "rk4"));
    const double e1 = max_diff(final_speeds(step_leader(tau1, 0.04, "rk4")), ref),
                 e2 = max_diff(final_speeds(step_leader(tau1, 0.02, "rk4")), ref);
    EXPECT_GE(std::log2(e1 / e2), 3.5) << "tau1 = " << tau1 << ": " << e1 << " " << e2;
    EXPECT_LT(max_diff(final_speeds(step_leader(tau1, 0.01, "adaptive")), ref), 1e-9) << tau1;
  }
}

namespace {
// Five followers with five different delays behind a smooth speed dip, from an
// exact equilibrium: t = 0 is no discontinuity, and the dip's jerk jumps, so
// only its images through up to two delays are cut (not the thousands of
// four-delay sums of the speed-jump case).
Scenario dip_platoon(double step) {
  std::string toml =
      "m = 2.0\nl = 1.0\n[leader]\nspeed = 10\nprofile = \"dip\"\ndepth = 2\ntime = 1.3\nduration = 2.1\n";
  const double taus[] = {0.31, 0.27, 0.36, 0.29, 0.33};
  for (double tau : taus) toml += "[[vehicle]]\nalpha = 0.45\ntau = " + std::to_string(tau) + "\nheadway = 20\n";
  char sim[160];
  std::snprintf(sim, sizeof sim, "[simulation]\nduration = 8\nstep = %.17g\nmethod = \"rk4\"\n", step);
  return test::make_scenario(toml + sim);
}
std::vector<double> dip_speeds(double step, std::size_t* steps = nullptr) {
  test::Trace tr(6);
  const SimulationResult r = simulate(dip_platoon(step), tr);
  if (steps) *steps = r.steps;
  std::vector<double> out;
  for (std::size_t i = 1; i <= 5; ++i) out.push_back(tr.u[i].back());
  return out;
}
}  // namespace

TEST(Order, Rk4KeepsFourthOrderBehindASmoothDipWithFewCuts) {
  const auto ref = dip_speeds(0.01 / 16);
  std::size_t steps = 0;
  const double e1 = max_diff(dip_speeds(0.04, &steps), ref), e2 = max_diff(dip_speeds(0.02), ref);
  EXPECT_GE(std::log2(e1 / e2), 3.5) << e1 << " " << e2;
  // 200 grid steps, plus at most 4 cuts per end of the dip: the jerk's jump at
  // b (order 3), b + tau1 (4), b + 2 tau1 and b + tau1 + tau2 (5).
  EXPECT_LE(steps, 200u + 8u);
}

namespace {
// Forty followers, every delay different (0.25-0.35 s), behind a leader whose
// speed steps from 10 to 9 m/s at t = 1.01 s, with follower 20 starting 0.3
// m/s slow (so followers 20 and 21 accelerate from t = 0).
Scenario distinct_delays(double step) {
  std::string toml = "m = 2.0\nl = 1.0\n[leader]\nprofile = \"step\"\ninitial_speed = 10\nspeed = 9\ntime = 1.01\n";
  for (int i = 1; i <= 40; ++i) {
    char v[120];
    std::snprintf(v, sizeof v, "[[vehicle]]\nalpha = 0.3\ntau = %.17g\nheadway = 20\n",
                  0.25 + 0.1 * std::fmod(i * 0.6180339887498949, 1.0));
    toml += v;
  }
  char sim[200];
  std::snprintf(sim, sizeof sim,
                "[simulation]\nduration = 12\nstep = %.17g\nmethod = \"rk4\"\nstart = \"equilibrium\"\n"
                "perturbation = { vehicle = 20, speed = -0.3 }\n",
                step);
  return test::make_scenario(toml + sim);
}
std::vector<double> all_speeds(const Scenario& s, std::size_t* steps = nullptr) {
  test::Trace tr(41);
  const SimulationResult r = simulate(s, tr);
  if (steps) *steps = r.steps;
  std::vector<double> out;
  for (std::size_t i = 1; i <= 40; ++i) out.push_back(tr.u[i].back());
  return out;
}
}  // namespace

// A jump is cut only where the coupling carries it (vehicle v's jump at t to v
// at t + tau_v and to v + 1 at t + tau_{v+1}), not at every sum of the forty
// delays: RK4 keeps its order down the whole platoon with a few dozen cuts.
TEST(Order, Rk4KeepsFourthOrderDownAPlatoonOfDistinctDelays) {
  const auto ref = all_speeds(distinct_delays(0.01 / 16));
  // The order as the least-squares slope of log2(error) over five halvings: where
  // the grid falls between the cut points changes the constant from one step to
  // the next (single ratios here are 4.8, 3.3, 4.4, 3.1, as they were with every
  // sum of delays cut), the slope is not moved by that.
  double sx = 0, sy = 0, sxx = 0, sxy = 0, e_last = 0;
  for (int k = 0; k < 5; ++k) {
    e_last = max_diff(all_speeds(distinct_delays(0.08 / (1 << k))), ref);
    const double y = -std::log2(e_last);
    sx += k, sy += y, sxx += k * k, sxy += k * y;
  }
  EXPECT_GE((5 * sxy - sx * sy) / (5 * sxx - sx * sx), 3.5);
  EXPECT_LT(e_last, 1e-10);
  std::size_t steps = 0;
  all_speeds(distinct_delays(0.04), &steps);
  // 300 grid steps; cuts: the leader's jump and its 1 + 2 + 4 + 8 images through
  // up to four delays (orders 2-5), and t = 0 in followers 20 and 21 (order 2)
  // with 2 + 4 + 8 images each (orders 3-5): 16 + 2 * 14, or fewer where they coincide.
  EXPECT_LE(steps, 300u + 16u + 28u) << "cuts at sums of delays the coupling does not carry";
  // A second method: the adaptive Dormand-Prince run at 1e-12 (it steps onto the same points).
  Scenario a = distinct_delays(0.01);
  a.simulation.method = Method::Adaptive;
  a.simulation.tolerance = 1e-12;
  EXPECT_LT(max_diff(all_speeds(a), ref), 1e-9);
}
