// The periodic orbits of a ring road (continue_ring_branch) against independent
// results: the ring's normal form near its Hopf point, the travelling wave's
// symmetry among identical cars, long simulations of the ring, and, across a
// fold of cycles, the two sides of the bistable window a simulation shows.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "ccfm/core/error.hpp"
#include "ccfm/io/orbits_report.hpp"
#include "ccfm/io/scenario.hpp"
#include "ccfm/linear/law_analysis.hpp"
#include "ccfm/nonlinear/orbits.hpp"
#include "ccfm/nonlinear/sweep.hpp"
#include "ccfm/sim/ring_metrics.hpp"
#include "ccfm/sim/simulate.hpp"

using namespace ccfm;

namespace {
// Three delayed OVM cars (a = alpha (V(s(t - tau)) - v(t - tau))): a supercritical
// mode-1 Hopf point at kappa_cr = 0.534, the stable wave below it.
const std::string kOvm = R"([model]
law = "ovm"
[road]
kind = "ring"
length = 31.5
[[vehicle]]
count = 3
alpha = 2
v_max = 16.8
s_c = 11
w = 10
tau = 0.3
[simulation]
step = 0.01
)";
// The delayed optimal velocity of G. Orosz, R. E. Wilson, B. Krauskopf (Phys. Rev.
// E 70, 2004), a = alpha (V(s(t - tau)) - v(t)), three cars spaced past V's
// inflection: a subcritical Hopf point at kappa_cr = 0.9996 whose unstable waves
// grow with kappa to a fold of cycles near kappa = 1.89 and return stable.
const std::string kDelayedOvm = R"toml([model]
law = "custom"
acceleration = "alpha*(vm/2*(tanh((s - sc)/w) + tanh(sc/w)) - v_now)"
[model.parameters]
alpha = 2.28
vm = 16.8
sc = 11
w = 8
[road]
kind = "ring"
length = 54
[[vehicle]]
count = 3
tau = 0.8
[simulation]
step = 0.01
)toml";

OrbitBranch ring_branch(const Scenario& s, std::size_t steps, double start = 0.005) {
  OrbitOptions opt;
  opt.steps = steps;
  opt.start_fraction = start;
  return continue_ring_branch(s.platoon, s.road, opt);
}

// Car k's spacing deviation (k = 0..N-1) at scaled time s: the states are the
// spacings y_1..y_{N-1} first, y_N minus their sum (orbits.hpp).
double spacing_deviation(const OrbitBranch& b, const PeriodicOrbit& o, std::size_t N, std::size_t k, double s) {
  const Eigen::VectorXd x = orbit_state(o, b.mesh, s);
  return k + 1 < N ? x(static_cast<Eigen::Index>(k)) : -x.head(static_cast<Eigen::Index>(N - 1)).sum();
}

struct Settled {
  double spacing_amplitude, min_speed;
  StopCause stop;
};
// The ring simulated at kappa from its uniform flow with car 1's speed kicked by
// `kick` (m/s) and its spacing by `closer` (m),
// measured over the last `window` s, sampled every 0.01 s.
Settled simulate_ring(Scenario s, double kappa, double kick, double closer, double duration, double window) {
  s.platoon = s.platoon.with_kappa(kappa);
  s.simulation.duration = duration;
  s.simulation.duration_given = true;
  s.simulation.window = window;
  s.simulation.perturbation = Perturbation{.vehicle = 1, .speed = kick, .headway = closer};
  RingMetricsObserver obs(s.platoon.size(), s.road.length, duration, window, 0.01);
  const SimulationResult r = simulate(s, obs);
  const RingMetrics& m = obs.result();
  double vmin = 1e300;
  for (const RingCarMetrics& c : m.cars) vmin = std::min(vmin, c.min_speed);
  return {m.spacing_amplitude, vmin, r.stop.cause};
}

// Half the range of car 1's spacing over an orbit.
double spacing_amplitude(const OrbitSummary& m) { return 0.5 * (m.max_headway - m.min_headway); }
}  // namespace

// Near kappa_cr car 1's spacing amplitude is K sqrt(eps) and the period 2 pi /
// omega0, each to O(eps): the error halves with eps (measured below). The
// trivial multiplier is 1 to rounding, the collocation residual at rounding.
// On the subcritical ring the waves lie on the stable side and are unstable.
TEST(RingOrbits, NearTheHopfPointTheWaveIsTheNormalFormsToItsOrder) {
  for (const std::string& text : {kOvm, kDelayedOvm}) {
    const Scenario s = parse_scenario(text, "ring.toml");
    std::vector<double> error, period_error;
    BoundaryAnalysis b;
    for (const double f : {0.002, 0.001}) {
      const OrbitBranch br = ring_branch(s, 0, f);
      b = br.boundary;
      ASSERT_TRUE(b.amplitude_coefficient);
      ASSERT_EQ(br.orbits.size(), 2u);
      const PeriodicOrbit& o = br.orbits[0];
      const double eps = std::abs(o.kappa - b.kappa_cr);
      ASSERT_NEAR(eps, f * b.kappa_cr, 1e-12);
      error.push_back(std::abs(spacing_amplitude(br.summaries[0]) / (*b.amplitude_coefficient * std::sqrt(eps)) - 1));
      period_error.push_back(std::abs(o.period * b.omega0 / (2 * std::numbers::pi) - 1));
      for (const PeriodicOrbit& p : br.orbits) {
        EXPECT_LT(p.trivial_distance, 1e-9);
        EXPECT_LT(p.residual, 1e-10);
        EXPECT_EQ(p.stable, b.classification == BoundaryClass::Supercritical) << p.kappa;
        EXPECT_EQ(p.kappa > b.kappa_cr, b.limit_cycle_side == "above");
      }
    }
    EXPECT_LT(error[1], 0.01) << b.law;
    EXPECT_NEAR(error[0] / error[1], 2.0, 0.3) << b.law;
    EXPECT_LT(period_error[1], 0.001) << b.law;
    EXPECT_NEAR(period_error[0] / period_error[1], 2.0, 0.3) << b.law;
  }
}

// Identical cars carry a travelling wave: car k + 1's spacing is car k's a fixed
// fraction j / N of a period later, j the mode (or N minus it, by the direction
// of travel), and every car's spacing spans the same range.
TEST(RingOrbits, IdenticalCarsCarryATravellingWave) {
  const Scenario s = parse_scenario(kOvm, "ring.toml");
  const OrbitBranch br = ring_branch(s, 6);
  ASSERT_TRUE(br.boundary.ring_mode);
  const std::size_t N = 3, mode = *br.boundary.ring_mode;
  const PeriodicOrbit& o = br.orbits.back();
  ASSERT_GT(spacing_amplitude(br.summaries.back()), 1.0);  // far from the Hopf point: nonlinear
  double best = 1e300;
  std::size_t best_j = 0;
  for (std::size_t j = 1; j < N; ++j) {
    double worst = 0;
    for (int q = 0; q < 200; ++q) {
      const double t = q / 200.0;
      for (std::size_t k = 0; k + 1 < N; ++k)
        worst = std::max(worst, std::abs(spacing_deviation(br, o, N, k + 1, t) -
                                         spacing_deviation(br, o, N, k, t - static_cast<double>(j) / N)));
    }
    if (worst < best) best = worst, best_j = j;
  }
  EXPECT_LT(best, 1e-7);
  EXPECT_TRUE(best_j == mode || best_j == N - mode) << best_j;
}

// Well past kappa_cr (the amplitude several times the normal form's range) the
// wave is the cycle a long simulation settles on: every car's spacing range and
// the lowest speed over the last 100 s of 1500 s (RK4 at 0.01 s, sampled every
// 0.01 s: the sampling's error on an extreme ~ (omega dt)^2 / 2 A ~ 1e-4 A), to 1e-3.
TEST(RingOrbits, TheStableWaveIsTheCycleASimulationSettlesOn) {
  const Scenario s = parse_scenario(kOvm, "ring.toml");
  const OrbitBranch br = ring_branch(s, 6);
  const PeriodicOrbit& o = br.orbits.back();
  ASSERT_TRUE(o.stable);
  ASSERT_LT(o.kappa, 0.97 * br.boundary.kappa_cr);
  const Settled sim = simulate_ring(s, o.kappa, -1.0, 0.0, 1500, 100);
  ASSERT_EQ(sim.stop, StopCause::Completed);
  const double A = spacing_amplitude(br.summaries.back());
  EXPECT_NEAR(sim.spacing_amplitude, A, 1e-3 * A);
  EXPECT_NEAR(sim.min_speed, br.summaries.back().min_speed, 1e-3 * A);
}

// The subcritical ring's unstable waves grow with kappa to a fold of cycles and
// return stable. Located two ways (the vertex of kappa(A) and where a multiplier
// crosses +1), the fold bounds a bistable window (kappa_cr, kappa_fold) a
// simulation shows: there a small kick dies out while a large one settles on the
// stable wave the branch gives at that kappa; past the fold the large one dies too.
TEST(RingOrbits, AFoldOfCyclesBoundsTheBistableWindowASimulationShows) {
  const Scenario s = parse_scenario(kDelayedOvm, "ring.toml");
  const OrbitBranch br = ring_branch(s, 40);
  ASSERT_EQ(br.boundary.classification, BoundaryClass::Subcritical);
  const std::vector<SpecialPoint>& special = br.special_points;
  const auto fold =
      std::find_if(special.begin(), special.end(), [](const SpecialPoint& p) { return p.kind == "fold"; });
  ASSERT_NE(fold, special.end());
  EXPECT_GT(fold->kappa, 1.5 * br.boundary.kappa_cr);
  // Refined along the branch: a second multiplier is 1 there, and kappa is the
  // branch's turning value.
  ASSERT_TRUE(fold->refined);
  EXPECT_LT(std::abs(fold->multiplier - 1.0), 1e-6) << fold->multiplier;
  for (const PeriodicOrbit& o : br.orbits) EXPECT_LE(o.kappa, fold->kappa + 1e-12);
  EXPECT_FALSE(br.orbits[fold->after - 1].stable);
  EXPECT_TRUE(br.orbits[fold->after + 1].stable);

  // Inside the window: the stable wave at kappa_w, corrected from the branch's
  // stable orbit nearest it.
  const double kappa_w = 0.5 * (br.boundary.kappa_cr + fold->kappa);
  std::size_t near = fold->after + 1;
  for (std::size_t k = near; k < br.orbits.size(); ++k)
    if (std::abs(br.orbits[k].kappa - kappa_w) < std::abs(br.orbits[near].kappa - kappa_w)) near = k;
  PeriodicOrbit guess = br.orbits[near];
  guess.kappa = kappa_w;
  const OrbitModel model = ring_orbit_model(s.platoon, s.road);
  PeriodicOrbit wave = correct_orbit(model.family, br.mesh, guess, br.orbits[near]);
  ASSERT_GE(wave.iterations, 0);
  floquet_multipliers(model.family, br.mesh, wave);
  ASSERT_TRUE(wave.stable);
  const OrbitSummary m = summarize(wave, br.mesh, model, s.road.speed);

  EXPECT_LT(simulate_ring(s, kappa_w, -0.3, 0.0, 1500, 100).spacing_amplitude, 1e-3);
  const Settled big = simulate_ring(s, kappa_w, -8.0, -8.0, 1500, 100);
  ASSERT_EQ(big.stop, StopCause::Completed);
  EXPECT_NEAR(big.spacing_amplitude, spacing_amplitude(m), 1e-3 * spacing_amplitude(m));
  EXPECT_NEAR(big.min_speed, m.min_speed, 1e-3 * spacing_amplitude(m));
  // 10% past the fold no wave remains: the large kick dies out as well.
  EXPECT_LT(simulate_ring(s, 1.1 * fold->kappa, -8.0, -8.0, 1500, 100).spacing_amplitude, 1e-3);
}

// GHR on a ring with m = 0 (the example's ten cars): the subcritical Hopf point's
// waves, on the ring's spacings alone, are unstable below the fold they grow to.
TEST(RingOrbits, GhrRingWavesAreBornUnstable) {
  const Scenario s = load_scenario(CCFM_EXAMPLES_DIR "/ghr_ring.toml");
  OrbitOptions opt;
  opt.steps = 2;
  opt.start_fraction = 0.001;
  const OrbitBranch br = continue_ring_branch(s.platoon, s.road, opt);
  ASSERT_EQ(br.boundary.classification, BoundaryClass::Subcritical);
  ASSERT_GE(br.orbits.size(), 3u);
  for (const PeriodicOrbit& o : br.orbits) {
    EXPECT_FALSE(o.stable);
    EXPECT_GT(o.max_nontrivial, 1.0);
    EXPECT_LT(o.trivial_distance, 1e-9);
  }
  // Near kappa_cr: the normal form's amplitude, to O(eps).
  const double eps = std::abs(br.orbits[0].kappa - br.boundary.kappa_cr);
  EXPECT_NEAR(spacing_amplitude(br.summaries[0]), *br.boundary.amplitude_coefficient * std::sqrt(eps),
              0.01 * *br.boundary.amplitude_coefficient * std::sqrt(eps));
}

// A ring the orbits cannot reduce to an isolated equilibrium is refused with why.
TEST(RingOrbits, AGhrRingWithMNonZeroIsRefusedWithTheReason) {
  Scenario s = load_scenario(CCFM_EXAMPLES_DIR "/ghr_ring.toml");
  s = parse_scenario(to_toml(s), "ring.toml", {Override::parse("m=1")});
  try {
    continue_ring_branch(s.platoon, s.road);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("m != 0"), std::string::npos) << e.what();
  }
}

namespace {
// The scenario's branch in `key` (kappa held), the Hopf point sought up to `to`.
OrbitBranch key_branch(const Scenario& s, const std::string& key, double to, std::size_t steps) {
  OrbitOptions opt;
  opt.steps = steps;
  opt.kappa_to = to;
  return scenario_branch(s, key, opt);
}
Scenario with(const Scenario& s, const std::string& key, double value) {
  return apply_overrides(s, {Override{key, format_number(value)}});
}
}  // namespace

// A branch in one car's delay crosses the kappa branches of the rings it passes
// through. Its Hopf point is where that ring's kappa_cr is the scenario's kappa
// (the ring's own boundary analysis, to 1e-9); its fold of cycles, at tau_f, is
// where the kappa branch of the ring with that delay folds, at kappa = 1 (the
// two folds located independently, each along its own branch); a stable wave
// past the fold is what a simulation of the ring with that delay settles on
// (1e-3, as above).
TEST(RingOrbits, ABranchInADelayCrossesTheKappaBranchesOfTheRingsItPasses) {
  const Scenario s = parse_scenario(kDelayedOvm, "ring.toml");
  const OrbitBranch br = key_branch(s, "vehicle.1.tau", 1.2, 40);
  ASSERT_EQ(br.parameter, "vehicle.1.tau");
  const Scenario at_hopf = with(s, "vehicle.1.tau", br.hopf_value);
  EXPECT_NEAR(analyze_ring_boundary(at_hopf.platoon, at_hopf.road).kappa_cr, 1.0, 1e-9);
  for (const PeriodicOrbit& o : br.orbits) {
    EXPECT_LT(o.trivial_distance, 1e-8) << o.kappa;
    EXPECT_LT(o.residual, 1e-10) << o.kappa;
  }
  const std::vector<SpecialPoint>& special = br.special_points;
  const auto fold =
      std::find_if(special.begin(), special.end(), [](const SpecialPoint& p) { return p.kind == "fold"; });
  ASSERT_NE(fold, special.end());
  ASSERT_TRUE(fold->refined);
  const Scenario at_fold = with(s, "vehicle.1.tau", fold->kappa);
  const OrbitBranch in_kappa = ring_branch(at_fold, 40);
  const std::vector<SpecialPoint>& kappa_special = in_kappa.special_points;
  const auto kappa_fold =
      std::find_if(kappa_special.begin(), kappa_special.end(), [](const SpecialPoint& p) { return p.kind == "fold"; });
  ASSERT_NE(kappa_fold, kappa_special.end());
  ASSERT_TRUE(kappa_fold->refined);
  // Both folds located to Newton's tolerance, by different branches through the
  // fold curve: measured kappa = 1 to 12 digits, the periods equal to 12 and the
  // amplitudes (each the extreme of 16 samples per node) 1.3e-8 apart.
  EXPECT_NEAR(kappa_fold->kappa, 1.0, 1e-9);
  EXPECT_NEAR(kappa_fold->amplitude, fold->amplitude, 1e-7 * fold->amplitude);
  EXPECT_NEAR(kappa_fold->period, fold->period, 1e-9 * fold->period);

  const std::size_t k = fold->after + 2;
  ASSERT_LT(k, br.orbits.size());
  ASSERT_TRUE(br.orbits[k].stable);
  const Settled sim = simulate_ring(with(s, "vehicle.1.tau", br.orbits[k].kappa), 1.0, -8.0, -8.0, 1500, 100);
  ASSERT_EQ(sim.stop, StopCause::Completed);
  // Car 1's delay differs from the others': the cars' spacings span different
  // ranges, and the simulation's measure is over every car.
  double lo = 1e300, hi = -1e300;
  for (std::size_t car = 0; car < 3; ++car)
    for (int q = 0; q < 2000; ++q) {
      const double y = spacing_deviation(br, br.orbits[k], 3, car, q / 2000.0);
      lo = std::min(lo, y);
      hi = std::max(hi, y);
    }
  const double A = 0.5 * (hi - lo);
  EXPECT_NEAR(sim.spacing_amplitude, A, 1e-3 * A);
  EXPECT_NEAR(sim.min_speed, br.summaries[k].min_speed, 1e-3 * A);
}

// On an open road: the IDM follower's branch in its delay starts at the delay
// the linear analysis finds critical (tau_cr, law_critical.hpp, another route to
// the same crossing) and its orbits are the cycles a simulation with that delay
// settles on.
TEST(RingOrbits, AnOpenRoadBranchInTheDelayStartsAtTheCriticalDelay) {
  const Scenario s = load_scenario(CCFM_EXAMPLES_DIR "/idm_follower.toml");
  const OrbitBranch br = key_branch(s, "vehicle.1.tau", 3.0, 8);
  const PlatoonLawLinear lin = analyze_law_linear(s.platoon, 20);
  ASSERT_TRUE(lin.vehicles[0].tau_cr);
  EXPECT_NEAR(br.hopf_value, *lin.vehicles[0].tau_cr, 1e-8 * *lin.vehicles[0].tau_cr);
  ASSERT_GE(br.orbits.size(), 4u);
  const PeriodicOrbit& o = br.orbits.back();
  ASSERT_TRUE(o.stable);
  Scenario at = with(s, "vehicle.1.tau", o.kappa);
  BifurcationOptions bo;
  bo.perturbation = -0.3;
  bo.threads = 1;
  const BoundaryAnalysis b = analyze_boundary(at.platoon, 20);
  const auto pts = bifurcation_sweep(at, b, {1.0}, bo);
  ASSERT_TRUE(pts[0].window_amplitude);
  const double A = br.summaries.back().relative_speed_amplitude;
  EXPECT_NEAR(*pts[0].window_amplitude, A, 1e-3 * A);
}

// A key the scenario holds no number under, and a range without a Hopf point,
// are refused with why.
TEST(RingOrbits, AParameterBranchWithoutAStartSaysWhy) {
  const Scenario s = parse_scenario(kDelayedOvm, "ring.toml");
  EXPECT_THROW(key_branch(s, "leader.bogus", 1.0, 1), ValidationError);
  try {
    key_branch(s, "vehicle.1.tau", 0.3, 1);  // tau lower only steadies the ring at kappa = 1
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("stays stable"), std::string::npos) << e.what();
  }
}
