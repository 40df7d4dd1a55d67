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

TEST(LawCalibration, NoiseFreeRecordsGiveBackEveryKey) {
  // The machinery's exactness: a record of the law itself, without noise, gives
  // back every fitted key and tau to 1e-4 relative, inside its interval (the
  // replay's own error is 1e-5 m: law_replay_test), for a linear law and a
  // nonlinear one with a poorly identified key (IDM's v0 at speeds far below it).
  const std::string acc = std::string("[model]\nlaw = \"acc\"\n[leader]\n") + kSineLeader +
                          "\n[[vehicle]]\nk1 = 0.2\nk2 = 0.5\ns0 = 4\ntime_headway = 1.4\ntau = 0.3\n" + kSim;
  const std::map<std::string, double> acc_truth{
      {"k1", 0.2}, {"k2", 0.5}, {"s0", 4}, {"time_headway", 1.4}, {"tau", 0.3}};
  for (const auto& [toml, truth, law] :
       {std::tuple{acc, acc_truth, std::string("acc")}, std::tuple{kIdm, kIdmTruth[0], std::string("idm")}}) {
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
