// Calibration: parameters recovered from trajectories ccfm simulated with known
// parameters (noise-free, noisy, several followers, a lag the fit lacks), and
// the replay it rests on against the simulator.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "calibration_records.hpp"
#include "ccfm/core/error.hpp"
#include "ccfm/io/calibration_report.hpp"
#include "ccfm/sim/output.hpp"
#include "ccfm/studies/calibration.hpp"
#include "ccfm/studies/replay.hpp"
#include "sim_helpers.hpp"

namespace ccfm {
namespace {

TEST(Calibration, NoiseFreeRecordsGiveBackTheirParameters) {
  const std::vector<std::array<double, 3>> drivers{{0.06, 0.5, 0}, {0.08, 0.9, 0}, {0.05, 1.3, 0}};
  const Record rec = simulate_record(platoon_toml(drivers, 2, 1, 120, kSineLeader));
  CalibrationOptions o;
  const CalibrationResult r = calibrate(rec.pairs, o);
  ASSERT_EQ(r.vehicles.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& f = r.vehicles[i];
    EXPECT_TRUE(f.warnings.empty()) << f.warnings.front();
    EXPECT_NEAR(f.alpha.value / drivers[i][0], 1.0, 1e-4) << f.label;
    EXPECT_NEAR(f.tau.value / drivers[i][1], 1.0, 1e-4) << f.label;
  }
}

TEST(Calibration, TheReplayWithTheTrueNumbersIsTheSimulation) {
  // A second route to the follower's path: ccfm's platoon simulator (0.005 s,
  // discontinuity-aware) vs the replay (0.05 s, calibrate's step at 10 Hz, behind the 10 Hz leader): the
  // difference is the 10 Hz interpolation's, well under a millimetre.
  const std::vector<std::array<double, 3>> drivers{{0.06, 0.7, 0.0}, {0.07, 0.4, 0.3}};
  const Record rec = simulate_record(platoon_toml(drivers, 2, 1, 60, kDipLeader));
  for (std::size_t i = 0; i < 2; ++i) {
    const ObservedPair& p = rec.pairs[i];
    const Replay r = replay_follower(p, {drivers[i][0], drivers[i][1], drivers[i][2]}, {2, 1, 1.0, 0.05, 0, 0});
    ASSERT_TRUE(r.ok) << r.failure;
    ASSERT_EQ(r.position.size(), p.time.size() - r.first);
    double worst = 0;
    for (std::size_t k = 0; k < r.position.size(); ++k)
      worst = std::max(worst, std::abs(r.position[k] - p.follower_position[r.first + k]));
    EXPECT_LT(worst, 1e-5) << p.label;
  }
}

TEST(Calibration, ShortRecordsAreSkippedWithTheReasonAndBadOptionsNamed) {
  const Record rec = simulate_record(platoon_toml({{0.06, 0.5, 0}}, 2, 1, 8, kDipLeader));
  const CalibrationResult r = calibrate(rec.pairs, CalibrationOptions{});
  EXPECT_TRUE(r.vehicles.empty());
  ASSERT_EQ(r.skipped.size(), 1u);
  EXPECT_NE(r.skipped[0].reason.find("too short"), std::string::npos) << r.skipped[0].reason;
  CalibrationOptions o;
  o.tau_max = 0.05;
  try {
    o.validate();
    FAIL();
  } catch (const ValidationError& e) {
    EXPECT_EQ(e.field(), "tau_max");
  }
}

TEST(Calibration, TheFittedScenarioReadsBack) {
  const std::vector<std::array<double, 3>> drivers{{0.06, 0.5, 0}, {0.08, 0.9, 0}};
  const Record rec = simulate_record(platoon_toml(drivers, 2, 1, 40, kDipLeader));
  const CalibrationResult r = calibrate(rec.pairs, CalibrationOptions{});
  ASSERT_EQ(r.vehicles.size(), 2u);
  const auto dir = std::filesystem::temp_directory_path() / ("ccfm_fitted_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const FittedScenario fs = fitted_scenario(r, rec.pairs, "leader_speed.csv");
  std::ofstream(dir / "fitted.toml") << fs.toml;
  std::ofstream(dir / "leader_speed.csv") << fs.leader_table_csv;
  const Scenario s = load_scenario(dir / "fitted.toml");
  std::filesystem::remove_all(dir);
  ASSERT_EQ(s.platoon.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(s.platoon.follower(i + 1).alpha, r.vehicles[i].alpha.value);
    EXPECT_EQ(s.platoon.follower(i + 1).tau, r.vehicles[i].tau.value);
  }
  EXPECT_DOUBLE_EQ(s.leader.speed(0.0), rec.pairs[0].leader_speed[0]);
  const nlohmann::json doc = calibration_json(r, {"rec.csv", ObservedFormat::Ccfm, {"alpha", "tau"}});
  for (const char* key : {"m", "l", "vehicles", "provenance", "ci_method"}) EXPECT_TRUE(doc.contains(key)) << key;
  for (const char* key : {"index", "alpha", "tau", "rmse_spacing_m", "rmse_speed_mps", "ci", "warnings", "regime"})
    EXPECT_TRUE(doc["vehicles"][0].contains(key)) << key;
}

}  // namespace
}  // namespace ccfm
