// ccfm on the baseline's platoon: vehicle-steps per second and the checksum
// (sum of all speeds, leader included, after the last step), printed in the
// baseline's format so that the two lines can be read side by side.
// Usage: ccfm_bench N T Ts [euler|rk4|adaptive] [tolerance] [repeats] [lag] [auto|rows|metrics] [threads]
// ("rows" forces the row-by-row engine, to compare the two loop orders side by
// side; "metrics" measures the run as the CLI and the ensemble do, with the metrics).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <string>
#include <vector>

#include "baseline_platoon.hpp"
#include "ccfm/sim/metrics.hpp"
#include "ccfm/sim/simulate.hpp"
#include "ccfm/studies/ensemble.hpp"

namespace {
// ccfm_bench ensemble M N T Ts METHOD [repeats] [threads]: M members of the
// baseline platoon's pattern with N followers each (member j's alphas scaled
// by 1 + 0.2 j / M), metrics only, in one simulate_ensemble call.
int ensemble(int argc, char** argv) {
  if (argc < 7) {
    std::fprintf(stderr, "usage: ccfm_bench ensemble M N T Ts METHOD [repeats] [threads]\n");
    return 2;
  }
  const std::size_t M = std::strtoull(argv[2], nullptr, 10), N = std::strtoull(argv[3], nullptr, 10);
  const double T = std::atof(argv[4]), Ts = std::atof(argv[5]);
  const int repeats = argc > 7 ? std::atoi(argv[7]) : 1;
  const unsigned threads = argc > 8 ? static_cast<unsigned>(std::atoi(argv[8])) : 1;
  const ccfm::Scenario base = ccfm::bench::baseline_scenario(N, T, Ts, argv[6]);
  std::vector<ccfm::SimulationCase> members;
  for (std::size_t j = 0; j < M; ++j) {
    std::vector<ccfm::Vehicle> vs = base.platoon.followers();
    for (auto& v : vs) v.alpha *= 1 + 0.2 * static_cast<double>(j) / static_cast<double>(M);
    members.push_back(
        {ccfm::Platoon(base.platoon.m(), base.platoon.l(), base.platoon.kappa(), vs), base.leader, base.simulation});
  }
  double best = 1e300, checksum = 0;
  std::size_t steps = 0;
  for (int k = 0; k < repeats; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<ccfm::EnsembleRun> runs = ccfm::simulate_ensemble(members, {threads});
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    checksum = 0;
    steps = 0;
    for (const auto& r : runs) {
      checksum += std::accumulate(r.result.final_speed.begin(), r.result.final_speed.end(), 0.0);
      steps += r.result.steps * (r.result.final_speed.size() - 1);
    }
  }
  std::printf("ccfm-ensemble-%s M=%zu N=%zu threads=%u wall=%.4f s  vehicle-steps/s=%.3e  checksum=%.9f\n", argv[6], M,
              N, threads, best, static_cast<double>(steps) / best, checksum);
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "ensemble") return ensemble(argc, argv);
  if (argc < 4) {
    std::fprintf(
        stderr,
        "usage: ccfm_bench N T Ts [euler|rk4|adaptive] [tolerance] [repeats] [lag] [auto|rows|metrics] [threads]\n");
    return 2;
  }
  const std::size_t N = std::strtoull(argv[1], nullptr, 10);
  const double T = std::atof(argv[2]), Ts = std::atof(argv[3]);
  const std::string method = argc > 4 ? argv[4] : "euler";
  const double lag = argc > 7 ? std::atof(argv[7]) : 0.0;  // actuator lags lag (1 + (k mod 5) / 4)
  ccfm::Scenario s = ccfm::bench::baseline_scenario(N, T, Ts, method, lag);
  if (argc > 5) s.simulation.tolerance = std::atof(argv[5]);
  const int repeats = argc > 6 ? std::atoi(argv[6]) : 1;
  const std::string order = argc > 8 ? argv[8] : "auto";
  const ccfm::Engine engine = order == "rows" ? ccfm::Engine::RowByRow : ccfm::Engine::Auto;
  const unsigned threads = argc > 9 ? static_cast<unsigned>(std::atoi(argv[9])) : 1;
  double best = 1e300;
  ccfm::SimulationResult r;
  for (int k = 0; k < repeats; ++k) {
    ccfm::NullObserver none;
    ccfm::MetricsObserver metrics(N, s.simulation.epsilon, s.simulation.duration, s.simulation.window);
    ccfm::Observer& obs = order == "metrics" ? static_cast<ccfm::Observer&>(metrics) : none;
    const auto t0 = std::chrono::steady_clock::now();
    r = ccfm::simulate(s, obs, nullptr, engine, threads);
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  const double checksum = std::accumulate(r.final_speed.begin(), r.final_speed.end(), 0.0);
  std::printf("ccfm-%s N=%zu steps=%zu wall=%.4f s  vehicle-steps/s=%.3e  checksum=%.9f  history_rows=%zu\n",
              method.c_str(), N, r.steps, best, static_cast<double>(N) * static_cast<double>(r.steps) / best, checksum,
              r.history_rows);
  return r.stop.cause == ccfm::StopCause::Completed ? 0 : 1;
}
