// The ensemble against single runs: every member's result, metrics and
// trajectory equal simulate()'s on that member alone, whatever the threads,
// and an invalid member is reported without stopping the others.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "ccfm/core/error.hpp"
#include "ccfm/io/scenario.hpp"
#include "ccfm/sim/output.hpp"
#include "ccfm/studies/ensemble.hpp"

using namespace ccfm;

namespace {
Scenario member(std::size_t n, double alpha, double tau, const std::string& method) {
  std::string t = "m = 2\nl = 1\n[leader]\nspeed = 10\nprofile = \"dip\"\ndepth = 2\nduration = 5\ntime = 1\n";
  for (std::size_t k = 0; k < n; ++k)
    t += "[[vehicle]]\nalpha = " + std::to_string(alpha * (1 + 0.1 * static_cast<double>(k % 3))) +
         "\ntau = " + std::to_string(tau) + "\nheadway = 20\n";
  t += "[simulation]\nduration = 30\nstep = 0.01\nmethod = \"" + method + "\"\n";
  return parse_scenario(t, "<member>");
}
}  // namespace

TEST(Ensemble, MembersEqualSingleRuns) {
  std::vector<SimulationCase> ms;
  // Different lengths, methods and parameters; the last one collides (alpha tau past pi/2).
  ms.push_back(member(4, 0.3, 0.4, "rk4"));
  ms.push_back(member(1, 0.5, 0.3, "euler"));
  ms.push_back(member(7, 0.2, 0.55, "adaptive"));
  ms.push_back(member(3, 1.2, 1.4, "rk4"));
  SimulationCase bad = member(2, 0.3, 0.4, "rk4");
  bad.simulation.step = 0.5;  // longer than tau: rk4 refuses it
  ms.insert(ms.begin() + 2, bad);
  for (unsigned threads : {1u, 2u}) {
    const std::vector<EnsembleRun> runs = simulate_ensemble(ms, {threads, 0.5});
    ASSERT_EQ(runs.size(), ms.size());
    EXPECT_NE(runs[2].error.find("simulation.step"), std::string::npos);
    EXPECT_EQ(runs[4].result.stop.cause, StopCause::Collision);
    for (std::size_t j = 0; j < ms.size(); ++j) {
      if (j == 2) continue;
      const SimulationCase& s = ms[j];
      MetricsObserver m(s.platoon.size(), s.simulation.epsilon, s.simulation.duration, s.simulation.window);
      TrajectoryRecorder rec(0.5);
      ObserverList both({&m, &rec});
      const SimulationResult r = simulate(s, both);
      EXPECT_TRUE(runs[j].error.empty());
      EXPECT_EQ(runs[j].result.stop.cause, r.stop.cause) << j;
      EXPECT_EQ(runs[j].result.final_time, r.final_time) << j;
      EXPECT_EQ(runs[j].result.final_speed, r.final_speed) << j;
      EXPECT_EQ(runs[j].time, rec.time) << j;
      EXPECT_EQ(runs[j].speed, rec.speed) << j;
      ASSERT_EQ(runs[j].metrics.vehicles.size(), s.platoon.size());
      for (std::size_t i = 0; i < s.platoon.size(); ++i) {
        EXPECT_EQ(runs[j].metrics.vehicles[i].peak_relative_speed, m.result().vehicles[i].peak_relative_speed);
        EXPECT_EQ(runs[j].metrics.vehicles[i].settling_time, m.result().vehicles[i].settling_time);
      }
    }
  }
  EXPECT_THROW(simulate_ensemble(ms, {1, -1.0}), ValidationError);
}
