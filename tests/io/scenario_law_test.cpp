// Scenario files under a law other than GHR: [model] law selects it, each
// follower's keys come from the law's parameter table (defaults, ranges,
// located errors), a follower without a headway starts at the law's
// equilibrium spacing, and the writer and --set read back what was written.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "ccfm/core/error.hpp"
#include "ccfm/io/scenario.hpp"

using namespace ccfm;

namespace {
std::string error_of(const std::string& toml, const std::vector<Override>& o = {}) {
  try {
    parse_scenario(toml, "s.toml", o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

const std::string kAcc = R"(kappa = 1.5
[model]
law = "acc"
[leader]
profile = "step"
initial_speed = 20
speed = 25
time = 5
[[vehicle]]
count = 2
k1 = 0.2
k2 = 0.6
time_headway = 1.2
tau = 0.3
[[vehicle]]
k1 = 0.3
k2 = 0.5
s0 = 5
time_headway = 1.6
tau = 0.4
headway = 33
)";

const laws::Acc::Params& acc_params(const Scenario& s, std::size_t i) {
  return std::get<LawFollowers<laws::Acc>>(*s.platoon.other_law()).params.at(i - 1);
}
}  // namespace

TEST(ScenarioLaw, TheTableGivesTheKeysTheirDefaultsAndTheStartSpacing) {
  const Scenario s = parse_scenario(kAcc, "s.toml");
  ASSERT_EQ(s.platoon.size(), 3u);
  EXPECT_EQ(s.platoon.law_name(), "acc");
  EXPECT_EQ(s.platoon.kappa(), 1.5);
  EXPECT_EQ(acc_params(s, 2).k1, 0.2);
  EXPECT_EQ(acc_params(s, 2).s0, 2.0);  // the table's default
  EXPECT_EQ(acc_params(s, 3).s0, 5.0);
  // No headway: the policy's spacing at the start speed (the step's initial 20 m/s), not at U.
  EXPECT_DOUBLE_EQ(s.platoon.follower(1).headway, 2.0 + 1.2 * 20.0);
  EXPECT_EQ(s.platoon.follower(3).headway, 33.0);
  EXPECT_EQ(s.headway_at_equilibrium, (std::vector<std::size_t>{1, 2}));
  // The analysis' spacing is at U whatever the start.
  EXPECT_DOUBLE_EQ(s.platoon.equilibrium_spacing(1, 25.0), 2.0 + 1.2 * 25.0);
  EXPECT_DOUBLE_EQ(s.platoon.equilibrium_spacing(3, 25.0), 5.0 + 1.6 * 25.0);
  // Another start, another start speed.
  const Scenario rest = parse_scenario(kAcc + "[simulation]\nstart = \"rest\"\n", "s.toml");
  EXPECT_EQ(rest.platoon.follower(1).headway, 2.0);
  const Scenario cruise = parse_scenario(kAcc + "[simulation]\nstart = \"cruise\"\n", "s.toml");
  EXPECT_DOUBLE_EQ(cruise.platoon.follower(2).headway, 2.0 + 1.2 * 25.0);
}

TEST(ScenarioLaw, GhrIsStillTheDefaultAndCanBeNamed) {
  const std::string ghr = "[leader]\nspeed = 10\n[[vehicle]]\nalpha = 0.7\ntau = 0.45\nheadway = 20\n";
  const Scenario a = parse_scenario(ghr, "a.toml"), b = parse_scenario("[model]\nlaw = \"ghr\"\n" + ghr, "b.toml");
  EXPECT_EQ(a.platoon.other_law(), nullptr);
  EXPECT_EQ(b.platoon.other_law(), nullptr);
  EXPECT_EQ(a.platoon.followers(), b.platoon.followers());
  EXPECT_EQ(to_toml(a), to_toml(b));
  EXPECT_EQ(to_toml(a).find("[model]"), std::string::npos);  // GHR's written form is as before
}

TEST(ScenarioLaw, WrittenScenarioReadsBackToTheSameValues) {
  const Scenario s = parse_scenario(kAcc, "s.toml");
  const std::string text = to_toml(s);
  const Scenario r = parse_scenario(text, "r.toml");
  EXPECT_EQ(r.platoon.law_name(), "acc");
  EXPECT_EQ(r.platoon.kappa(), s.platoon.kappa());
  EXPECT_EQ(r.platoon.followers(), s.platoon.followers());
  for (std::size_t i = 1; i <= 3; ++i) {
    EXPECT_EQ(acc_params(r, i).k1, acc_params(s, i).k1);
    EXPECT_EQ(acc_params(r, i).k2, acc_params(s, i).k2);
    EXPECT_EQ(acc_params(r, i).s0, acc_params(s, i).s0);
    EXPECT_EQ(acc_params(r, i).time_headway, acc_params(s, i).time_headway);
  }
  EXPECT_EQ(r.headway_at_equilibrium, s.headway_at_equilibrium);
  EXPECT_NE(text.find("count = 2"), std::string::npos) << text;
  EXPECT_EQ(to_toml(r), text);
}

TEST(ScenarioLaw, SetReachesTheLawsKeysAndTheStartSpacingFollows) {
  const Scenario s = parse_scenario(kAcc, "s.toml");
  const Scenario t = apply_overrides(s, {{"vehicle.*.time_headway", "2"}, {"leader.initial_speed", "10"}});
  EXPECT_EQ(acc_params(t, 1).time_headway, 2.0);
  EXPECT_EQ(acc_params(t, 3).time_headway, 2.0);
  EXPECT_DOUBLE_EQ(t.platoon.follower(2).headway, 2.0 + 2.0 * 10.0);  // recomputed: it was not given
  EXPECT_EQ(t.platoon.follower(3).headway, 33.0);                     // given: kept
  const Scenario u = apply_overrides(s, {{"vehicle.2.k1", "0.05"}});
  EXPECT_EQ(acc_params(u, 1).k1, 0.2);
  EXPECT_EQ(acc_params(u, 2).k1, 0.05);
  EXPECT_NE(error_of(kAcc, {{"vehicle.2.k1", "-1"}}).find("--set: vehicle.2.k1 = -1: must be > 0"), std::string::npos)
      << error_of(kAcc, {{"vehicle.2.k1", "-1"}});
}

TEST(ScenarioLaw, BadInputIsNamedWithItsPlaceAndItsRange) {
  auto has = [](const std::string& text, const std::string& part) {
    EXPECT_NE(text.find(part), std::string::npos) << text;
  };
  // A key out of its table's range, located in the file.
  std::string bad = kAcc;
  bad.replace(bad.find("k2 = 0.5"), 8, "k2 = -0.5");
  has(error_of(bad), "s.toml:17:6: vehicle.3.k2 = -0.5: must be >= 0");
  // A required key missing, a GHR key under another law, a typo.
  std::string missing = kAcc;
  missing.erase(missing.find("k1 = 0.3\n"), 9);
  has(error_of(missing), "vehicle.3.k1: missing (required in [[vehicle]] 3)");
  std::string with_alpha = kAcc;
  with_alpha.insert(with_alpha.find("k1 = 0.3"), "alpha = 0.5\n");
  has(error_of(with_alpha), "vehicle.3.alpha: unknown key in [[vehicle]] 3");
  std::string typo = kAcc;
  typo.replace(typo.find("time_headway = 1.6"), 12, "time_headwy");
  has(error_of(typo), "(did you mean \"time_headway\"?)");
  has(error_of("m = 1\n" + kAcc), "s.toml:1:5: m: a parameter of the \"ghr\" law only");
  has(error_of(std::string(kAcc).replace(kAcc.find("\"acc\""), 5, "\"idm2\"")),
      "model.law = \"idm2\": must be one of \"ghr\", \"acc\", \"ovm\", \"fvdm\", \"idm\"");
  // An uncertain law key is checked against its table's range, located in the file.
  std::string uncertain = kAcc;
  uncertain.replace(uncertain.find("k2 = 0.5"), 8, "k2 = { min = -0.5, max = 1 }");
  has(error_of(uncertain),
      "s.toml:17:6: vehicle.3.k2 = interval [-0.5, 1]: its support [-0.5, 1] leaves the allowed "
      "range (must be >= 0)");
}

TEST(ScenarioLaw, NoEquilibriumAtTheStartSpeedIsAnErrorThatSaysWhy) {
  // OVM's V tops out at (v_max / 2)(1 + tanh(s_c / w)) = 15 (1 + tanh 2) = 29.46 m/s: no spacing gives 30.
  const std::string ovm =
      "[model]\nlaw = \"ovm\"\n[leader]\nspeed = 30\n[[vehicle]]\nalpha = 1\nv_max = 30\n"
      "s_c = 20\nw = 10\ntau = 0.2\n";
  const std::string e = error_of(ovm);
  EXPECT_NE(e.find("vehicle.1 = (no headway): no headway is given, and the ovm law's equilibrium spacing at the "
                   "start speed 30 m/s does not exist"),
            std::string::npos)
      << e;
  // Given a headway, the platoon can start; the analysis at U = 30 still has no steady flow to linearise.
  const Scenario s = parse_scenario(ovm + "headway = 40\n", "s.toml");
  EXPECT_THROW(s.platoon.equilibrium_spacing(1, 30.0), ValidationError);
  EXPECT_NEAR(s.platoon.equilibrium_spacing(1, 29.0), 20 + 10 * std::atanh(2 * 29.0 / 30 - std::tanh(2.0)), 1e-12);
}
