// calibrate --law: each law's parameters recovered from records simulated by
// that law with sensor noise (the intervals hold the truth), the law that made
// a record selected by BIC among others, and the report's and the fitted
// scenario's form.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <tuple>

#include <unistd.h>

#include "calibration_records.hpp"
#include "ccfm/core/error.hpp"
#include "ccfm/io/calibration_report.hpp"
#include "ccfm/studies/calibration.hpp"
#include "sim_helpers.hpp"

namespace ccfm {
namespace {

constexpr const char* kSim = "[simulation]\nstep = 0.005\nduration = 150\n";

const LawCalibration& fit_of(const FollowerCalibration& f, const std::string& law) {
  for (const auto& c : f.laws)
    if (c.law == law) return c;
  throw std::runtime_error("no fit of " + law + " for " + f.label);
}

const std::string kIdm = std::string("[model]\nlaw = \"idm\"\n[leader]\n") + kSineLeader +
                         "\n[[vehicle]]\na_max = 1.2\nb_comf = 1.8\nv0 = 30\ntime_headway = 1.2\ntau = 0.4\n"
                         "[[vehicle]]\na_max = 0.9\nb_comf = 1.5\nv0 = 28\ntime_headway = 1.6\ntau = 0.7\n" +
                         kSim;
const std::vector<std::map<std::string, double>> kIdmTruth{
    {{"a_max", 1.2}, {"b_comf", 1.8}, {"v0", 30}, {"time_headway", 1.2}, {"s0", 2}, {"tau", 0.4}},
    {{"a_max", 0.9}, {"b_comf", 1.5}, {"v0", 28}, {"time_headway", 1.6}, {"s0", 2}, {"tau", 0.7}}};

const std::string kAcc = std::string("[model]\nlaw = \"acc\"\n[leader]\n") + kSineLeader +
                         "\n[[vehicle]]\nk1 = 0.2\nk2 = 0.5\ns0 = 4\ntime_headway = 1.4\ntau = 0.3\n" + kSim;
const std::map<std::string, double> kAccTruth{{"k1", 0.2}, {"k2", 0.5}, {"s0", 4}, {"time_headway", 1.4}, {"tau", 0.3}};

TEST(LawCalibration, NoiseFreeRecordsGiveBackEveryKey) {
  // The machinery's exactness: a record of the law itself, without noise, gives
  // back every fitted key and tau to 1e-4 relative, inside its interval (the
  // replay's own error is 1e-5 m: law_replay_test), for a linear law and a
  // nonlinear one with a poorly identified key (IDM's v0 at speeds far below it).
  for (const auto& [toml, truth, law] :
       {std::tuple{kAcc, kAccTruth, std::string("acc")}, std::tuple{kIdm, kIdmTruth[0], std::string("idm")}}) {
    Record rec = simulate_record(toml);
    rec.pairs.resize(1);
    CalibrationOptions o;
    o.set_laws({law});
    const CalibrationResult r = calibrate(rec.pairs, o);
    ASSERT_EQ(r.vehicles.size(), 1u) << law;
    const LawCalibration& c = fit_of(r.vehicles[0], law);
    ASSERT_EQ(c.keys.size(), truth.size()) << law;
    for (std::size_t k = 0; k < c.keys.size(); ++k) {
      const double t = truth.at(c.keys[k]);
      EXPECT_NEAR(c.values[k].value / t, 1.0, 1e-4) << law << " " << c.keys[k];
      EXPECT_LE(c.values[k].ci_low, t) << law << " " << c.keys[k];
      EXPECT_GE(c.values[k].ci_high, t) << law << " " << c.keys[k];
    }
    EXPECT_LT(c.rmse_spacing_m, 1e-4) << law;
  }
}

// Each law's 95% intervals against the truth over noisy records of that law
// (5 cm and 5 cm/s of sensor noise, as GHR's coverage test), and whether an
// interval that misses the truth comes with a warning (a number at a bound of
// its box, or poorly identified). CCFM_COVERAGE_SEEDS=N runs a longer study by hand.
struct Coverage {
  int inside = 0, total = 0;                          // every interval
  int clean_inside = 0, clean_total = 0;              // those of fits without a warning
  int silent_misses = 0;                              // misses in fits without a warning
  std::map<std::string, std::pair<int, int>> by_key;  // inside, total
};

Coverage measure_coverage(const std::string& toml, const std::map<std::string, double>& truth, const std::string& law,
                          std::uint64_t seeds) {
  const Record clean = simulate_record(toml);
  Coverage c;
  for (std::uint64_t seed = 1; seed <= seeds; ++seed) {
    Record rec = clean;
    rec.pairs.resize(1);
    add_noise(rec.pairs, 0.05, 0.05, seed);
    CalibrationOptions o;
    o.set_laws({law});
    const CalibrationResult r = calibrate(rec.pairs, o);
    if (r.vehicles.size() != 1) {
      ADD_FAILURE() << law << " seed " << seed << ": no fit";
      continue;
    }
    const LawCalibration& f = fit_of(r.vehicles[0], law);
    const bool warned = std::any_of(f.warnings.begin(), f.warnings.end(), [](const std::string& w) {
      return w.find("at its bound") != std::string::npos || w.find("poorly identified") != std::string::npos;
    });
    for (std::size_t k = 0; k < f.keys.size(); ++k) {
      const double t = truth.at(f.keys[k]);
      const bool in = f.values[k].ci_low <= t && t <= f.values[k].ci_high;
      c.inside += in, ++c.total;
      if (!warned) c.clean_inside += in, ++c.clean_total, c.silent_misses += !in;
      auto& [i, n] = c.by_key[f.keys[k]];
      i += in, ++n;
    }
  }
  std::cerr << law << ": " << c.inside << " of " << c.total << " intervals hold the truth, " << c.clean_inside << " of "
            << c.clean_total << " in fits without a warning;";
  for (const auto& [key, in_n] : c.by_key) std::cerr << " " << key << " " << in_n.first << "/" << in_n.second;
  std::cerr << "\n";
  return c;
}

// Where a record identifies every number of the law, the intervals of fits
// without a warning hold the truth at least 80% of the time (a binomial(15,
// 0.95) falls below 12 of 15 with probability 0.5%; ACC's five numbers miss
// together, so its fits count in fives: 6 of them, 24 of 30 needed). Where it
// does not, no interval misses the truth unless its fit warns. Measured
// (CCFM_COVERAGE_SEEDS=12; the seeds are fixed):
// - OVM behind the sine: no warnings, 20 of 20 (4 seeds);
// - ACC behind a dip (tau 0.8 s): no warnings, 55 of 60, each number 11/12;
// - ACC behind the sine (tau 0.3 s): one frequency excites it, which fixes a
//   gain and a phase, not five numbers: tau went to its lower bound 0.1 s in
//   12 of 12 fits, each warned; 45 of 60 held the truth (k1 and k2 12/12,
//   s0 3/12, tau 8/12, time_headway 10/12).
TEST(LawCalibration, NoisyRecordsFallInsideTheirIntervals) {
  const char* env = std::getenv("CCFM_COVERAGE_SEEDS");
  const std::uint64_t seeds = env ? std::strtoull(env, nullptr, 10) : 3;
  const auto identified = [](const Coverage& c) {
    EXPECT_GE(c.clean_total, c.total / 2);  // the check below is not vacuous
    EXPECT_GE(c.clean_inside, 0.8 * c.clean_total);
  };
  const std::string ovm = std::string("[model]\nlaw = \"ovm\"\n[leader]\n") + kSineLeader +
                          "\n[[vehicle]]\nalpha = 1.0\nv_max = 33\ns_c = 25\nw = 10\ntau = 0.5\n" + kSim;
  identified(
      measure_coverage(ovm, {{"alpha", 1.0}, {"v_max", 33}, {"s_c", 25}, {"w", 10}, {"tau", 0.5}}, "ovm", seeds));
  const std::string acc_dip = std::string("[model]\nlaw = \"acc\"\n[leader]\n") + kDipLeader +
                              "\n[[vehicle]]\nk1 = 0.2\nk2 = 0.5\ns0 = 4\ntime_headway = 1.4\ntau = 0.8\n" + kSim;
  std::map<std::string, double> acc_dip_truth = kAccTruth;
  acc_dip_truth["tau"] = 0.8;
  identified(measure_coverage(acc_dip, acc_dip_truth, "acc", 2 * seeds));
  EXPECT_EQ(measure_coverage(kAcc, kAccTruth, "acc", seeds).silent_misses, 0);
}

// BIC picks the law that made the record among laws that can mimic it: FVDM
// linearised is ACC's structure (alpha V' and alpha for k1 and k1 h, lambda for
// k2), and FVDM with lambda = 0 is OVM, so only the nonlinear part tells them
// apart. Behind a dip from 15 to 5 m/s (measured margins: ACC 17 below FVDM on
// ACC's record, OVM 119 below FVDM, FVDM 1197 below OVM). Behind a 4 m/s dip the
// spacing stays where V is nearly linear: FVDM's record then chose ACC (9
// lower) and OVM's chose FVDM (13 lower), so small excursions cannot settle it.
TEST(LawCalibration, EachLawsRecordSelectsThatLaw) {
  const std::string tail = std::string(
      "[leader]\nprofile = \"dip\"\nspeed = 15.0\ndepth = 10.0\ntime = 10.0\nduration = 10.0\n[[vehicle]]\n");
  const std::vector<std::pair<std::string, std::string>> records{
      {"acc", "k1 = 0.2\nk2 = 0.5\ns0 = 4\ntime_headway = 1.4\ntau = 0.8\n"},
      {"ovm", "alpha = 1.0\nv_max = 33\ns_c = 25\nw = 10\ntau = 0.5\n"},
      {"fvdm", "alpha = 0.6\nv_max = 33\ns_c = 25\nw = 10\nlambda = 0.4\ntau = 0.5\n"}};
  for (const auto& [law, keys] : records) {
    Record rec = simulate_record("[model]\nlaw = \"" + law + "\"\n" + tail + keys + kSim);
    add_noise(rec.pairs, 0.05, 0.05, 7);
    rec.pairs.resize(1);
    CalibrationOptions o;
    o.set_laws({"acc", "ovm", "fvdm"});
    const CalibrationResult r = calibrate(rec.pairs, o);
    ASSERT_EQ(r.vehicles.size(), 1u) << law;
    const FollowerCalibration& f = r.vehicles[0];
    EXPECT_EQ(f.best_law, law);
    for (const auto& c : f.laws) std::cerr << law << " record, " << c.law << " fit: BIC " << c.bic << "\n";
  }
}

TEST(LawCalibration, AnIdmRecordSelectsIdm) {
  Record rec = simulate_record(kIdm);
  add_noise(rec.pairs, 0.03, 0.03, 11);
  CalibrationOptions o;
  o.set_laws({"ghr", "acc", "idm"});
  const CalibrationResult r = calibrate(rec.pairs, o);
  ASSERT_EQ(r.vehicles.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    const FollowerCalibration& f = r.vehicles[i];
    EXPECT_EQ(f.best_law, "idm") << f.label;
    ASSERT_EQ(f.laws.size(), 3u);
    const LawCalibration& c = fit_of(f, "idm");
    ASSERT_EQ(c.fixed.size(), 1u);  // delta, held at its default 4
    EXPECT_EQ(c.fixed[0].first, "delta");
    // Near the truth (the noise makes the keys IDM's record identifies least, v0 and tau, the loosest).
    for (std::size_t k = 0; k < c.keys.size(); ++k)
      EXPECT_NEAR(c.values[k].value / kIdmTruth[i].at(c.keys[k]), 1.0, 0.5) << f.label << " " << c.keys[k];
    // A law without IDM's nonlinearity leaves residuals well above the noise.
    EXPECT_GT(fit_of(f, "ghr").bic, c.bic + 10.0) << f.label;
  }
  // The report: the top-level keys are the selected law's; fitted.toml is that law's platoon.
  const nlohmann::json doc = calibration_json(r, {"test", ObservedFormat::Pairs, {"alpha", "tau"}});
  const auto& v = doc["vehicles"][0];
  EXPECT_EQ(v["law"], "idm");
  EXPECT_FALSE(v.contains("alpha"));
  EXPECT_NEAR(v["a_max"].get<double>(), 1.2, 0.3);
  EXPECT_TRUE(v["laws"].contains("ghr") && v["laws"].contains("acc") && v["laws"]["idm"].contains("bic"));
  const FittedScenario fs = fitted_scenario(r, rec.pairs, "leader_speed.csv");
  const auto dir = std::filesystem::temp_directory_path() / ("ccfm_law_fitted_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "fitted.toml") << fs.toml;
  std::ofstream(dir / "leader_speed.csv") << fs.leader_table_csv;
  const Scenario back = load_scenario(dir / "fitted.toml");
  std::filesystem::remove_all(dir);
  ASSERT_NE(back.platoon.other_law(), nullptr);
  EXPECT_EQ(back.platoon.law_name(), "idm");
  EXPECT_NEAR(back.platoon.follower(2).tau, fit_of(r.vehicles[1], "idm").values.back().value, 1e-9);
}

TEST(LawCalibration, AGhrRecordSelectsGhr) {
  Record rec = simulate_record(platoon_toml({{0.06, 0.5, 0}}, 2, 1, 150, kSineLeader));
  add_noise(rec.pairs, 0.03, 0.03, 5);
  CalibrationOptions o;
  o.set_laws({"ghr", "idm"});
  const CalibrationResult r = calibrate(rec.pairs, o);
  ASSERT_EQ(r.vehicles.size(), 1u);
  for (const auto& f : r.vehicles) {
    EXPECT_EQ(f.best_law, "ghr") << f.label;
    // GHR's own fit is the one calibrate always made: the comparison does not change it.
    EXPECT_EQ(fit_of(f, "ghr").values.front().value, f.alpha.value);
  }
}

TEST(LawCalibration, BadLawListsAreNamed) {
  CalibrationOptions o;
  EXPECT_THROW(o.set_laws({"idm", "idm"}), InputError);
  EXPECT_THROW(o.set_laws({"kdm"}), InputError);
  EXPECT_THROW(o.set_laws({"custom"}), InputError);
  EXPECT_THROW(o.set_laws({}), InputError);
  o.set_fit({"alpha", "tau", "actuator_lag"});
  EXPECT_THROW(o.set_laws({"ghr", "acc"}), InputError);
  EXPECT_NO_THROW(o.set_laws({"ghr"}));
}

}  // namespace
}  // namespace ccfm
