// Scenario files: the contract's keys, count expansion, --set overrides, and a
// clear, located error for each kind of bad input.
#include "ccfm/io/scenario.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>

#include "ccfm/core/error.hpp"

using namespace ccfm;

namespace {
std::string error_of(const std::string& toml, const std::vector<Override>& o = {}) {
  try {
    parse_scenario(toml, "s.toml", o, CCFM_TEST_DATA_DIR);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}
const std::string kMinimal = "[leader]\nspeed = 10.0\n[[vehicle]]\nalpha = 0.7\ntau = 0.45\nheadway = 20.0\n";
}  // namespace

TEST(Scenario, DefaultIsThePapersPlatoon) {
  const Scenario s = default_scenario();
  ASSERT_EQ(s.platoon.size(), 4u);
  EXPECT_EQ(s.platoon.m(), 2.0);
  EXPECT_EQ(s.platoon.l(), 1.0);
  EXPECT_EQ(s.leader.final_speed(), 10.0);
  EXPECT_EQ(s.leader.name(), "exponential");
  EXPECT_NEAR(s.platoon.follower(3).tau, std::numbers::pi / 7, 1e-15);
  EXPECT_EQ(s.platoon.follower(4).alpha, 0.8);
}

TEST(Scenario, ExampleFileEqualsTheEmbeddedDefault) {
  const Scenario a = default_scenario(), b = load_scenario(CCFM_EXAMPLES_DIR "/paper_platoon.toml");
  for (std::size_t i = 1; i <= 4; ++i) {
    EXPECT_EQ(a.platoon.follower(i).alpha, b.platoon.follower(i).alpha);
    EXPECT_EQ(a.platoon.follower(i).tau, b.platoon.follower(i).tau);
    EXPECT_EQ(a.platoon.follower(i).headway, b.platoon.follower(i).headway);
  }
  EXPECT_EQ(a.simulation.duration, b.simulation.duration);
  EXPECT_EQ(a.simulation.start, b.simulation.start);
}

TEST(Scenario, CountRepeatsAVehicleAndSetAddressesTheExpandedList) {
  const std::string t =
      "[leader]\nspeed = 10.0\n[[vehicle]]\ncount = 3\nalpha = 0.5\ntau = 0.2\nheadway = 20\n"
      "[[vehicle]]\nalpha = 0.9\ntau = 0.1\nheadway = 30\n";
  const Scenario s = parse_scenario(t, "s.toml", {{"vehicle.3.tau", "0.5"}, {"l", "1.05"}, {"kappa", "1.02"}});
  ASSERT_EQ(s.platoon.size(), 4u);
  EXPECT_EQ(s.platoon.follower(2).tau, 0.2);
  EXPECT_EQ(s.platoon.follower(3).tau, 0.5);
  EXPECT_EQ(s.platoon.follower(4).alpha, 0.9);
  EXPECT_EQ(s.platoon.l(), 1.05);
  EXPECT_EQ(s.platoon.kappa(), 1.02);
}

TEST(Scenario, SetCanChangeStringsAndCreateTables) {
  const Scenario s = parse_scenario(kMinimal, "s.toml",
                                    {{"leader.profile", "sine"},
                                     {"leader.amplitude", "0.5"},
                                     {"leader.period", "20"},
                                     {"simulation.method", "euler"},
                                     {"simulation.perturbation.speed", "-0.5"}});
  EXPECT_EQ(s.leader.name(), "sine");
  EXPECT_EQ(s.simulation.method, Method::Euler);
  ASSERT_TRUE(s.simulation.perturbation);
  EXPECT_EQ(s.simulation.perturbation->speed, -0.5);
  EXPECT_EQ(s.simulation.perturbation->vehicle, 1u);
}

TEST(Scenario, SpeedTableFromCsv) {
  const Scenario s = parse_scenario("[leader]\nprofile = \"table\"\nfile = \"leader_ok.csv\"\n" + kMinimal.substr(21),
                                    "s.toml", {}, CCFM_TEST_DATA_DIR);
  EXPECT_EQ(s.leader.final_speed(), 10.0);
  EXPECT_EQ(s.leader.speed(2.5), 9.0);
}

TEST(Scenario, ErrorsNameFieldValueAndRange) {
  EXPECT_EQ(error_of(kMinimal, {{"vehicle.1.alpha", "-1"}}), "--set: vehicle.1.alpha = -1: must be in [1e-06, 1e+06]");
  EXPECT_EQ(error_of(kMinimal, {{"m", "2.5"}}), "--set: m = 2.5: must be in [-2, 2]");
  // Locations survive `count` expansion.
  EXPECT_EQ(error_of("[leader]\nspeed = 10.0\n[[vehicle]]\ncount = 2\nalpha = 0\ntau = 0.45\nheadway = 20.0\n"),
            "s.toml:5:9: vehicle.1.alpha = 0: must be in [1e-06, 1e+06]");
  EXPECT_EQ(error_of("m = 2.5\n" + kMinimal), "s.toml:1:5: m = 2.5: must be in [-2, 2]");
  EXPECT_EQ(error_of("l = nan\n" + kMinimal), "s.toml:1:5: l = nan: must be finite and in [0, 10]");
  EXPECT_EQ(error_of("kappa = inf\n" + kMinimal), "s.toml:1:9: kappa = inf: must be finite and in [1e-06, 1e+06]");
  EXPECT_EQ(error_of("m = \"two\"\n" + kMinimal), "s.toml:1:5: m = \"two\": must be a number");
  EXPECT_EQ(error_of(kMinimal + "[simulation]\nstep = 0\n"), "s.toml:8:8: simulation.step = 0: must be in (0, 1e+09]");
  EXPECT_EQ(error_of(kMinimal, {{"vehicle.1.actuator_lag", "-0.1"}}),
            "--set: vehicle.1.actuator_lag = -0.1: must be 0 (no lag) or in [1e-06, 100] s");
  EXPECT_EQ(error_of(kMinimal + "[simulation]\nmethod = \"rk45\"\n"),
            "s.toml:8:10: simulation.method = \"rk45\": must be one of \"rk4\", \"adaptive\", \"euler\"");
}

TEST(Scenario, UnknownKeysAreNamed) {
  EXPECT_EQ(error_of("lambda = 1\n" + kMinimal),
            "s.toml:1:10: lambda: unknown key in the scenario's top level (allowed here: kappa, l, leader, m, "
            "model, road, simulation, uncertainty, vehicle)");
  const std::string e = error_of(kMinimal + "hedway = 3\n");
  EXPECT_NE(e.find("vehicle.1.hedway: unknown key in [[vehicle]] 1"), std::string::npos) << e;
  // A key of another profile is not silently ignored either.
  EXPECT_NE(error_of("[leader]\nspeed = 10.0\nrate = 3\n" + kMinimal.substr(21)).find("leader.rate: unknown key"),
            std::string::npos);
  EXPECT_NE(error_of(kMinimal, {{"simulation.duratoin", "5"}}).find("simulation.duratoin: unknown key"),
            std::string::npos);
}

TEST(Scenario, SyntaxErrorsHaveLineAndColumn) {
  const std::string e = error_of("m = 2.0\nl = = 1\n");
  EXPECT_EQ(e.rfind("s.toml:2:", 0), 0u) << e;
  EXPECT_NE(e.find("TOML syntax error"), std::string::npos) << e;
}

TEST(Scenario, NonAsciiOutsideStringsIsASyntaxErrorNotUndefinedBehaviour) {
  // Found by the fuzzer: toml++ 3.3.0 reaches __builtin_unreachable() on these.
  EXPECT_EQ(error_of("m\xcf\xa0 ").rfind("s.toml:1:2: TOML syntax error", 0), 0u) << error_of("m\xcf\xa0 ");
  EXPECT_EQ(error_of("m = 2\nl = \xc3\xa9\n").rfind("s.toml:2:5: TOML syntax error", 0), 0u);
  // The look-ahead over a bare value, past quotes (the fuzzer's second find).
  EXPECT_EQ(error_of("spee=1''[ea\"0\x1d\xc9\xa4"
                     "e[\x16")
                .rfind("s.toml:1:", 0),
            0u);
  // In strings and comments they are fine.
  EXPECT_NE(error_of("# caf\xc3\xa9\n" + kMinimal + "[simulation]\nmethod = \"\xc3\xa9\"\n").find("must be one of"),
            std::string::npos);
  EXPECT_NO_THROW(parse_scenario("# na\xc3\xafve \xcf\xa0\n" + kMinimal, "s.toml"));
  EXPECT_NE(error_of(kMinimal, {{"leader.profile", "\xcf\xa0"}}).find("must be one of"), std::string::npos);
}

TEST(Scenario, MissingPiecesAndFiles) {
  EXPECT_EQ(error_of("[leader]\nspeed = 10.0\n"),
            "s.toml: vehicle = []: at least one follower ([[vehicle]] table) is required");
  EXPECT_NE(error_of("[[vehicle]]\nalpha = 1\ntau = 1\nheadway = 1\n").find("missing [leader]"), std::string::npos);
  EXPECT_NE(error_of("[leader]\nspeed = 10.0\n[[vehicle]]\nalpha = 1\nheadway = 1\n").find("vehicle.1.tau: missing"),
            std::string::npos);
  EXPECT_THROW(load_scenario("/nonexistent/x.toml"), InputError);
  const std::string bad_csv =
      error_of("[leader]\nprofile = \"table\"\nfile = \"leader_bad.csv\"\n" + kMinimal.substr(21));
  EXPECT_NE(bad_csv.find("leader_bad.csv:3: expected two numbers"), std::string::npos) << bad_csv;
  EXPECT_NE(error_of(kMinimal, {{"vehicle.2.tau", "1"}}).find("index 2 must be in [1, 1]"), std::string::npos);
  EXPECT_THROW(Override::parse("novalue"), InputError);
  // Found by the fuzzer: an override that replaces the vehicle array.
  EXPECT_NE(error_of(kMinimal, {{"vehicle", "3"}}).find("address one vehicle's key"), std::string::npos);
  EXPECT_NE(error_of(kMinimal, {{"vehicle.1", "3"}}).find("address one vehicle's key"), std::string::npos);
  // A million followers at most (and parsed without a table per follower).
  EXPECT_NE(error_of("[leader]\nspeed = 10.0\n[[vehicle]]\ncount = 1000001\nalpha = 1\ntau = 1\nheadway = 1\n")
                .find("at most 1000000 followers"),
            std::string::npos);
  const Scenario big = parse_scenario(
      "[leader]\nspeed = 10.0\n[[vehicle]]\ncount = 1000000\nalpha = 1\ntau = 1\n"
      "headway = 1\n",
      "s.toml", {{"vehicle.999999.tau", "2"}});
  EXPECT_EQ(big.platoon.size(), 1000000u);
  EXPECT_EQ(big.platoon.follower(999999).tau, 2.0);
  EXPECT_EQ(big.platoon.follower(1000000).tau, 1.0);
}

namespace {
void expect_same(const Scenario& a, const Scenario& b, const std::string& what) {
  EXPECT_EQ(a.platoon.m(), b.platoon.m()) << what;
  EXPECT_EQ(a.platoon.l(), b.platoon.l()) << what;
  EXPECT_EQ(a.platoon.kappa(), b.platoon.kappa()) << what;
  ASSERT_EQ(a.platoon.size(), b.platoon.size()) << what;
  for (std::size_t i = 1; i <= a.platoon.size(); ++i) {
    EXPECT_EQ(a.platoon.follower(i).alpha, b.platoon.follower(i).alpha) << what << i;
    EXPECT_EQ(a.platoon.follower(i).tau, b.platoon.follower(i).tau) << what << i;
    EXPECT_EQ(a.platoon.follower(i).headway, b.platoon.follower(i).headway) << what << i;
    EXPECT_EQ(a.platoon.follower(i).actuator_lag, b.platoon.follower(i).actuator_lag) << what << i;
  }
  // The uncertain numbers and their specs, in the same order.
  ASSERT_EQ(a.uncertain.size(), b.uncertain.size()) << what;
  for (std::size_t k = 0; k < a.uncertain.size(); ++k) {
    const auto &x = a.uncertain[k], &y = b.uncertain[k];
    EXPECT_EQ(x.key(), y.key()) << what;
    EXPECT_EQ(x.value.describe(), y.value.describe()) << what;
    EXPECT_EQ(static_cast<int>(x.value.kind), static_cast<int>(y.value.kind)) << what;
    EXPECT_EQ(x.value.p1, y.value.p1) << what;
    EXPECT_EQ(x.value.p2, y.value.p2) << what;
  }
  EXPECT_EQ(a.uncertainty.samples, b.uncertainty.samples) << what;
  EXPECT_EQ(a.uncertainty.seed, b.uncertainty.seed) << what;
  EXPECT_EQ(a.leader.name(), b.leader.name()) << what;
  for (double t : {-1.0, 0.0, 0.3, 1.7, 5.0, 12.5, 40.0, 1e3}) {
    EXPECT_EQ(a.leader.speed(t), b.leader.speed(t)) << what << " t = " << t;
    EXPECT_EQ(a.leader.position(t), b.leader.position(t)) << what << " t = " << t;
  }
  const auto &x = a.simulation, &y = b.simulation;
  EXPECT_TRUE(x.duration == y.duration && x.step == y.step && x.method == y.method && x.tolerance == y.tolerance &&
              x.sample_every == y.sample_every && x.epsilon == y.epsilon && x.window == y.window && x.start == y.start)
      << what;
  ASSERT_EQ(x.perturbation.has_value(), y.perturbation.has_value()) << what;
  if (x.perturbation) {
    EXPECT_EQ(x.perturbation->vehicle, y.perturbation->vehicle);
    EXPECT_EQ(x.perturbation->speed, y.perturbation->speed);
    EXPECT_EQ(x.perturbation->headway, y.perturbation->headway);
    EXPECT_EQ(x.perturbation->acceleration, y.perturbation->acceleration);
  }
}
}  // namespace

TEST(Scenario, ResolvedTomlReadsBackToTheSameScenario) {
  // The provenance text: parsed again it gives every value bit for bit.
  std::vector<Scenario> cases{
      default_scenario(), default_scenario({{"vehicle.3.tau", "0.45"}, {"l", "1.05"}, {"kappa", "0.1234567890123"}}),
      default_scenario({{"leader.profile", "sine"},
                        {"leader.amplitude", "1.5"},
                        {"leader.period", "7.3"},
                        {"simulation.method", "adaptive"}})};
  for (const char* f : {"paper_platoon.toml", "single_follower.toml", "long_platoon.toml"})
    cases.push_back(load_scenario(std::string(CCFM_EXAMPLES_DIR) + "/" + f));
  cases.push_back(parse_scenario(
      "[leader]\nprofile = \"table\"\nfile = \"leader_ok.csv\"\n" + kMinimal.substr(21) +
          "[simulation]\nstart = \"rest\"\n[simulation.perturbation]\nvehicle = 1\nspeed = 0.1\nheadway = -2.5\n",
      "s.toml", {}, CCFM_TEST_DATA_DIR));
  cases.push_back(
      parse_scenario("m = -1.5\nl = 0.3\n[leader]\nprofile = \"dip\"\nspeed = 13.1\ndepth = 2.2\ntime = 3.3\n"
                     "duration = 4.4\n[[vehicle]]\ncount = 3\nalpha = 0.1\ntau = 0.2\nheadway = 31.7\n"
                     "[[vehicle]]\nalpha = 0.3\ntau = 0\nheadway = 12\n",
                     "s.toml"));
  // An uncertain follower beside a plain one with its nominal value: not one `count` run.
  cases.push_back(
      parse_scenario("[leader]\nspeed = 10\n[[vehicle]]\nalpha = { min = 0.4, max = 0.6 }\ntau = 0.3\n"
                     "headway = 20\n[[vehicle]]\nalpha = 0.5\ntau = 0.3\nheadway = 20\n"
                     "[[vehicle]]\ncount = 2\nalpha = { distribution = \"lognormal\", median = 0.5, "
                     "sigma = 0.1 }\ntau = { min = 0.2, max = 0.3 }\nheadway = 20\n",
                     "s.toml"));
  cases.push_back(default_scenario({{"vehicle.2.actuator_lag", "0.123456789"},
                                    {"vehicle.4.actuator_lag", "1e-6"},
                                    {"simulation.perturbation.vehicle", "2"},
                                    {"simulation.perturbation.acceleration", "-0.75"}}));
  for (std::size_t j = 0; j < cases.size(); ++j) {
    const std::string text = to_toml(cases[j]);
    expect_same(cases[j], parse_scenario(text, "resolved.toml"), "case " + std::to_string(j) + "\n" + text);
  }
  // Runs of identical vehicles are written with count.
  EXPECT_NE(to_toml(cases[5]).find("count = 100"), std::string::npos);
  EXPECT_EQ(cases[1].overrides, (std::vector<std::string>{"vehicle.3.tau=0.45", "l=1.05", "kappa=0.1234567890123"}));
}
