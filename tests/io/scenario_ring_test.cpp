// Ring scenarios: [road] kind = "ring" with its length, the uniform flow solved
// on reading (each car at its spacing, the road's speed), the keys a ring
// refuses with the reason, and the written form read back to the same case.
#include <gtest/gtest.h>

#include <string>

#include "ccfm/core/error.hpp"
#include "ccfm/io/scenario.hpp"
#include "ccfm/model/laws/ovm.hpp"

using namespace ccfm;

namespace {
std::string error_of(const std::string& toml) {
  try {
    parse_scenario(toml, "s.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

const std::string kOvm = R"([model]
law = "ovm"
[road]
kind = "ring"
length = 230
[[vehicle]]
count = 21
alpha = 1.0
v_max = 16.8
s_c = 10.45
w = 5
tau = 0.2
[[vehicle]]
alpha = 1.0
v_max = 14
s_c = 9
w = 5
tau = 0.2
)";

const std::string kGhr = R"(m = 0
l = 1
[road]
kind = "ring"
length = 100
speed = 10
[[vehicle]]
count = 4
alpha = 2
tau = 0.5
)";
}  // namespace

TEST(RingScenario, SolvesTheUniformFlowOnReading) {
  const Scenario s = parse_scenario(kOvm, "s.toml");
  ASSERT_TRUE(s.road.ring());
  EXPECT_EQ(s.road.length, 230.0);
  double sum = 0.0;
  for (std::size_t i = 1; i <= 22; ++i) {
    const Vehicle& v = s.platoon.follower(i);
    sum += v.headway;
    // Each car's spacing is its law's equilibrium at the ring's speed.
    const laws::Ovm::Params p = i < 22 ? laws::Ovm::Params{1.0, 16.8, 10.45, 5} : laws::Ovm::Params{1.0, 14, 9, 5};
    EXPECT_NEAR(laws::bando_velocity(p.v_max, p.s_c, p.w, v.headway), s.road.speed, 1e-9) << i;
  }
  EXPECT_NEAR(sum, 230.0, 1e-9);
  EXPECT_EQ(s.leader.final_speed(), s.road.speed);
  // GHR: L / N at the given speed.
  const Scenario g = parse_scenario(kGhr, "g.toml");
  EXPECT_EQ(g.road.speed, 10.0);
  for (const Vehicle& v : g.platoon.followers()) EXPECT_EQ(v.headway, 25.0);
}

TEST(RingScenario, WrittenFormReadsBackAndSetReSolvesTheFlow) {
  for (const std::string& text : {kOvm, kGhr}) {
    const Scenario s = parse_scenario(text, "s.toml");
    const Scenario back = parse_scenario(to_toml(s), "back.toml");
    EXPECT_EQ(back.road, s.road);
    EXPECT_EQ(back.platoon.followers(), s.platoon.followers());
    EXPECT_EQ(to_toml(back), to_toml(s));
  }
  // A longer ring is a faster flow: --set re-solves it.
  const Scenario s = parse_scenario(kOvm, "s.toml");
  const Scenario longer = apply_overrides(s, {Override::parse("road.length=250")});
  EXPECT_GT(longer.road.speed, s.road.speed);
  const Scenario g = parse_scenario(kGhr, "g.toml");
  EXPECT_EQ(apply_overrides(g, {Override::parse("vehicle.*.alpha=3")}).platoon.follower(2).headway, 25.0);
}

TEST(RingScenario, RefusesWhatARingCannotHaveWithTheReason) {
  EXPECT_NE(error_of(kOvm + "[leader]\nspeed = 10\n").find("[leader]: not on a ring"), std::string::npos);
  EXPECT_NE(error_of(kGhr + "headway = 20\n").find("vehicle.1.headway: not on a ring"), std::string::npos);
  std::string no_speed = kGhr;
  no_speed.replace(no_speed.find("speed = 10\n"), 11, "");
  EXPECT_NE(error_of(no_speed).find("road.speed = (missing): is required on a ring under the GHR law"),
            std::string::npos);
  std::string with_speed = kOvm;
  with_speed.replace(with_speed.find("length = 230\n"), 13, "length = 230\nspeed = 5\n");
  EXPECT_NE(error_of(with_speed).find("road.speed = 5: is GHR's only"), std::string::npos);
  EXPECT_NE(error_of(kOvm + "[simulation]\nstart = \"rest\"\n").find("a ring starts in its uniform flow"),
            std::string::npos);
  std::string open = kGhr;
  open.replace(open.find("kind = \"ring\""), 13, "kind = \"open\"");
  EXPECT_NE(error_of(open).find("road.length: a ring's key"), std::string::npos);
  EXPECT_NE(error_of(R"([model]
law = "acc"
[road]
kind = "ring"
length = 3
[[vehicle]]
count = 2
k1 = 0.2
k2 = 0.5
time_headway = 1
tau = 0.2
)")
                .find("road.length = 3: must be >= 4 m"),
            std::string::npos);
}

TEST(RingScenario, AKickLeavesTheCarBehindAPositiveSpacing) {
  Scenario g = parse_scenario(kGhr + "[simulation.perturbation]\nvehicle = 4\nheadway = 30\n", "g.toml");
  try {
    validate_scenario_simulation(g);
    FAIL() << "a kick beyond car 1's spacing was accepted";
  } catch (const ValidationError& e) {
    EXPECT_NE(std::string(e.what()).find("must be < car 1's spacing 25 m"), std::string::npos) << e.what();
  }
  // Within it the ring starts with car 4 moved back: its spacing + 20, car 1's - 20.
  g = parse_scenario(kGhr + "[simulation.perturbation]\nvehicle = 4\nheadway = 20\n", "g.toml");
  const InitialState st = initial_state(g);
  EXPECT_NEAR(st.headway[3], 45.0, 1e-12);
  EXPECT_NEAR(st.headway[0], 5.0, 1e-12);
  EXPECT_NEAR(st.position[0] - st.position[4], 100.0, 1e-12);
}
