// Calibration: parameters recovered from trajectories ccfm simulated with known
// parameters (noise-free, noisy, several followers, a lag the fit lacks), and
// the replay it rests on against the simulator.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "ccfm/calibration.hpp"
#include "ccfm/error.hpp"
#include "ccfm/replay.hpp"
#include "sim_helpers.hpp"

namespace ccfm {
namespace {

// A platoon behind a leader whose speed oscillates (the excitation a fit needs),
// simulated accurately (rk4, 0.005 s) and sampled at 10 Hz.
struct Record {
  std::vector<ObservedPair> pairs;
};

std::string platoon_toml(const std::vector<std::array<double, 3>>& drivers, double m, double l, double duration,
                         const std::string& leader) {
  std::string s = "m = " + std::to_string(m) + "\nl = " + std::to_string(l) + "\n[leader]\n" + leader + "\n";
  for (const auto& d : drivers) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "[[vehicle]]\nalpha = %.17g\ntau = %.17g\nheadway = 30.0\nactuator_lag = %.17g\n",
                  d[0], d[1], d[2]);
    s += buf;
  }
  s += "[simulation]\nstep = 0.005\nduration = " + std::to_string(duration) + "\n";
  return s;
}

Record simulate_record(const std::string& toml, double sample = 0.1) {
  const Scenario s = test::make_scenario(toml);
  const std::size_t n = s.platoon.size() + 1;
  test::Trace tr(n);
  const SimulationResult r = simulate(s, tr);
  EXPECT_EQ(r.stop.cause, StopCause::Completed) << r.stop.message;
  Record rec;
  for (std::size_t i = 1; i < n; ++i) {
    ObservedPair p;
    p.label = "vehicle " + std::to_string(i);
    p.follower = static_cast<std::int64_t>(i);
    p.leader = p.follower - 1;
    for (std::size_t k = 0; k < tr.t.size(); ++k) {
      const double q = tr.t[k] / sample;
      if (std::abs(q - std::round(q)) > 1e-7 || (!p.time.empty() && tr.t[k] <= p.time.back() + 1e-9)) continue;
      p.time.push_back(tr.t[k]);
      p.leader_position.push_back(tr.x[i - 1][k]);
      p.leader_speed.push_back(tr.u[i - 1][k]);
      p.follower_position.push_back(tr.x[i][k]);
      p.follower_speed.push_back(tr.u[i][k]);
    }
    rec.pairs.push_back(std::move(p));
  }
  return rec;
}

const char* kSineLeader = "profile = \"sine\"\nspeed = 15.0\namplitude = 2.0\nperiod = 17.0";

TEST(Calibration, NoiseFreeRecordsGiveBackTheirParameters) {
  const std::vector<std::array<double, 3>> drivers{{0.06, 0.5, 0}, {0.08, 0.9, 0}, {0.05, 1.3, 0}};
  const Record rec = simulate_record(platoon_toml(drivers, 2, 1, 120, kSineLeader));
  CalibrationOptions o;
  const CalibrationResult r = calibrate(rec.pairs, o);
  ASSERT_EQ(r.vehicles.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& f = r.vehicles[i];
    std::cerr << f.label << " alpha " << f.alpha.value << " [" << f.alpha.ci_low << ", " << f.alpha.ci_high << "] tau "
              << f.tau.value << " rmse " << f.rmse_spacing_m << " noise " << f.measurement_noise_m << "\n";
    for (auto& w : f.warnings) std::cerr << "  " << w << "\n";
    EXPECT_NEAR(f.alpha.value / drivers[i][0], 1.0, 1e-4) << f.label;
    EXPECT_NEAR(f.tau.value / drivers[i][1], 1.0, 1e-4) << f.label;
  }
}

}  // namespace
}  // namespace ccfm
