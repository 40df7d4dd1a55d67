// The periodic orbits born at a Hopf point (nonlinear/orbits.hpp) against
// independent results: the normal form near the Hopf point, a long simulation
// far from it, the delay equation itself between the collocation points, and
// the Floquet multipliers' trivial one.
#include "ccfm/nonlinear/orbits.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <map>
#include <memory>
#include <numbers>
#include <random>
#include <sstream>

#include "ccfm/core/error.hpp"
#include "ccfm/io/orbits_report.hpp"
#include "ccfm/io/scenario.hpp"
#include "ccfm/linear/law_analysis.hpp"
#include "ccfm/linear/linear.hpp"
#include "ccfm/model/laws/ghr_kernel.hpp"
#include "ccfm/nonlinear/sweep.hpp"
#include "ccfm/sim/equilibrium.hpp"
#include "ccfm/sim/metrics.hpp"
#include "ccfm/sim/output.hpp"

using namespace ccfm;

namespace {
// examples/idm_follower.toml: one IDM driver with a supercritical Hopf point.
Scenario idm() { return load_scenario(CCFM_EXAMPLES_DIR "/idm_follower.toml"); }

// |u'(s) - T F(u(s), u(s - tau_j / T))| over many s between the collocation points,
// relative to max |u'|: the collocation polynomial satisfies the equation to O(h^d).
double equation_residual(const OrbitFamily& family, const CollocationMesh& mesh, const PeriodicOrbit& o) {
  const DdeSystem sys = family(o.kappa);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  double worst = 0, scale = 0;
  std::vector<std::vector<Dual3>> in(sys.delays.size(), std::vector<Dual3>(sys.n));
  std::vector<Dual3> out(sys.n);
  for (int k = 0; k < 2000; ++k) {
    const double s = u(rng);
    for (std::size_t j = 0; j < sys.delays.size(); ++j) {
      const Eigen::VectorXd x = orbit_state(o, mesh, s - sys.delays[j] / o.period);
      for (std::size_t q = 0; q < sys.n; ++q) in[j][q] = Dual3(sys.equilibrium[q] + x(static_cast<Eigen::Index>(q)));
    }
    sys.rhs(in, out);
    const Eigen::VectorXd du = orbit_derivative(o, mesh, s);
    for (std::size_t q = 0; q < sys.n; ++q) {
      worst = std::max(worst, std::abs(du(static_cast<Eigen::Index>(q)) - o.period * out[q].value()));
      scale = std::max(scale, std::abs(du(static_cast<Eigen::Index>(q))));
    }
  }
  return worst / scale;
}
// The branch from a scenario's Hopf point, `steps` points after the first two.
OrbitBranch branch(const Scenario& s, double U, std::size_t steps) {
  OrbitOptions opt;
  opt.steps = steps;
  return continue_hopf_branch(s.platoon, U, opt);
}

// The half peak-to-peak relative speed a bifurcation run settles on at the
// branch's last kappa, from a -0.3 m/s kick.
double simulated_amplitude(const Scenario& s, const OrbitBranch& br) {
  BifurcationOptions bo;
  bo.perturbation = -0.3;
  bo.threads = 1;
  const auto pts = bifurcation_sweep(s, br.boundary, {br.orbits.back().kappa}, bo);
  EXPECT_TRUE(pts[0].window_amplitude);
  return pts[0].window_amplitude.value_or(0.0);
}
}  // namespace

// Near kappa_cr the amplitude of the relative speed is K sqrt(eps) and the period
// 2 pi / omega0, each up to O(eps): measured 0.11% and 0.22% off at eps = 0.5% and 1%
// of kappa_cr (the error halves with eps), the period 0.05% and 0.10%. The trivial
// multiplier (the phase shift) is 1 to rounding. Between the
// collocation points the polynomial satisfies the delay equation to O(h^4):
// measured 1.6e-6 of max |u'| on 40 intervals of degree 4.
TEST(Orbits, NearTheHopfPointTheBranchIsTheNormalFormsToItsOrder) {
  const Scenario s = idm();
  OrbitOptions opt;
  opt.steps = 10;
  const OrbitBranch br = continue_hopf_branch(s.platoon, 20, opt);
  const BoundaryAnalysis& b = br.boundary;
  ASSERT_EQ(b.classification, BoundaryClass::Supercritical);
  ASSERT_EQ(br.orbits.size(), 12u);
  std::vector<double> error;
  for (std::size_t k = 0; k < 2; ++k) {
    const PeriodicOrbit& o = br.orbits[k];
    const double eps = std::abs(o.kappa - b.kappa_cr);
    const double predicted = *b.amplitude_coefficient * std::sqrt(eps);
    error.push_back(std::abs(br.summaries[k].relative_speed_amplitude / predicted - 1));
    EXPECT_NEAR(o.period, 2 * std::numbers::pi / b.omega0, 0.1 * eps / b.kappa_cr * o.period) << k;
  }
  EXPECT_LT(error[1], 0.01);
  EXPECT_NEAR(error[1] / error[0], 2.0, 0.3);
  const OrbitFamily f = pair_family(s.platoon, br.critical_vehicle, 20);
  for (const PeriodicOrbit& o : br.orbits) {
    EXPECT_LT(o.trivial_distance, 1e-9) << o.kappa;
    EXPECT_TRUE(o.stable) << o.kappa;  // supercritical: the branch above kappa_cr is stable
    EXPECT_LT(o.residual, 1e-10) << o.kappa;
    EXPECT_GT(o.kappa, b.kappa_cr);
  }
  EXPECT_LT(equation_residual(f, br.mesh, br.orbits.back()), 1e-5);
}

// The multiplier of the cycle's own radial direction is exp(-2 alpha' eps T) near
// kappa_cr (the normal form r' = alpha' eps r + Re c1 r^3 linearised at its cycle),
// up to O(eps): log mu over the prediction measured 1.023, 1.065 and 1.171 at eps =
// 0.1%, 0.25% and 0.5% of kappa_cr, the same on 20, 40 and 80 intervals (the
// multipliers are converged in the mesh). The test asserts the approach: within 5%
// at 0.1%, and the deviation at least halving from 0.25% to 0.1%.
TEST(Orbits, TheRadialMultiplierApproachesTheNormalFormsRate) {
  const Scenario s = idm();
  std::vector<double> deviation;
  for (const double f : {0.0025, 0.001}) {
    OrbitOptions opt;
    opt.steps = 0;
    opt.mesh.intervals = 20;
    opt.start_fraction = f;
    const OrbitBranch br = continue_hopf_branch(s.platoon, 20, opt);
    const PeriodicOrbit& o = br.orbits[0];
    const double eps = o.kappa - br.boundary.kappa_cr;
    deviation.push_back(std::log(o.max_nontrivial) / (-2 * br.boundary.alpha_prime * eps * o.period) - 1);
  }
  EXPECT_LT(std::abs(deviation[1]), 0.05);
  EXPECT_LT(std::abs(deviation[1]), 0.5 * std::abs(deviation[0]));
}

// Far from kappa_cr (here 26% past it, where the normal form's amplitude is 9%
// off) the orbit is the cycle a long simulation settles on: the simulated
// relative speed's half peak-to-peak over its last 20 s against the orbit's, to
// 0.1% (the simulation's RK4 step 0.01 s and its settling; the orbit's own
// error is ~1e-6).
TEST(Orbits, FarFromTheHopfPointTheOrbitIsTheCycleASimulationSettlesOn) {
  const Scenario s = idm();
  OrbitOptions opt;
  opt.steps = 10;
  const OrbitBranch br = continue_hopf_branch(s.platoon, 20, opt);
  ASSERT_GT(br.orbits.back().kappa, 1.2 * br.boundary.kappa_cr);
  const double orbit = br.summaries.back().relative_speed_amplitude;
  EXPECT_NEAR(simulated_amplitude(s, br), orbit, 1e-3 * orbit);
}

// Where there is no branch to continue, the reason.
TEST(Orbits, NoBranchIsAnErrorThatSaysWhy) {
  const Scenario ghr =
      parse_scenario("[leader]\nspeed = 10\n[[vehicle]]\nalpha = 1\ntau = 0.5\nheadway = 20\n", "g.toml");
  EXPECT_THROW(continue_hopf_branch(ghr.platoon, 10), InputError);
  // A linear law: the Hopf point is degenerate and no cycle is born.
  const Scenario acc = parse_scenario(
      "[model]\nlaw = \"acc\"\n[leader]\nspeed = 24\n[[vehicle]]\nk1 = 0.25\nk2 = 0.4\ns0 = 4\n"
      "time_headway = 1.2\ntau = 0.4\n",
      "a.toml");
  try {
    continue_hopf_branch(acc.platoon, 24);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("degenerate"), std::string::npos) << e.what();
  }
}

// An orbit whose car would reverse (or meet its predecessor) is outside the
// model: the branch is cut before it, and says where. The OVM example's cycle
// is already 20 m/s in amplitude at 0.5% past kappa_cr, at U = 15 m/s: the start
// moves nearer kappa_cr, and the branch ends soon after.
TEST(Orbits, TheBranchEndsWhereTheModelDescribesNoTraffic) {
  const Scenario s = parse_scenario(R"([model]
law = "ovm"
[leader]
speed = 15
[[vehicle]]
alpha = 1.2
v_max = 30
s_c = 25
w = 10
tau = 0.2
)",
                                    "ovm.toml");
  const OrbitBranch br = continue_hopf_branch(s.platoon, 15);
  EXPECT_NE(br.ended.find("has the car reversing"), std::string::npos) << br.ended;
  // The start moved nearer kappa_cr until its first orbit was traffic; every one kept is.
  ASSERT_FALSE(br.orbits.empty());
  EXPECT_LT(br.orbits[0].kappa - br.boundary.kappa_cr, 0.005 * br.boundary.kappa_cr);
  for (const OrbitSummary& m : br.summaries) EXPECT_GE(m.min_speed, 0.0);
  // The IDM follower's branch stays in the domain for 10 steps, and says nothing.
  OrbitOptions opt;
  opt.steps = 10;
  const OrbitBranch ok = continue_hopf_branch(idm().platoon, 20, opt);
  EXPECT_EQ(ok.orbits.size(), 12u);
  EXPECT_TRUE(ok.ended.empty()) << ok.ended;
  for (const OrbitSummary& m : ok.summaries) EXPECT_GT(m.min_speed, 0.0);
}

namespace {
// One GHR follower (b = 20 m, tau = 0.5 s) behind a leader at 30 m/s.
Scenario ghr(double m, double l, double alpha) {
  return parse_scenario("m = " + std::to_string(m) + "\nl = " + std::to_string(l) +
                            "\n[leader]\nspeed = 30\n[[vehicle]]\nalpha = " + std::to_string(alpha) +
                            "\ntau = 0.5\nheadway = 20\n[simulation]\nduration = 600\nstep = 0.01\nwindow = 20\n",
                        "ghr.toml");
}
}  // namespace

// GHR with m = 0 (the headway on its invariant's level set, a scalar delay
// equation; l = 2: supercritical, kappa_cr = pi b^2 / (2 alpha tau) = 1.2566) and
// with l = 0 (the relative speed alone; m = 1: supercritical): near kappa_cr the
// relative speed's amplitude is the normal form's K sqrt(eps) to O(eps) (measured
// 0.084%, 0.042% at eps = 0.05%, 0.025% of kappa_cr for l = 2; 0.030%, 0.015% for
// l = 0), the branch above it stable; with m = 0 and l = 1 (subcritical: 0.43%,
// 0.21%) the branch lies below kappa_cr and is unstable, its radial multiplier
// 1.002893 against the normal form's exp(-2 alpha' eps T) = 1.002857.
TEST(Orbits, GhrBranchesWhereTheCycleIsNotTiedToTheContinuum) {
  struct Case {
    double m, l, alpha;
    bool super;
  };
  for (const Case& c : {Case{0, 2, 1000, true}, Case{1, 0, 0.3, true}, Case{0, 1, 20, false}}) {
    std::vector<double> error;
    for (const double f : {0.0005, 0.00025}) {
      OrbitOptions opt;
      opt.steps = 0;
      opt.start_fraction = f;
      const OrbitBranch br = continue_hopf_branch(ghr(c.m, c.l, c.alpha).platoon, 30, opt);
      ASSERT_TRUE(br.ended.empty()) << br.ended;
      const BoundaryAnalysis& b = br.boundary;
      EXPECT_EQ(b.classification == BoundaryClass::Supercritical, c.super);
      const PeriodicOrbit& o = br.orbits[0];
      const double eps = o.kappa - b.kappa_cr;
      EXPECT_EQ(eps > 0, c.super);
      EXPECT_EQ(o.stable, c.super) << c.m << " " << c.l;
      error.push_back(std::abs(
          br.summaries[0].relative_speed_amplitude / (*b.amplitude_coefficient * std::sqrt(std::abs(eps))) - 1));
      EXPECT_EQ(std::isnan(br.summaries[0].min_headway), c.l == 0) << "l = 0: the headway drifts";
      if (!c.super) {
        const double radial = std::exp(-2 * b.alpha_prime * eps * o.period);
        EXPECT_GT(radial, 1.0);
        EXPECT_NEAR(o.max_nontrivial, radial, 0.1 * (radial - 1));
      }
    }
    EXPECT_LT(error[1], 0.01) << c.m << " " << c.l;
    EXPECT_NEAR(error[0] / error[1], 2.0, 0.4) << c.m << " " << c.l;
  }
  // m l != 0: no cycle, the continuum carries the oscillation.
  try {
    continue_hopf_branch(ghr(2, 1, 0.7).platoon, 30);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no limit cycle"), std::string::npos) << e.what();
  }
}

// The GHR m = 0 branch away from kappa_cr against a simulation on the same level
// set (bifurcation runs start there): the amplitude measured 3e-6 apart at 2% past
// kappa_cr (19.5846 m/s); 1e-4 allowed (the simulation's RK4 step and window).
TEST(Orbits, GhrOrbitIsTheCycleASimulationSettlesOn) {
  const Scenario s = ghr(0, 2, 1000);
  OrbitOptions opt;
  opt.steps = 6;
  opt.start_fraction = 0.0005;
  const OrbitBranch br = continue_hopf_branch(s.platoon, 30, opt);
  const double orbit = br.summaries.back().relative_speed_amplitude;
  EXPECT_NEAR(simulated_amplitude(s, br), orbit, 1e-4 * orbit);
}

// The vehicles behind the critical one, each driven by its predecessor's periodic
// speed. Near kappa_cr, where the forcing is small, a response's largest multiplier
// is its own loop's e^{T Re lambda} (its rightmost root at the equilibrium, from
// the linear analysis); along the branch its amplitude is the one a simulation of
// the whole platoon settles on. Four IDM drivers, the first critical (tau = 0.3 s),
// three behind it with tau = 0.1 s.
TEST(Orbits, ResponsesBehindTheCriticalVehicle) {
  const Scenario s = parse_scenario(R"([model]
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
[[vehicle]]
count = 3
a_max = 1.2
b_comf = 1.8
v0 = 30
time_headway = 1.2
s0 = 3
tau = 0.1
[simulation]
duration = 600
step = 0.01
window = 20
)",
                                    "idm4.toml");
  const OrbitBranch br = branch(s, 20, 6);
  ASSERT_EQ(br.critical_vehicle, 1u);
  const PeriodicOrbit& first = br.orbits[0];
  ASSERT_EQ(br.responses[0].size(), 3u);
  const PlatoonLawLinear lin = analyze_law_linear(s.platoon.with_kappa(first.kappa), 20);
  for (const VehicleResponse& v : br.responses[0]) {
    ASSERT_TRUE(v.converged) << v.vehicle;
    const double own = std::exp(first.period * lin.vehicles[v.vehicle - 1].loop.rightmost_root.real());
    EXPECT_NEAR(v.max_multiplier, own, 2e-3 * own) << v.vehicle;
    EXPECT_TRUE(v.stable);
  }
  // The last orbit against a simulation of the platoon from a kick to the critical vehicle.
  const std::size_t last = br.orbits.size() - 1;
  SimulationCase sc = bifurcation_case(s, 1, -0.3, false);
  sc.platoon = sc.platoon.with_kappa(br.orbits[last].kappa);
  MetricsObserver m(sc.platoon.size(), sc.simulation.epsilon, sc.simulation.duration, sc.simulation.window);
  ASSERT_EQ(simulate(sc, m).stop.cause, StopCause::Completed);
  for (const VehicleResponse& v : br.responses[last]) {
    const double simulated = *m.result().vehicles[v.vehicle - 1].window_amplitude;
    EXPECT_NEAR(simulated, v.relative_speed_amplitude, 2e-3 * v.relative_speed_amplitude) << v.vehicle;
  }
  EXPECT_TRUE(platoon_stable(br, last));
  EXPECT_LE(platoon_min_speed(br, last), br.summaries[last].min_speed);
}

// orbit_profiles.csv samples each orbit from the same interpolant: its extremes
// over the period bracket the summary's, and its rows are the orbits'.
TEST(Orbits, ProfilesAreTheOrbitsOverOnePeriod) {
  OrbitOptions opt;
  opt.steps = 2;
  const OrbitBranch br = continue_hopf_branch(idm().platoon, 20, opt);
  const std::string csv = orbit_profiles_csv(br, 50);
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "point,parameter,s,time_s,relative_speed_mps,headway_m");
  std::vector<double> vmax(br.orbits.size(), -1e300), vmin(br.orbits.size(), 1e300);
  std::size_t rows = 0;
  while (std::getline(in, line)) {
    std::istringstream row(line);
    std::string cellv;
    std::vector<double> x;
    while (std::getline(row, cellv, ',')) x.push_back(std::stod(cellv));
    ASSERT_EQ(x.size(), 6u);
    const auto k = static_cast<std::size_t>(x[0]) - 1;
    EXPECT_EQ(x[1], br.orbits[k].kappa);
    EXPECT_NEAR(x[3], x[2] * br.orbits[k].period, 1e-12);
    vmax[k] = std::max(vmax[k], x[4]);
    vmin[k] = std::min(vmin[k], x[4]);
    ++rows;
  }
  EXPECT_EQ(rows, 50 * br.orbits.size());
  // 50 samples see the extremes to within the curvature over 1/50 period (cos(pi/50) ~ 0.998).
  for (std::size_t k = 0; k < br.orbits.size(); ++k) {
    const double a = br.summaries[k].relative_speed_amplitude;
    EXPECT_NEAR(0.5 * (vmax[k] - vmin[k]), a, 0.005 * a);
    EXPECT_LE(0.5 * (vmax[k] - vmin[k]), a * (1 + 1e-12));
  }
}

// A fold of cycles: an ACC law with a destabilising cubic and a stabilising
// quintic term in dv, a = k1 (s - s0 - h v) + k2 dv + c3 dv^3 - c5 dv^5 (tau = 0.4 s),
// has a subcritical Hopf point whose unstable branch turns back at a fold and
// comes back stable (a Bautin-like picture). The fold is located two ways, as the
// vertex of kappa(A) and where the real multiplier nearest +1 crosses it; the two
// agree to the continuation's step (measured 0.6%), and the stability changes there.
TEST(Orbits, AFoldOfCyclesIsLocatedWhereItsMultiplierCrossesOne) {
  const Scenario s = parse_scenario(R"(kappa = 1
[model]
law = "custom"
acceleration = "k1*(s - s0 - h*v) + k2*dv + c3*dv^3 - c5*dv^5"
[model.parameters]
k1 = 0.25
k2 = 0.4
s0 = 4
h = 1.2
c3 = 0.2
c5 = 0.05
[leader]
speed = 24
[[vehicle]]
tau = 0.4
)",
                                    "fold.toml");
  const OrbitBranch br = branch(s, 24, 14);
  ASSERT_EQ(br.boundary.classification, BoundaryClass::Subcritical);
  const std::vector<SpecialPoint> sp = locate_special_points(br);
  const auto fold = std::find_if(sp.begin(), sp.end(), [](const SpecialPoint& p) { return p.kind == "fold"; });
  ASSERT_NE(fold, sp.end());
  const std::size_t k = fold->after;
  EXPECT_NEAR(fold->crossing_amplitude, fold->amplitude, 0.02 * fold->amplitude);
  for (std::size_t i : {k - 1, k, k + 1}) EXPECT_LE(fold->kappa, br.orbits[i].kappa + 1e-12);
  // Unstable on the way down from the Hopf point, stable past the fold.
  EXPECT_FALSE(br.orbits[k - 1].stable);
  EXPECT_TRUE(br.orbits[k + 1].stable);
  // Refined as the zero of the parameter's rate along the branch: there a second
  // multiplier is 1 (Floquet theory at a fold; a Jordan block, so computed to
  // ~sqrt(rounding)), the parameter's rate vanishes, and kappa is the branch's
  // turning value: at or below every orbit continued near it. The estimates lie
  // within their interpolation's error of it.
  ASSERT_EQ(br.special_points.size(), sp.size());
  const SpecialPoint& exact = br.special_points[static_cast<std::size_t>(fold - sp.begin())];
  ASSERT_TRUE(exact.refined);
  EXPECT_LT(std::abs(exact.multiplier - 1.0), 1e-6) << exact.multiplier;
  for (const PeriodicOrbit& o : br.orbits) EXPECT_LE(exact.kappa, o.kappa + 1e-12);
  EXPECT_NEAR(exact.amplitude, fold->amplitude, 0.02 * exact.amplitude);
  EXPECT_NEAR(exact.kappa, fold->kappa, 1e-3 * exact.kappa);
}

TEST(Orbits, ProgressCountsEveryOrbitContinued) {
  // What `ccfm orbits` prints on stderr every 2 s: the orbits continued so far
  // (the first two come from the Hopf point), then the responses' passes.
  const Scenario s = idm();
  OrbitOptions opt;
  opt.steps = 6;
  std::vector<std::size_t> orbits, responses;
  opt.progress = [&](const std::string& stage, std::size_t done, std::size_t total) {
    EXPECT_LE(done, total) << stage;
    (stage == "orbits" ? orbits : responses).push_back(done);
  };
  const OrbitBranch br = continue_hopf_branch(s.platoon, 20, opt);
  ASSERT_EQ(br.orbits.size(), 8u);
  ASSERT_EQ(orbits.size(), 6u);  // one call per continued orbit, after the two starting ones
  for (std::size_t k = 0; k < orbits.size(); ++k) EXPECT_EQ(orbits[k], k + 3);
  EXPECT_TRUE(responses.empty());  // one vehicle: no response to compute, no pass reported
}

// GHR's vehicles behind its critical one (m = 0: each on its invariant's level
// set through (b, U), its speed U + kappa alpha (G(b + z(t - tau)) - G(b)); l = 0:
// the relative speed alone, the headway drifting). Near kappa_cr a response's
// largest multiplier is its own loop's e^{T Re lambda} (the linear analysis's
// rightmost root): their rates log(mu) / T within 0.3% at 5e-5 of kappa_cr (1.4%
// at 5e-4: the forcing's nonlinear share, mesh-independent from 40 to 80
// intervals). Along the branch each response's amplitude is the one a 2000 s
// simulation of the whole platoon settles on (0.2%; after 600 s the third car
// was still 0.3% off), kicked on the critical vehicle's level set (m = 0: its
// headway moved with its speed, so that v - kappa alpha G(h(t - tau)) keeps its
// value).
// The critical follower first (tau = 0.5 s), two behind it with tau = 0.1 s.
TEST(Orbits, GhrResponsesBehindTheCriticalVehicle) {
  struct Case {
    double m, l, alpha;
  };
  for (const Case& c : {Case{0, 2, 1000}, Case{1, 0, 0.3}}) {
    const Scenario s =
        parse_scenario("m = " + std::to_string(c.m) + "\nl = " + std::to_string(c.l) +
                           "\n[leader]\nspeed = 30\n[[vehicle]]\nalpha = " + std::to_string(c.alpha) +
                           "\ntau = 0.5\nheadway = 20\n[[vehicle]]\ncount = 2\nalpha = " + std::to_string(c.alpha) +
                           "\ntau = 0.1\nheadway = 20\n[simulation]\nduration = 600\nstep = 0.01\nwindow = 20\n",
                       "ghr3.toml");
    // Near kappa_cr (5e-5 of it: the forcing small) for the multipliers.
    OrbitOptions opt;
    opt.steps = 0;
    opt.start_fraction = 0.00005;
    const OrbitBranch near = continue_hopf_branch(s.platoon, 30, opt);
    ASSERT_EQ(near.critical_vehicle, 1u);
    const PeriodicOrbit& first = near.orbits[0];
    ASSERT_EQ(near.responses[0].size(), 2u) << near.responses_note[0];
    const PlatoonLinear lin = analyze_linear(s.platoon.with_kappa(first.kappa), 30);
    for (const VehicleResponse& v : near.responses[0]) {
      ASSERT_TRUE(v.converged) << v.vehicle;
      const double own = lin.vehicles[v.vehicle - 1].rightmost_root.real();
      EXPECT_NEAR(std::log(v.max_multiplier) / first.period, own, 3e-3 * std::abs(own)) << c.m << " " << v.vehicle;
      EXPECT_TRUE(v.stable);
      EXPECT_EQ(std::isnan(v.min_headway), c.m != 0);  // l = 0: the headway drifts
    }
    // Further out (where a simulation settles sooner) against the whole platoon.
    opt.steps = 4;
    opt.start_fraction = 0.0005;
    const OrbitBranch br = continue_hopf_branch(s.platoon, 30, opt);
    const std::size_t last = br.orbits.size() - 1;
    const double kappa = br.orbits[last].kappa;
    SimulationCase sc = bifurcation_case(s, 1, -0.3, false);
    sc.platoon = sc.platoon.with_kappa(kappa);
    if (c.m == 0) {
      // The history's relative speed v0 = 0.3 m/s moves the headway by v0 tau over
      // it: the one at -tau on the level set of b, as bifurcation_sweep starts it.
      const double v0 = 0.3, b = 20, tau = 0.5;
      const auto h = headway_from_potential(c.l, headway_potential(c.l, b) - v0 / (kappa * c.alpha));
      ASSERT_TRUE(h);
      sc.simulation.perturbation->headway = *h + v0 * tau - b;
    }
    sc.simulation.duration = 2000;
    MetricsObserver mo(sc.platoon.size(), sc.simulation.epsilon, sc.simulation.duration, sc.simulation.window);
    const SimulationResult run = simulate(sc, mo);
    ASSERT_EQ(run.stop.cause, StopCause::Completed) << run.stop.message;
    ASSERT_EQ(br.responses[last].size(), 2u) << br.responses_note[last];
    for (const VehicleResponse& v : br.responses[last]) {
      const double simulated = *mo.result().vehicles[v.vehicle - 1].window_amplitude;
      EXPECT_NEAR(simulated, v.relative_speed_amplitude, 2e-3 * v.relative_speed_amplitude) << c.m << " " << v.vehicle;
    }
  }
}

namespace {
// examples/period_doubling.toml: two GHR (m = 0) followers, the second slower
// (tau = 1 s: its own loop stable but lightly damped near half the critical
// cycle's frequency), whose response period-doubles as the forcing grows. The
// orbits take vehicle 2's level set at headway 20.3 m: the one a run from the
// critical vehicle's kick reaches from 20 m (below).
Scenario pd_pair(double headway_2 = 20.3) {
  return load_scenario(CCFM_EXAMPLES_DIR "/period_doubling.toml",
                       {Override{"vehicle.2.headway", format_number(headway_2)}});
}
OrbitBranch pd_branch(bool switch_pd, std::size_t steps = 12, double start = 1e-5) {
  OrbitOptions opt;
  opt.steps = steps;
  opt.start_fraction = start;
  opt.switch_pd = switch_pd;
  return continue_hopf_branch(pd_pair().platoon, 30, opt);
}
// A 4000 s run of that platoon at kappa (RK4 at 0.005 s, sampled at every step),
// from the critical vehicle 0.3 m/s slower over its history, on its level set as
// bifurcation_sweep starts it: that closes vehicle 2's headway at -tau_2 to 20 +
// 0.3 tau_2 m. Returned: vehicle veh's relative speed at t (linear between samples).
struct PdRun {
  TrajectoryRecorder rec{0.005};
  double end = 0;
  double relative_speed(std::size_t veh, double t) const {
    const std::size_t V = rec.vehicles();
    const double x = t / 0.005;
    const auto r0 = static_cast<std::size_t>(x);
    const double f = x - static_cast<double>(r0);
    const auto at = [&](std::size_t r) { return rec.speed[r * V + veh - 1] - rec.speed[r * V + veh]; };
    return at(r0) * (1 - f) + at(r0 + 1) * f;
  }
};
std::unique_ptr<PdRun> pd_run(double kappa) {
  SimulationCase sc = bifurcation_case(pd_pair(20), 1, -0.3, false);
  sc.platoon = sc.platoon.with_kappa(kappa);
  const double v0 = 0.3, b = 20, tau = 0.5;
  const auto h = headway_from_potential(2, headway_potential(2.0, b) - v0 / (kappa * 1000));
  sc.simulation.perturbation->headway = *h + v0 * tau - b;
  sc.simulation.duration = 4000;
  sc.simulation.step = 0.005;
  auto run = std::make_unique<PdRun>();
  EXPECT_EQ(simulate(sc, run->rec).stop.cause, StopCause::Completed);
  run->end = run->rec.time[run->rec.time.size() - 2];
  return run;
}
}  // namespace

// A vehicle behind can lose the stability of its response while the critical
// cycle keeps its own (docs/orbits.md): the pair above. The crossing is located
// along the branch (its multiplier -1 there), and a run of the platoon shows it:
// at the orbit before it vehicle 2's relative speed repeats every period T, at
// the orbit after it only every 2 T, while the critical vehicle's repeats every T
// at both.
TEST(Orbits, AResponseBehindPeriodDoublesWhereASimulationShowsIt) {
  const OrbitBranch br = pd_branch(false);
  for (const PeriodicOrbit& o : br.orbits) EXPECT_TRUE(o.stable) << o.kappa;  // the critical cycle
  ASSERT_EQ(br.special_points.size(), 1u);
  const SpecialPoint& pd = br.special_points[0];
  EXPECT_EQ(pd.kind, "period_doubling");
  EXPECT_EQ(pd.vehicle, 2u);
  ASSERT_TRUE(pd.refined);
  EXPECT_LT(std::abs(pd.multiplier + 1.0), 1e-6) << pd.multiplier;
  const std::size_t after = pd.after, before = after - 1;
  ASSERT_TRUE(br.responses[before][0].stable);
  ASSERT_FALSE(br.responses[after][0].stable);
  ASSERT_LT(br.orbits[before].kappa, pd.kappa);
  ASSERT_GT(br.orbits[after].kappa, pd.kappa);
  // max over the last ten periods of |v(t) - v(t - lag)| for vehicles 1 and 2, and of |v_2|.
  struct Repeat {
    double critical_T, T, twice_T, amplitude;
  };
  const auto simulated = [&](const PeriodicOrbit& o) {
    const auto run = pd_run(o.kappa);
    Repeat out{0, 0, 0, 0};
    const double T = o.period;
    for (double t = run->end - 10 * T; t < run->end; t += 0.01) {
      const auto v = [&](std::size_t veh, double at) { return run->relative_speed(veh, at); };
      out.critical_T = std::max(out.critical_T, std::abs(v(1, t) - v(1, t - T)));
      out.T = std::max(out.T, std::abs(v(2, t) - v(2, t - T)));
      out.twice_T = std::max(out.twice_T, std::abs(v(2, t) - v(2, t - 2 * T)));
      out.amplitude = std::max(out.amplitude, std::abs(v(2, t)));
    }
    return out;
  };
  // Measured: before, 1.2e-5 and 2.3e-5 m/s of an amplitude 8.9; after, 13.0 and
  // 2.5e-4 of 14.2 (the critical vehicle's T-difference 1.2e-5 and 1.0e-4).
  const Repeat b = simulated(br.orbits[before]), a = simulated(br.orbits[after]);
  EXPECT_LT(b.critical_T, 1e-3 * b.amplitude);
  EXPECT_LT(b.T, 1e-3 * b.amplitude);
  EXPECT_LT(a.critical_T, 1e-3 * a.amplitude);
  EXPECT_GT(a.T, 0.1 * a.amplitude);
  EXPECT_LT(a.twice_T, 1e-3 * a.amplitude);
}

// Switching at that period doubling (--switch pd): past it, vehicle 2's response
// is the one of period 2 T born there, stable where its T-periodic one is not, and
// it is the motion a run settles on: its relative speed's half peak-to-peak over
// the run's last ten periods against the doubled response's. On the branch in
// small steps (from 1e-5 of kappa_cr), at the first orbit past the period
// doubling: 13.67661 and 13.67666 m/s (3.4e-6). In the default steps, whose
// second orbit lies 0.5% past it (the doubled response twice as large as at the
// first; found again there from the T-periodic one, or through orbits between
// the two): 21.4925 and 21.4931 (3e-5). Allowed 1e-3 (the run's step and its linear
// sampling at 0.005 s: ~(omega dt)^2 / 8 ~ 1e-5 of it).
TEST(Orbits, SwitchingAtAPeriodDoublingFollowsTheResponseARunSettlesOn) {
  const OrbitBranch br = pd_branch(true);
  ASSERT_EQ(br.special_points.size(), 1u);
  const SpecialPoint& pd = br.special_points[0];
  EXPECT_EQ(pd.kind, "period_doubling");
  ASSERT_TRUE(pd.refined);
  EXPECT_LT(std::abs(pd.multiplier + 1.0), 1e-6) << pd.multiplier;
  for (std::size_t oi = 0; oi < br.orbits.size(); ++oi) {
    ASSERT_FALSE(br.responses[oi].empty());
    const VehicleResponse& v2 = br.responses[oi][0];
    ASSERT_TRUE(v2.converged) << oi;
    EXPECT_EQ(v2.switched, oi >= pd.after) << oi;
    EXPECT_EQ(v2.period_multiple, oi >= pd.after ? 2u : 1u) << oi;
    EXPECT_TRUE(v2.stable) << oi;
    if (v2.switched) {
      EXPECT_FALSE(v2.single_stable) << oi;
    }
    EXPECT_TRUE(platoon_stable(br, oi)) << oi;
  }
  const auto settled = [](const OrbitBranch& b, std::size_t oi) {
    const auto run = pd_run(b.orbits[oi].kappa);
    const double T = b.orbits[oi].period;
    double lo = 1e300, hi = -1e300;
    for (double t = run->end - 10 * T; t < run->end; t += 0.001) {
      lo = std::min(lo, run->relative_speed(2, t));
      hi = std::max(hi, run->relative_speed(2, t));
    }
    return 0.5 * (hi - lo);
  };
  const double A = br.responses[pd.after][0].relative_speed_amplitude;
  EXPECT_NEAR(settled(br, pd.after), A, 1e-3 * A);
  const OrbitBranch coarse = pd_branch(true, 1, 0.005);
  ASSERT_EQ(coarse.orbits.size(), 3u);
  const VehicleResponse& v = coarse.responses[1][0];
  ASSERT_GT(coarse.orbits[1].kappa, 1.005 * pd.kappa);
  ASSERT_TRUE(v.switched && v.stable);
  EXPECT_NEAR(settled(coarse, 1), v.relative_speed_amplitude, 1e-3 * v.relative_speed_amplitude);
}

namespace {
// The orbit of `s` (behind a leader at U) at exactly kappa on `mesh`: the branch
// continued past kappa in `steps` steps, its last orbit corrected at kappa (and,
// on an adaptive mesh, once more on its breaks there), with its multipliers.
// `reached` is the branch's last kappa.
struct MeshedOrbit {
  PeriodicOrbit orbit;
  CollocationMesh mesh;
  OrbitModel model;
  double reached = 0;
};
MeshedOrbit meshed_orbit(const Scenario& s, double U, double kappa, const CollocationMesh& mesh, std::size_t steps) {
  OrbitOptions opt;
  opt.mesh = mesh;
  opt.steps = steps;
  opt.kappa_to = kappa;
  const OrbitBranch br = continue_hopf_branch(s.platoon, U, opt);
  PeriodicOrbit guess = br.orbits.back();
  guess.kappa = kappa;
  MeshedOrbit r{{}, br.mesh, pair_model(s.platoon, br.critical_vehicle, U), br.orbits.back().kappa};
  r.orbit = correct_orbit(r.model.family, r.mesh, guess, guess);
  EXPECT_GE(r.orbit.iterations, 0) << mesh.intervals;
  if (mesh.adaptive) r.orbit = adapt_mesh(r.model.family, r.mesh, r.orbit);
  floquet_multipliers(r.model.family, r.mesh, r.orbit);
  return r;
}
}  // namespace

// Mesh refinement on a smooth case (the IDM follower 10% past kappa_cr): the
// orbit at one kappa on 20, 40 and 80 intervals of degree 4. The period's
// change from 40 to 80 is below 1e-8 of it and smaller than from 20 to 40:
// measured 2.8e-9 and 1.8e-10, a factor 16 (fourth order, the degree's).
TEST(Orbits, DoublingTheMeshChangesThePeriodByLessThan1e8) {
  const Scenario s = idm();
  const BoundaryAnalysis b = analyze_boundary(s.platoon, 20);
  const double kappa = 1.1 * b.kappa_cr;
  std::vector<double> period;
  for (const std::size_t L : {20u, 40u, 80u}) {
    CollocationMesh mesh;
    mesh.intervals = L;
    const MeshedOrbit m = meshed_orbit(s, 20, kappa, mesh, 40);
    ASSERT_GE(m.reached, kappa);
    ASSERT_GE(m.orbit.iterations, 0) << L;
    period.push_back(m.orbit.period);
  }
  const double d40 = std::abs(period[1] - period[0]) / period[1], d80 = std::abs(period[2] - period[1]) / period[2];
  EXPECT_LT(d80, 1e-8);
  EXPECT_LT(d80, d40);
}

namespace {
// The IDM follower's run at one kappa from a kick of its relative speed, RK4 at
// `step` and recorded at every step: vehicle 1's relative speed v = u_0 - u_1.
struct SimulatedCycles {
  std::vector<double> up;    // v's upward zero crossings (linear between samples), s
  std::vector<double> peak;  // each cycle's largest v, the parabola through the three samples about it, m/s
  std::vector<double> low;   // and its smallest
};
SimulatedCycles simulated_cycles(const Scenario& s, double kappa, double kick, double duration, double step) {
  SimulationCase sc = bifurcation_case(s, 1, kick, false);
  sc.platoon = sc.platoon.with_kappa(kappa);
  sc.simulation.duration = duration;
  sc.simulation.step = step;
  TrajectoryRecorder rec(step);
  EXPECT_EQ(simulate(sc, rec).stop.cause, StopCause::Completed);
  const std::size_t V = rec.vehicles(), n = rec.time.size();
  std::vector<double> v(n);
  for (std::size_t r = 0; r < n; ++r) v[r] = rec.speed[r * V] - rec.speed[r * V + 1];
  SimulatedCycles c;
  const auto vertex = [&](std::size_t r) {  // the extreme of the parabola through r - 1, r, r + 1
    const double a = v[r - 1], b = v[r], d = v[r + 1], den = a - 2 * b + d;
    return b - 0.125 * (d - a) * (d - a) / den;
  };
  for (std::size_t r = 1; r + 1 < n; ++r) {
    if (v[r - 1] < 0 && v[r] >= 0) c.up.push_back(rec.time[r - 1] + step * v[r - 1] / (v[r - 1] - v[r]));
    if (v[r] > v[r - 1] && v[r] >= v[r + 1] && v[r] > 0) c.peak.push_back(vertex(r));
    if (v[r] < v[r - 1] && v[r] <= v[r + 1] && v[r] < 0) c.low.push_back(vertex(r));
  }
  return c;
}

// The IDM follower's orbit at kappa = f kappa_cr (80 intervals of degree 4, its
// multipliers) beside a 600 s run from a kick of its amplitude, RK4 at 2.5 ms.
struct OrbitAndRun {
  PeriodicOrbit orbit;
  OrbitSummary summary;
  SimulatedCycles run;
  std::complex<double> dominant{0.0, 0.0};  // the nontrivial multiplier of largest modulus
};
const OrbitAndRun& orbit_and_run(double f) {
  static std::map<double, OrbitAndRun> done;
  if (const auto it = done.find(f); it != done.end()) return it->second;
  const Scenario s = idm();
  const double kappa = f * analyze_boundary(s.platoon, 20).kappa_cr;
  CollocationMesh mesh;
  mesh.intervals = 80;
  const MeshedOrbit m = meshed_orbit(s, 20, kappa, mesh, 60);
  OrbitAndRun r;
  r.orbit = m.orbit;
  r.summary = summarize(r.orbit, m.mesh, m.model, 20);
  // The nontrivial multiplier of largest modulus: every one but the trivial one.
  const std::size_t trivial = trivial_multiplier(r.orbit);
  for (std::size_t q = 0; q < r.orbit.multipliers.size(); ++q)
    if (q != trivial && std::abs(r.orbit.multipliers[q]) > std::abs(r.dominant)) r.dominant = r.orbit.multipliers[q];
  r.run = simulated_cycles(s, kappa, -r.summary.relative_speed_amplitude, 600, 0.0025);
  return done.emplace(f, std::move(r)).first->second;
}

// The successive differences d_k = A_{k+1} - A_k of the run's cycle peaks (the
// peak, v' = 0, is a Poincare section) from where the run is within 1e-3 of its
// cycle (the map linear to that order) to the last above 1e-6 (beyond it the
// peaks' sampling error, ~1e-8, shows; the last, not the first, as a complex
// pair's d_k passes through zero on the way).
std::vector<double> linear_tail(const OrbitAndRun& r) {
  const double A = r.summary.relative_speed_amplitude;
  std::vector<double> d;
  for (std::size_t k = 0; k + 1 < r.run.peak.size(); ++k) d.push_back(r.run.peak[k + 1] - r.run.peak[k]);
  const auto first = std::find_if(d.begin(), d.end(), [&](double x) { return std::abs(x) < 1e-3 * A; });
  const auto last = std::find_if(d.rbegin(), d.rend(), [&](double x) { return std::abs(x) > 1e-6 * A; }).base();
  return first < last ? std::vector<double>(first, last) : std::vector<double>{};
}
}  // namespace

// A stable orbit against the cycle a long simulation settles on, to the
// issue's tolerances: the period (the mean over the run's last 100 cycles,
// between upward zero crossings of v) to 1e-6 relative and the amplitude (half
// peak-to-peak over the last cycle, each extreme the parabola through the
// samples about it) to 1e-5. Measured 3.5e-10 and 1.2e-7 at 1.05 kappa_cr,
// 4.7e-9 and 1.1e-7 at 1.5 (the orbit's own error ~1e-10; the rest the run's
// step and sampling).
TEST(Orbits, AStableOrbitIsTheSimulatedCycleToItsPeriodAndAmplitude) {
  for (const double f : {1.05, 1.5}) {
    const OrbitAndRun& r = orbit_and_run(f);
    ASSERT_TRUE(r.orbit.stable) << f;
    const SimulatedCycles& c = r.run;
    ASSERT_GT(c.up.size(), 200u);
    const double T = (c.up.back() - c.up[c.up.size() - 101]) / 100;
    const double A = 0.5 * (c.peak[c.peak.size() - 2] - c.low[c.low.size() - 2]);
    EXPECT_NEAR(T, r.orbit.period, 1e-6 * r.orbit.period) << f;
    EXPECT_NEAR(A, r.summary.relative_speed_amplitude, 1e-5 * r.summary.relative_speed_amplitude) << f;
  }
}

// The dominant nontrivial Floquet multiplier against the rate at which the run
// approaches its cycle. Peaks after the transient's nonlinear part give
// d_k = sum_j c_j mu_j^k over the return map's eigenvalues. At 1.5 kappa_cr the
// dominant one is real (0.78917; the next 0.116): the geometric mean of
// d_{k+1} / d_k over the tail, measured 0.78904. At 1.05 it is a complex pair
// (0.86029 +- 0.11381 i; the next 1e-3): the roots of d_{k+2} = p d_{k+1} +
// q d_k fitted to the tail, measured 0.86057 +- 0.11280 i, 1.0e-3 away.
// Allowed: 1e-3 and 5e-3 (the tail starts where the deviation is 1e-3 of the
// amplitude, so second-order terms are that share of d there; the peaks'
// sampling error grows relative to d towards its end).
TEST(Orbits, TheDominantMultiplierIsTheRateASimulationApproachesItsCycleAt) {
  {
    const OrbitAndRun& r = orbit_and_run(1.5);
    const std::complex<double> mu = r.dominant;
    ASSERT_LT(std::abs(mu.imag()), 1e-12);
    ASSERT_NEAR(std::abs(mu), r.orbit.max_nontrivial, 1e-12);
    const std::vector<double> d = linear_tail(r);
    ASSERT_GT(d.size(), 20u);
    const double ratio = std::pow(d.back() / d.front(), 1.0 / static_cast<double>(d.size() - 1));
    EXPECT_NEAR(ratio, mu.real(), 1e-3);
  }
  {
    const OrbitAndRun& r = orbit_and_run(1.05);
    const std::complex<double> mu = r.dominant;
    ASSERT_GT(std::abs(mu.imag()), 0.05);
    const std::vector<double> d = linear_tail(r);
    ASSERT_GT(d.size(), 30u);
    Eigen::MatrixXd M(static_cast<Eigen::Index>(d.size() - 2), 2);
    Eigen::VectorXd y(M.rows());
    for (Eigen::Index k = 0; k < M.rows(); ++k) {
      const auto j = static_cast<std::size_t>(k);
      M(k, 0) = d[j + 1];
      M(k, 1) = d[j];
      y(k) = d[j + 2];
    }
    const Eigen::Vector2d pq = M.colPivHouseholderQr().solve(y);
    const std::complex<double> root = 0.5 * (pq(0) + std::sqrt(std::complex<double>(pq(0) * pq(0) + 4 * pq(1))));
    EXPECT_LT(std::min(std::abs(root - mu), std::abs(root - std::conj(mu))), 5e-3) << root << " " << mu;
  }
}

// A steep orbit: GHR with l = 0 and m = -2 (the relative speed's equation
// v' = -kappa alpha v / (U - v)^2 at t - tau, alpha = 0.7, tau = 0.5 s) at 2.3
// kappa_cr, where the cycle's period is 31 delays and its relative speed swings
// 193 m/s about a speed of 30. On 40 equal intervals the period is 1.1e-3 off
// the 320-interval value, the equation between the collocation points 13% off
// (equation_residual), and a spurious multiplier 2.19 calls the orbit unstable.
// No multiplier is near the trivial one, 1: the nearest is 1 away (on 320: 3e-10).
// On 40 intervals moved to equidistribute the error estimate (their longest
// ~100 times the shortest): the period 6.6e-7 off, the residual 1.3e-4, the
// orbit stable as on 320, the trivial multiplier 1.7e-4 from 1 (3.2e-7 on 80,
// 7.5e-9 on 160; equal intervals: 1, 0.03, 7.6e-5). Asked: 1e-5, 1e-3, the fine
// mesh's verdict, and the trivial multiplier within 1e-3.
TEST(Orbits, AnAdaptiveMeshResolvesASteepOrbitThatEqualIntervalsMiss) {
  const Scenario s = ghr(-2, 0, 0.7);
  const double kappa = 2.3 * analyze_boundary(s.platoon, 30).kappa_cr;
  const auto on = [](std::size_t L, bool adaptive) {
    CollocationMesh mesh;
    mesh.intervals = L;
    mesh.adaptive = adaptive;
    return mesh;
  };
  const MeshedOrbit fine = meshed_orbit(s, 30, kappa, on(320, false), 200),
                    equal = meshed_orbit(s, 30, kappa, on(40, false), 200),
                    adapted = meshed_orbit(s, 30, kappa, on(40, true), 200);
  const double T = fine.orbit.period;
  ASSERT_GT(T, 30 * 0.5);
  EXPECT_GT(std::abs(equal.orbit.period / T - 1), 1e-4);  // what the adaptation is for
  EXPECT_LT(std::abs(adapted.orbit.period / T - 1), 1e-5);
  EXPECT_GT(equation_residual(equal.model.family, equal.mesh, equal.orbit), 1e-2);
  EXPECT_LT(equation_residual(adapted.model.family, adapted.mesh, adapted.orbit), 1e-3);
  ASSERT_EQ(adapted.orbit.breaks.size(), 41u);
  const auto& t = adapted.orbit.breaks;
  double lo = 1, hi = 0;
  for (std::size_t i = 0; i < 40; ++i) lo = std::min(lo, t[i + 1] - t[i]), hi = std::max(hi, t[i + 1] - t[i]);
  EXPECT_GT(hi / lo, 10.0);
  EXPECT_TRUE(fine.orbit.stable);
  EXPECT_EQ(adapted.orbit.stable, fine.orbit.stable);
  EXPECT_LT(adapted.orbit.trivial_distance, 1e-3);
  EXPECT_GT(equal.orbit.trivial_distance, 1e-2);
}

// Where the error estimate is even (a near-sinusoidal orbit, as along the IDM
// follower's branch) the mesh does not move, and the branch is the one on
// equal intervals bit for bit.
TEST(Orbits, AnEvenErrorLeavesTheMeshAsItIs) {
  const Scenario s = idm();
  OrbitOptions opt;
  opt.steps = 30;
  const OrbitBranch adaptive = continue_hopf_branch(s.platoon, 20, opt);
  opt.mesh.adaptive = false;
  const OrbitBranch equal = continue_hopf_branch(s.platoon, 20, opt);
  ASSERT_EQ(adaptive.orbits.size(), equal.orbits.size());
  for (std::size_t k = 0; k < equal.orbits.size(); ++k) {
    EXPECT_TRUE(adaptive.orbits[k].breaks.empty()) << k;
    EXPECT_EQ(adaptive.orbits[k].period, equal.orbits[k].period) << k;
  }
}
