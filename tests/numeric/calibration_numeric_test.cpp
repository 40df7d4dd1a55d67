// Calibration's statistics, on records with noise and with what the fit lacks:
// intervals that cover the truth at their stated level, shared exponents,
// bounds respected, residuals that show a missing lag. Slower than the unit
// tests (many fits): label numeric, by their folder.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>

#include "calibration_records.hpp"
#include "ccfm/io/calibration_report.hpp"
#include "ccfm/studies/calibration.hpp"

namespace ccfm {
namespace {

TEST(CalibrationNumeric, NoisyRecordsFallInsideTheirIntervals) {
  const std::vector<std::array<double, 3>> drivers{{0.06, 0.5, 0}, {0.08, 0.9, 0}};
  const Record clean = simulate_record(platoon_toml(drivers, 2, 1, 300, kSineLeader));
  // Measured over 40 seeds (CCFM_COVERAGE_SEEDS=40, 80 intervals each): alpha's
  // 95% intervals held the truth 79 times, tau's 78 (with the sandwich alone,
  // without the leader-noise term, 76 and 62). Checked here: both coverages at
  // least 80% (a binomial(12, 0.95) falls below 10 of 12 with probability 2%;
  // the seeds are fixed), both estimates within 0.5% (the noise's bias is ~1e-4).
  int alpha_inside = 0, alpha_total = 0, tau_inside = 0;
  const char* env = std::getenv("CCFM_COVERAGE_SEEDS");  // a longer coverage study, by hand
  const std::uint64_t seeds = env ? std::strtoull(env, nullptr, 10) : 6;
  for (std::uint64_t seed = 1; seed <= seeds; ++seed) {
    Record rec = clean;
    add_noise(rec.pairs, 0.05, 0.05, seed);
    const CalibrationResult r = calibrate(rec.pairs, CalibrationOptions{});
    ASSERT_EQ(r.vehicles.size(), 2u);
    for (std::size_t i = 0; i < 2; ++i) {
      const auto& f = r.vehicles[i];
      ++alpha_total;
      alpha_inside += f.alpha.ci_low <= drivers[i][0] && drivers[i][0] <= f.alpha.ci_high;
      tau_inside += f.tau.ci_low <= drivers[i][1] && drivers[i][1] <= f.tau.ci_high;
      EXPECT_NEAR(f.alpha.value / drivers[i][0], 1.0, 5e-3) << seed << " " << f.label;
      EXPECT_NEAR(f.tau.value / drivers[i][1], 1.0, 5e-3) << seed << " " << f.label;
      // Measurement noise alone: the residual check must stay quiet.
      for (const auto& w : f.warnings) EXPECT_EQ(w.find("not noise-like"), std::string::npos) << w;
      EXPECT_NEAR(f.measurement_noise_m, 0.05, 0.01) << f.label;
    }
  }
  std::cerr << "coverage of " << alpha_total << ": alpha " << alpha_inside << ", tau " << tau_inside << "\n";
  EXPECT_GE(alpha_inside, 0.8 * alpha_total);
  EXPECT_GE(tau_inside, 0.8 * alpha_total);
}

TEST(CalibrationNumeric, ALagTheFitLacksShowsInTheResiduals) {
  const std::vector<std::array<double, 3>> drivers{{0.06, 0.6, 0.5}};
  const Record rec = simulate_record(platoon_toml(drivers, 2, 1, 120, kDipLeader));
  const CalibrationResult without = calibrate(rec.pairs, CalibrationOptions{});
  ASSERT_EQ(without.vehicles.size(), 1u);
  const auto& w0 = without.vehicles[0].warnings;
  EXPECT_TRUE(std::any_of(w0.begin(), w0.end(), [](auto& w) { return w.find("not noise-like") != std::string::npos; }));
  CalibrationOptions o;
  o.fit_lag = true;
  const CalibrationResult with = calibrate(rec.pairs, o);
  ASSERT_EQ(with.vehicles.size(), 1u);
  const auto& f = with.vehicles[0];
  // Noise-free: back to 1e-4 (the record's 10 Hz interpolation limits it).
  EXPECT_NEAR(f.alpha.value / 0.06, 1.0, 1e-4);
  EXPECT_NEAR(f.tau.value / 0.6, 1.0, 1e-4);
  EXPECT_NEAR(f.actuator_lag->value / 0.5, 1.0, 1e-4);
  for (const auto& w : f.warnings) EXPECT_EQ(w.find("not noise-like"), std::string::npos) << w;
}

TEST(CalibrationNumeric, SharedExponentsAreFittedAcrossFollowers) {
  // m = 1, l = 1.5 in the record; the fit starts from m = 2, l = 1. A leader
  // that brakes hard from 20 to 8 m/s makes u^m and s^l vary enough to tell
  // the exponents from alpha.
  const std::vector<std::array<double, 3>> drivers{{3.0, 0.5, 0}, {4.0, 0.8, 0}};
  const Record rec = simulate_record(
      platoon_toml(drivers, 1, 1.5, 90, "profile = \"dip\"\nspeed = 20.0\ndepth = 12.0\ntime = 10.0\nduration = 30.0"));
  CalibrationOptions o;
  o.fit_m = o.fit_l = true;
  const CalibrationResult r = calibrate(rec.pairs, o);
  ASSERT_EQ(r.vehicles.size(), 2u);
  ASSERT_TRUE(r.m_fit && r.l_fit);
  EXPECT_NEAR(r.m, 1.0, 1e-4);
  EXPECT_NEAR(r.l, 1.5, 1e-4);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_NEAR(r.vehicles[i].alpha.value / drivers[i][0], 1.0, 1e-3);
    EXPECT_NEAR(r.vehicles[i].tau.value / drivers[i][1], 1.0, 1e-4);
  }
}

TEST(CalibrationNumeric, IntervalsStayInsideTheAllowedRanges) {
  // Issue 30: a 90 s record of a car following a small speed dip, fitted for alpha,
  // tau, m and l, gave alpha [-0.099, 0.113] and l [-4.57, 4.57] for l in [0, 5]. The
  // record barely tells m and l from alpha: the intervals are wide, but on the
  // logit scale of each range they cannot leave it, and each holds its estimate.
  const std::vector<std::array<double, 3>> drivers{{0.05, 0.7, 0}};
  Record rec = simulate_record(
      platoon_toml(drivers, 1, 1, 90, "profile = \"dip\"\nspeed = 20.0\ndepth = 0.6\ntime = 10.0\nduration = 8.0"));
  add_noise(rec.pairs, 0.05, 0.05, 3);
  CalibrationOptions o;
  o.fit_m = o.fit_l = true;
  const CalibrationResult r = calibrate(rec.pairs, o);
  ASSERT_EQ(r.vehicles.size(), 1u);
  ASSERT_TRUE(r.m_fit && r.l_fit);
  auto inside = [](const Estimate& e, double lo, double hi, const char* what) {
    EXPECT_GE(e.ci_low, lo) << what;
    EXPECT_LE(e.ci_high, hi) << what;
    EXPECT_LE(e.ci_low, e.value) << what;
    EXPECT_GE(e.ci_high, e.value) << what;
    std::cerr << what << " " << e.value << " [" << e.ci_low << ", " << e.ci_high << "]\n";
  };
  inside(*r.m_fit, -2, 2, "m");
  inside(*r.l_fit, 0, 5, "l");
  inside(r.vehicles[0].alpha, 0, std::numeric_limits<double>::infinity(), "alpha");
  EXPECT_GT(r.vehicles[0].alpha.ci_low, 0.0);
  inside(r.vehicles[0].tau, 0, o.tau_max, "tau");
}

}  // namespace
}  // namespace ccfm
