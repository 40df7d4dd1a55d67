// Google Benchmark: the analyses' costs (run `build/ccfm_microbench`).
#include <benchmark/benchmark.h>

#include <map>

#include "baseline_platoon.hpp"
#include "ccfm/linear/delay_loop.hpp"
#include "ccfm/linear/linear.hpp"
#include "ccfm/linear/string_stability.hpp"
#include "ccfm/numerics/lambert_w.hpp"
#include "ccfm/numerics/spectrum.hpp"
#include "ccfm/sim/output.hpp"
#include "ccfm/sim/simulate.hpp"
#include "ccfm/studies/calibration.hpp"
#include "ccfm/studies/parameter_sweep.hpp"
#include "ccfm/studies/robust.hpp"

static void BM_LambertW(benchmark::State& st) {
  double x = -0.5;
  for (auto _ : st) {
    benchmark::DoNotOptimize(ccfm::lambert_w({x, 0.0}, 0));
    x = x < -3 ? -0.5 : x - 1e-3;
  }
}
BENCHMARK(BM_LambertW);

static void BM_AnalyzeLinear(benchmark::State& st) {
  const ccfm::Scenario s = ccfm::bench::baseline_scenario(static_cast<std::size_t>(st.range(0)), 1, 0.01, "rk4");
  for (auto _ : st) benchmark::DoNotOptimize(ccfm::analyze_linear(s.platoon, 10.0));
}
BENCHMARK(BM_AnalyzeLinear)->Arg(4)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond);

// One lagged follower's rightmost roots by the spectrum engine (target <= 1 ms).
static void BM_LaggedFollowerRoots(benchmark::State& st) {
  const ccfm::LinearDde s = ccfm::loop_system({1.0, 0.5, 0.2});
  for (auto _ : st) benchmark::DoNotOptimize(ccfm::characteristic_roots(s));
}
BENCHMARK(BM_LaggedFollowerRoots)->Unit(benchmark::kMicrosecond);

// A heterogeneous platoon with lags 0.1-0.2 s (60 distinct followers in 100; target <= 100 ms).
static void BM_AnalyzeLinearLag(benchmark::State& st) {
  const ccfm::Scenario s = ccfm::bench::baseline_scenario(static_cast<std::size_t>(st.range(0)), 1, 0.01, "rk4", 0.1);
  for (auto _ : st) benchmark::DoNotOptimize(ccfm::analyze_linear(s.platoon, 10.0));
}
BENCHMARK(BM_AnalyzeLinearLag)->Arg(100)->Unit(benchmark::kMillisecond);

// ccfm sweep's points without the files: 2000 analyses of the paper's platoon
// (per point = time / 2000; target < 50 us), and 200 simulated points (200 s,
// rk4, step 0.01), on 1 and 2 threads (target: 2 threads >= 1.8x).
static void BM_SweepAnalysis(benchmark::State& st) {
  const ccfm::StudyCase base = ccfm::study_case(ccfm::default_scenario());
  const std::vector<ccfm::SweepAxis> axes{ccfm::parse_sweep_axis("vehicle.3.tau=0.1:0.6:100"),
                                          ccfm::parse_sweep_axis("vehicle.1.alpha=0.1:0.9:20")};
  ccfm::ThreadExecutor ex(static_cast<unsigned>(st.range(0)));
  for (auto _ : st) benchmark::DoNotOptimize(ccfm::run_sweep(base, axes, {}, ex));
}
BENCHMARK(BM_SweepAnalysis)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

static void BM_SweepSimulate(benchmark::State& st) {
  const ccfm::StudyCase base = ccfm::study_case(ccfm::default_scenario({{"simulation.duration", "200"}}));
  const std::vector<ccfm::SweepAxis> axes{ccfm::parse_sweep_axis("vehicle.*.alpha=0.1:0.6:20"),
                                          ccfm::parse_sweep_axis("vehicle.*.tau=0.1:0.4:10")};
  ccfm::ThreadExecutor ex(static_cast<unsigned>(st.range(0)));
  for (auto _ : st) benchmark::DoNotOptimize(ccfm::run_sweep(base, axes, {true}, ex));
}
BENCHMARK(BM_SweepSimulate)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// ccfm robust on 20 followers with uncertain alpha and tau (and lag, arg 1):
// 1e4 samples with their Sobol matrices (target < 1 s), on every core.
static ccfm::Scenario robust_platoon(bool lag, bool simulate) {
  std::string toml =
      "[leader]\nspeed = 10.0\nprofile = \"dip\"\ndepth = 2\ntime = 5\nduration = 5\n[[vehicle]]\ncount = 20\n"
      "alpha = { distribution = \"uniform\", min = 0.4, max = 0.6 }\n"
      "tau = { distribution = \"lognormal\", median = 0.3, sigma = 0.1 }\nheadway = 20.0\n";
  if (lag) toml += "actuator_lag = { min = 0.05, max = 0.15 }\n";
  if (simulate) toml += "[simulation]\nduration = 200\nstep = 0.05\n";
  return ccfm::parse_scenario(toml, "<bench>");
}
static void BM_RobustAnalysis(benchmark::State& st) {
  const ccfm::StudyCase s = ccfm::study_case(robust_platoon(st.range(0) != 0, false));
  for (auto _ : st) benchmark::DoNotOptimize(ccfm::analyze_robust(s, {10000, 1, false, 0}));
}
BENCHMARK(BM_RobustAnalysis)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// 200 simulated samples (20 followers, 200 s, rk4, step 0.05): vehicle-steps/s,
// to compare with one long platoon's rate (ccfm_bench 2000 200 0.05 rk4).
static void BM_RobustSimulate(benchmark::State& st) {
  const ccfm::StudyCase s = ccfm::study_case(robust_platoon(false, true));
  for (auto _ : st) benchmark::DoNotOptimize(ccfm::analyze_robust(s, {200, 1, true, 0}));
  st.counters["vehicle_steps_per_s"] =
      benchmark::Counter(200.0 * 20 * 4000 * static_cast<double>(st.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RobustSimulate)->Unit(benchmark::kMillisecond)->UseRealTime();

static void BM_PeakGain(benchmark::State& st) {
  for (auto _ : st) benchmark::DoNotOptimize(ccfm::peak_gain({3.0, 0.4}));
}
BENCHMARK(BM_PeakGain);

namespace {}  // namespace

static void BM_Simulate(benchmark::State& st, const char* method) {
  const ccfm::Scenario s = ccfm::bench::baseline_scenario(1000, 10, 0.01, method);
  for (auto _ : st) {
    ccfm::NullObserver o;
    benchmark::DoNotOptimize(ccfm::simulate(s, o));
  }
  st.counters["vehicle_steps_per_s"] =
      benchmark::Counter(1000.0 * 1000.0, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK_CAPTURE(BM_Simulate, euler, "euler")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Simulate, rk4, "rk4")->Unit(benchmark::kMillisecond);

#include "ccfm/nonlinear/boundary.hpp"

static void BM_AnalyzeBoundary(benchmark::State& st) {
  const ccfm::Scenario s = ccfm::bench::baseline_scenario(static_cast<std::size_t>(st.range(0)), 1, 0.01, "rk4");
  for (auto _ : st) benchmark::DoNotOptimize(ccfm::analyze_boundary(s.platoon, 10.0));
}
BENCHMARK(BM_AnalyzeBoundary)->Arg(4)->Arg(100)->Unit(benchmark::kMillisecond);

// ccfm calibrate's core: followers of a 5-minute 10 Hz record (simulated by
// ccfm: a sine leader, m = 2, l = 1), alpha and tau fitted. Arg: followers.
static void BM_Calibrate(benchmark::State& st) {
  std::string toml = "m = 2.0\nl = 1.0\n[leader]\nprofile = \"sine\"\nspeed = 15.0\namplitude = 2.0\nperiod = 17.0\n";
  for (int i = 0; i < st.range(0); ++i)
    toml += "[[vehicle]]\nalpha = " + std::to_string(0.05 + 0.003 * i) + "\ntau = " + std::to_string(0.4 + 0.05 * i) +
            "\nheadway = 30.0\n";
  toml += "[simulation]\nstep = 0.01\nduration = 300.0\n";
  ccfm::TrajectoryRecorder rec(0.1);
  ccfm::simulate(ccfm::parse_scenario(toml, "<bench>"), rec);
  const std::vector<ccfm::ObservedPair> pairs = ccfm::observed_pairs(rec);
  ccfm::CalibrationOptions o;
  o.threads = static_cast<unsigned>(st.range(1));
  for (auto _ : st) benchmark::DoNotOptimize(ccfm::calibrate(pairs, o).vehicles.size());
}
BENCHMARK(BM_Calibrate)->Args({1, 1})->Args({10, 1})->Args({10, 2})->Unit(benchmark::kMillisecond)->UseRealTime();

#include <random>

#include "sim/metrics_lanes.hpp"

// The metrics' pass over one vehicle's block (|relative speed| and the headway's
// extremes, 32 bytes a row) where its rows are: arg 0 the sets of 1024 rows it
// cycles through (1: 32 KB, the L1 cache; 16: 512 KB, L2), arg 1 the lanes
// (0 the widest, 1 SSE2, 2 scalar). The rows are in [0, 1) and the band 2, so
// no row is outside it and no search for the last one runs: the lanes alone.
// Their cost a row beside the stepper's is the metrics' floor in a whole
// `ccfm simulate` run (docs/performance.md).
static void BM_MetricsPass(benchmark::State& st) {
  constexpr std::size_t kRows = 1024;
  const auto sets = static_cast<std::size_t>(st.range(0));
  const auto lanes = static_cast<ccfm::detail::Lanes>(st.range(1));
  std::vector<double> rows(4 * kRows * sets);
  std::mt19937_64 rng(1);
  for (double& v : rows) v = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
  std::size_t set = 0;
  for (auto _ : st) {
    const double* b = &rows[4 * kRows * set];
    benchmark::DoNotOptimize(
        ccfm::detail::extremes(b, b + kRows, b + 2 * kRows, b + 3 * kRows, 1, kRows - 1, 2.0, lanes));
    set = set + 1 == sets ? 0 : set + 1;
  }
  st.SetItemsProcessed(static_cast<std::int64_t>(st.iterations() * (kRows - 1)));
}
BENCHMARK(BM_MetricsPass)->Args({1, 0})->Args({16, 0})->Args({1, 1})->Args({1, 2});

#include <string>

#include "ccfm/io/scenario.hpp"
// A ring against the same cars as an open platoon behind a leader at the
// ring's speed (docs/ring.md's target: the ring at >= 70% of the open road's
// rate): 1000 FVDM cars, tau = 0.3 s, 10 s at 0.01 s, a 1 m/s kick to car 1.
static void BM_RoadSimulate(benchmark::State& st, bool ring, const char* method) {
  const std::string cars = R"(
[[vehicle]]
count = 1000
alpha = 0.8
v_max = 16.8
s_c = 10.45
w = 5
lambda = 0.5
tau = 0.3
[simulation]
duration = 10
step = 0.01
method = ")" + std::string(method) +
                           R"("
[simulation.perturbation]
vehicle = 1
speed = -1
)";
  const std::string road = ring ? "[road]\nkind = \"ring\"\nlength = 10450\n"
                                : "[leader]\nspeed = 8.1544933690767825\n";  // the ring's flow speed
  const ccfm::Scenario s = ccfm::parse_scenario("[model]\nlaw = \"fvdm\"\n" + road + cars, "bench.toml");
  for (auto _ : st) {
    ccfm::NullObserver o;
    benchmark::DoNotOptimize(ccfm::simulate(s, o));
  }
  st.counters["vehicle_steps_per_s"] =
      benchmark::Counter(1000.0 * 1000.0, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK_CAPTURE(BM_RoadSimulate, open_rk4, false, "rk4")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RoadSimulate, ring_rk4, true, "rk4")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RoadSimulate, open_euler, false, "euler")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RoadSimulate, ring_euler, true, "euler")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RoadSimulate, open_adaptive, false, "adaptive")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RoadSimulate, ring_adaptive, true, "adaptive")->Unit(benchmark::kMillisecond);

#include "ccfm/linear/ring_analysis.hpp"
// docs/ring.md's targets for the ring's linear analysis: an identical 10^4-car
// ring under 0.1 s (wave numbers), a heterogeneous 200-car ring under 5 s
// (continuation from the ring of mean cars). OVM cars, tau = 0.3 s.
static void BM_RingAnalysis(benchmark::State& st, bool identical) {
  const std::size_t N = identical ? 10000 : 200;
  std::string text =
      "[model]\nlaw = \"ovm\"\n[road]\nkind = \"ring\"\nlength = " + std::to_string(10.45 * static_cast<double>(N)) +
      "\n";
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.8, 1.2);
  for (std::size_t i = 0; i < (identical ? 1 : N); ++i)
    text += (identical ? "[[vehicle]]\ncount = " + std::to_string(N) + "\n" : std::string("[[vehicle]]\n")) +
            "alpha = " + std::to_string(identical ? 0.8 : 0.8 * u(rng)) +
            "\nv_max = 16.8\ns_c = 10.45\nw = 5\ntau = " + std::to_string(identical ? 0.3 : 0.3 * u(rng)) + "\n";
  const ccfm::Scenario s = ccfm::parse_scenario(text, "bench.toml");
  for (auto _ : st) benchmark::DoNotOptimize(ccfm::analyze_ring(s.platoon, s.road));
}
BENCHMARK_CAPTURE(BM_RingAnalysis, identical_1e4, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RingAnalysis, heterogeneous_200, false)->Unit(benchmark::kMillisecond);

// The laws' vehicle-step rates against GHR's (issue: every built-in law at >= 50%
// of GHR's rate, `custom` at >= 10%, euler and rk4, N = 10^4): 10^4 identical
// followers, tau = 0.3 s, behind a leader dipping from 20 to 18 m/s, 1000 steps
// of 0.01 s, one thread. Each law sits at its equilibrium spacing at 20 m/s
// (GHR at 30 m, with g tau = 0.36, so nothing collides in the 10 s).
static void BM_LawSimulate(benchmark::State& st, const char* law, const char* method) {
  const std::map<std::string, std::string> keys{
      {"ghr", "m = 2\nl = 1\n[model]\nlaw = \"ghr\"\n|alpha = 0.09\nheadway = 30\n"},
      {"acc", "[model]\nlaw = \"acc\"\n|k1 = 0.2\nk2 = 0.6\ns0 = 4\ntime_headway = 1.4\n"},
      {"ovm", "[model]\nlaw = \"ovm\"\n|alpha = 2\nv_max = 33\ns_c = 25\nw = 10\n"},
      {"fvdm", "[model]\nlaw = \"fvdm\"\n|alpha = 1\nlambda = 0.5\nv_max = 33\ns_c = 25\nw = 10\n"},
      {"idm", "[model]\nlaw = \"idm\"\n|a_max = 1.2\nb_comf = 1.8\nv0 = 30\ntime_headway = 1.2\ns0 = 3\n"},
      {"custom",
       "[model]\nlaw = \"custom\"\nacceleration = \"k1*(s - s0 - th*v) + k2*dv\"\n"
       "[model.parameters]\nk1 = 0.2\nk2 = 0.6\ns0 = 4\nth = 1.4\n|"},
  };
  const std::string& k = keys.at(law);
  const std::size_t bar = k.find('|');
  const std::string text = k.substr(0, bar) +
                           "[leader]\nspeed = 20\nprofile = \"dip\"\ndepth = 2\ntime = 1\nduration = 3\n"
                           "[[vehicle]]\ncount = 10000\ntau = 0.3\n" +
                           k.substr(bar + 1) + "[simulation]\nduration = 10\nstep = 0.01\nmethod = \"" + method +
                           "\"\n";
  const ccfm::Scenario s = ccfm::parse_scenario(text, "bench.toml");
  for (auto _ : st) {
    ccfm::NullObserver o;
    const ccfm::SimulationResult r = ccfm::simulate(s, o);
    if (r.stop.cause != ccfm::StopCause::Completed) st.SkipWithError(r.stop.message.c_str());
    benchmark::DoNotOptimize(r);
  }
  st.counters["vehicle_steps_per_s"] = benchmark::Counter(1e4 * 1000.0, benchmark::Counter::kIsIterationInvariantRate);
}
#define CCFM_LAW_BENCH(law)                                                                     \
  BENCHMARK_CAPTURE(BM_LawSimulate, law##_euler, #law, "euler")->Unit(benchmark::kMillisecond); \
  BENCHMARK_CAPTURE(BM_LawSimulate, law##_rk4, #law, "rk4")->Unit(benchmark::kMillisecond)
CCFM_LAW_BENCH(ghr);
CCFM_LAW_BENCH(acc);
CCFM_LAW_BENCH(ovm);
CCFM_LAW_BENCH(fvdm);
CCFM_LAW_BENCH(idm);
CCFM_LAW_BENCH(custom);

#include "ccfm/nonlinear/orbits.hpp"
// The periodic orbits' targets (docs/orbits.md): a ring of 3 delayed-OVM cars,
// 250 continuation steps with Floquet multipliers, under 3 s on one core; an
// open platoon's critical subsystem (one IDM follower), 100 steps under 1 s.
// The branch is continued past the model's domain (no cut), so that every step
// is taken; `orbits` counts those continued.
static void BM_OrbitBranch(benchmark::State& st, const char* which) {
  const std::map<std::string, std::string> texts{
      // The delayed optimal velocity with the own speed undelayed (Orosz et al.): a custom law.
      {"ring3_custom",
       "[model]\nlaw = \"custom\"\nacceleration = \"alpha*(vm/2*(tanh((s - sc)/w) + tanh(sc/w)) - v_now)\"\n"
       "[model.parameters]\nalpha = 2.28\nvm = 16.8\nsc = 11\nw = 8\n"
       "[road]\nkind = \"ring\"\nlength = 54\n[[vehicle]]\ncount = 3\ntau = 0.8\n"},
      // Bando's OVM with every input delayed: the built-in law.
      {"ring3_ovm",
       "[model]\nlaw = \"ovm\"\n[road]\nkind = \"ring\"\nlength = 31.5\n"
       "[[vehicle]]\ncount = 3\nalpha = 2\nv_max = 16.8\ns_c = 11\nw = 10\ntau = 0.3\n"},
      {"open_idm",
       "[model]\nlaw = \"idm\"\n[leader]\nspeed = 20\n[[vehicle]]\na_max = 1.2\nb_comf = 1.8\nv0 = 30\n"
       "time_headway = 1.2\ns0 = 3\ntau = 0.3\n"},
  };
  const std::string& text = texts.at(which);
  const bool ring = std::string(which).starts_with("ring");
  const ccfm::Scenario s = ccfm::parse_scenario(text, "bench.toml");
  const std::size_t steps = ring ? 250 : 100;
  ccfm::OrbitOptions opt;
  opt.steps = 0;
  const ccfm::OrbitBranch start =
      ring ? ccfm::continue_ring_branch(s.platoon, s.road, opt) : ccfm::continue_hopf_branch(s.platoon, 20, opt);
  const ccfm::OrbitFamily family = ring ? ccfm::ring_orbit_model(s.platoon, s.road).family
                                        : ccfm::pair_family(s.platoon, start.critical_vehicle, 20);
  std::size_t orbits = 0;
  for (auto _ : st) {
    ccfm::ContinuationOptions co;
    co.steps = steps;
    const auto branch = ccfm::continue_orbits(family, start.mesh, start.orbits[0], start.orbits[1], co);
    orbits = branch.size();
    benchmark::DoNotOptimize(branch);
  }
  st.counters["orbits"] = static_cast<double>(orbits);
}
BENCHMARK_CAPTURE(BM_OrbitBranch, ring3_custom_250, "ring3_custom")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OrbitBranch, ring3_ovm_250, "ring3_ovm")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OrbitBranch, open_idm_100, "open_idm")->Unit(benchmark::kMillisecond);
