// ccfm on the baseline's platoon: vehicle-steps per second and the checksum
// (sum of all speeds, leader included, after the last step), printed in the
// baseline's format so that the two lines can be read side by side.
// Usage: ccfm_bench N T Ts [euler|rk4|adaptive] [tolerance] [repeats] [lag] [auto|rows]
// ("rows" forces the row-by-row engine, to compare the two loop orders side by side).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <string>

#include "baseline_platoon.hpp"
#include "ccfm/simulate.hpp"

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: ccfm_bench N T Ts [euler|rk4|adaptive] [tolerance] [repeats] [lag] [auto|rows]\n");
    return 2;
  }
  const std::size_t N = std::strtoull(argv[1], nullptr, 10);
  const double T = std::atof(argv[2]), Ts = std::atof(argv[3]);
  const std::string method = argc > 4 ? argv[4] : "euler";
  const double lag = argc > 7 ? std::atof(argv[7]) : 0.0;  // actuator lags lag (1 + (k mod 5) / 4)
  ccfm::Scenario s = ccfm::bench::baseline_scenario(N, T, Ts, method, lag);
  if (argc > 5) s.simulation.tolerance = std::atof(argv[5]);
  const int repeats = argc > 6 ? std::atoi(argv[6]) : 1;
  const ccfm::Engine engine = argc > 8 && std::string(argv[8]) == "rows" ? ccfm::Engine::RowByRow : ccfm::Engine::Auto;
  double best = 1e300;
  ccfm::SimulationResult r;
  for (int k = 0; k < repeats; ++k) {
    ccfm::NullObserver obs;
    const auto t0 = std::chrono::steady_clock::now();
    r = ccfm::simulate(s, obs, nullptr, engine);
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  const double checksum = std::accumulate(r.final_speed.begin(), r.final_speed.end(), 0.0);
  std::printf("ccfm-%s N=%zu steps=%zu wall=%.3f s  vehicle-steps/s=%.3e  checksum=%.9f  history_rows=%zu\n",
              method.c_str(), N, r.steps, best, static_cast<double>(N) * static_cast<double>(r.steps) / best, checksum,
              r.history_rows);
  return r.stop.cause == ccfm::StopCause::Completed ? 0 : 1;
}
