// ccfm sweep over a law's own keys: each point's verdicts are those of the
// law at that point, and without delay they are the literature's: the
// linear ACC law is string stable iff kappa (k1 h^2 + 2 k2 h) >= 2.
#include <gtest/gtest.h>

#include <string>

#include "ccfm/core/parallel.hpp"
#include "ccfm/io/scenario.hpp"
#include "ccfm/studies/parameter_sweep.hpp"

using namespace ccfm;

namespace {
const std::string kAcc = R"([model]
law = "acc"
[leader]
profile = "dip"
speed = 20
depth = 2
[[vehicle]]
count = 3
k1 = 0.3
k2 = 0.4
time_headway = 1.5
tau = 0
[simulation]
duration = 40
step = 0.01
)";
}  // namespace

TEST(LawSweep, TimeHeadwayAxisFollowsTheNoDelayCriterion) {
  const Scenario base = parse_scenario(kAcc, "acc.toml");
  const std::vector<SweepAxis> axes{parse_sweep_axis("vehicle.*.time_headway=0.5:3:26")};
  ThreadExecutor ex(2);
  const auto rs = run_sweep(study_case(base), axes, {}, ex);
  ASSERT_EQ(rs.size(), 26u);
  int stable = 0;
  for (std::size_t j = 0; j < rs.size(); ++j) {
    const double h = 0.5 + 0.1 * static_cast<double>(j), crit = 0.3 * h * h + 2 * 0.4 * h;
    ASSERT_EQ(rs[j].status, "ok") << rs[j].message;
    if (std::abs(crit - 2) < 1e-3) continue;
    EXPECT_EQ(*rs[j].string_stable, crit >= 2) << "h = " << h;
    // The verdicts are over the dip's speeds 18..20 m/s (a linear law's loop is the same
    // at each), the worst point's spacing the law's s* = s0 + h v there.
    EXPECT_GE(*rs[j].worst_speed, 18.0);
    EXPECT_LE(*rs[j].worst_speed, 20.0);
    EXPECT_NEAR(*rs[j].worst_spacing, 2 + h * *rs[j].worst_speed, 1e-12);
    // A dip leaves the equilibrium: a simulation is needed where a verdict fails on the way.
    EXPECT_EQ(*rs[j].needs_simulation, !(*rs[j].locally_stable && *rs[j].non_oscillatory && *rs[j].string_stable));
    stable += *rs[j].string_stable;
  }
  EXPECT_GT(stable, 3);
  EXPECT_LT(stable, 22);
}

// With --simulate every point runs; a point whose law has no steady flow at U
// is an invalid row with the reason, not an abort.
TEST(LawSweep, SimulatedPointsAndPointsWithoutAnEquilibrium) {
  const Scenario base = parse_scenario(kAcc, "acc.toml");
  ThreadExecutor ex(1);
  const auto rs = run_sweep(study_case(base), {parse_sweep_axis("vehicle.2.k2=0.2,0.8")}, {true}, ex);
  ASSERT_EQ(rs.size(), 2u);
  for (const auto& r : rs) {
    EXPECT_EQ(r.status, "completed") << r.message;
    EXPECT_TRUE(r.settling_time.has_value());
  }
  const Scenario ovm = parse_scenario(
      "[model]\nlaw = \"ovm\"\n[leader]\nspeed = 10\n[[vehicle]]\nalpha = 1\nv_max = 30\ns_c = 20\nw = 10\ntau = 0.2\n"
      "headway = 30\n",
      "ovm.toml");
  const auto o = run_sweep(study_case(ovm), {parse_sweep_axis("leader.speed=10,29.9")}, {}, ex);
  EXPECT_EQ(o[0].status, "ok");
  EXPECT_EQ(o[1].status, "invalid");
  EXPECT_NE(o[1].message.find("leader.speed = 29.9"), std::string::npos) << o[1].message;
}
