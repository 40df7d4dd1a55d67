// What it costs to reach a maximum speed error of 1e-6 on the baseline platoon:
// ccfm's rk4 at the largest sufficient step vs the paper's Euler (the scheme the
// numpy baseline runs, checksum-identical), whose error is extrapolated from
// measured runs (first order) to the step that would reach 1e-6.
// Usage: accuracy_cost N T numpy_vehicle_steps_per_s
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>

#include "baseline_platoon.hpp"
#include "ccfm/sim/simulate.hpp"

namespace {
// Speeds of every vehicle at whole seconds.
struct Sampler : ccfm::Observer {
  std::map<long, std::vector<double>> at;
  void step(const ccfm::StepData& s) override {
    const double q = std::round(s.t1);
    if (std::abs(s.t1 - q) < 1e-9) at[static_cast<long>(q)].assign(s.u1, s.u1 + s.vehicles);
  }
};

struct Run {
  double error, seconds;
};

Run run(std::size_t N, double T, double step, const char* method, const Sampler* ref, Sampler* keep = nullptr) {
  const ccfm::Scenario s = ccfm::bench::baseline_scenario(N, T, step, method);
  Sampler smp;
  const auto t0 = std::chrono::steady_clock::now();
  ccfm::simulate(s, smp);
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  double err = 0.0;
  if (ref)
    for (const auto& [k, v] : smp.at) {
      const auto& r = ref->at.at(k);
      for (std::size_t i = 0; i < v.size(); ++i) err = std::max(err, std::abs(v[i] - r[i]));
    }
  if (keep) *keep = std::move(smp);
  return {err, sec};
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: accuracy_cost N T numpy_vehicle_steps_per_s\n");
    return 2;
  }
  const std::size_t N = std::strtoull(argv[1], nullptr, 10);
  const double T = std::atof(argv[2]), numpy_rate = std::atof(argv[3]);
  Sampler ref;
  run(N, T, 0.1 / 128, "rk4", nullptr, &ref);
  std::printf("reference: rk4, step 0.1/128 s\n");
  double rk4_time = 0, rk4_step = 0;
  for (double step : {0.1, 0.05, 0.025, 0.0125}) {
    const Run r = run(N, T, step, "rk4", &ref);
    std::printf("rk4    step %-8g max speed error %.3e  wall %.3f s\n", step, r.error, r.seconds);
    if (r.error <= 1e-6 && rk4_step == 0) rk4_step = step, rk4_time = r.seconds;
  }
  double slope = 0;  // error / Ts for Euler
  for (double step : {0.01, 0.005, 0.0025}) {
    const Run r = run(N, T, step, "euler", &ref);
    std::printf("euler  step %-8g max speed error %.3e  wall %.3f s\n", step, r.error, r.seconds);
    slope = r.error / step;
  }
  const double euler_step = 1e-6 / slope;
  const double numpy_time = T / euler_step * static_cast<double>(N) / numpy_rate;
  std::printf(
      "to reach 1e-6: ccfm rk4 step %g s, %.3f s; Euler (numpy baseline) would need step %.2e s, "
      "%.3e vehicle-steps, about %.0f s at %.3e vehicle-steps/s: ratio %.0fx\n",
      rk4_step, rk4_time, euler_step, T / euler_step * static_cast<double>(N), numpy_time, numpy_rate,
      numpy_time / rk4_time);
  return 0;
}
