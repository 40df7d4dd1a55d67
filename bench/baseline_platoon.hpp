#pragma once
// The platoon of ../shared/baselines/ccfm_euler.{py,m}, as a scenario: N
// followers with alpha_k = 0.15 + 0.05 (k mod 4)/3 and tau_k = 0.3 + 0.1 (k mod 3)
// (k = 0..N-1), b = 20 m, m = 2, l = 1, leader U + 0.5 sin(2 pi t / (10 pi)).
// With lag > 0 (not in the baselines): actuator lags T_k = lag (1 + (k mod 5) / 4).
#include <cstdio>
#include <string>

#include "ccfm/io/scenario.hpp"

namespace ccfm::bench {

inline Scenario baseline_scenario(std::size_t N, double T, double Ts, const std::string& method, double lag = 0.0) {
  // period = 10 pi, written with all 17 digits.
  std::string toml =
      "m = 2.0\nl = 1.0\n[leader]\nspeed = 10.0\nprofile = \"sine\"\namplitude = 0.5\nperiod = 31.41592653589793\n";
  for (std::size_t k = 0; k < N; ++k) {
    const double alpha = 0.15 + 0.05 * static_cast<double>(k % 4) / 3;
    const double tau = 0.3 + 0.2 * static_cast<double>(k % 3) / 2;
    char buf[200];
    std::snprintf(buf, sizeof buf, "[[vehicle]]\nalpha = %.17g\ntau = %.17g\nheadway = 20.0\n", alpha, tau);
    toml += buf;
    if (lag > 0) {
      std::snprintf(buf, sizeof buf, "actuator_lag = %.17g\n", lag * (1 + static_cast<double>(k % 5) / 4));
      toml += buf;
    }
  }
  char sim[200];
  std::snprintf(sim, sizeof sim, "[simulation]\nduration = %.17g\nstep = %.17g\nmethod = \"%s\"\nstart = \"cruise\"\n",
                T, Ts, method.c_str());
  toml += sim;
  return parse_scenario(toml, "<baseline platoon>");
}

}  // namespace ccfm::bench
