// The plausibility flags against the rows of the run itself: a recorder at every
// step finds the first negative speed and the first acceleration beyond [-9, 5]
// m/s^2 independently, on both engines.
#include "ccfm/sim/plausibility.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "ccfm/io/report.hpp"
#include "ccfm/io/scenario.hpp"
#include "ccfm/sim/metrics.hpp"
#include "ccfm/sim/output.hpp"

using namespace ccfm;

namespace {
struct Found {
  double time = -1;
  std::size_t vehicle = 0;
};

// The first row (then the first follower in it) where `bad` holds, from the recorder's rows.
template <class Bad>
Found first(const TrajectoryRecorder& rec, const std::vector<double>& values, Bad bad) {
  const std::size_t V = rec.vehicles();
  for (std::size_t k = 0; k < rec.time.size(); ++k)
    for (std::size_t i = 1; i < V; ++i)
      if (bad(values[k * V + i])) return {rec.time[k], i};
  return {};
}
}  // namespace

TEST(Plausibility, FlagsAreTheFirstRowsThatLeaveTraffic) {
  // Issue 30's braking platoon: before vehicle 5 collides at 19.17 s, vehicle 4
  // brakes harder than 9 m/s^2, vehicle 3 accelerates beyond 5 and vehicle 4
  // reverses (m = 0 is an integer: the law goes on).
  const Scenario s = load_scenario(CCFM_TEST_DATA_DIR "/brake6.toml");
  for (Engine engine : {Engine::RowByRow, Engine::Wavefront}) {
    TrajectoryRecorder rec(s.simulation.step);
    PlausibilityObserver flags(s.platoon.size());
    MetricsObserver m(s.platoon.size(), s.simulation.epsilon, s.simulation.duration, s.simulation.window);
    ObserverList both({&rec, &flags, &m});
    const SimulationResult r = simulate(s, both, nullptr, engine);
    ASSERT_EQ(r.stop.cause, StopCause::Collision);
    const auto got = flags.result();
    const Found want[3] = {first(rec, rec.speed, [](double u) { return u < 0; }),
                           first(rec, rec.acceleration, [](double a) { return a < -9; }),
                           first(rec, rec.acceleration, [](double a) { return a > 5; })};
    ASSERT_EQ(got.size(), 3u);
    for (std::size_t c = 0; c < 3; ++c) {
      ASSERT_GT(want[c].time, 0) << c;
      EXPECT_EQ(got[c].kind, static_cast<FlagKind>(c));
      // The recorder samples on the step grid: the same row (to its rounding of t).
      EXPECT_NEAR(got[c].time, want[c].time, 1e-9) << c << " engine " << static_cast<int>(engine);
      EXPECT_EQ(got[c].vehicle, want[c].vehicle) << c;
      EXPECT_LT(got[c].time, r.stop.time);
    }
    EXPECT_LT(got[0].value, 0.0);
    EXPECT_LT(got[1].value, -9.0);
    EXPECT_GT(got[2].value, 5.0);
    // summary.json carries them, and their messages among the warnings.
    const nlohmann::json doc = summary_json(s, r, m.result(), {}, 0.0, got);
    ASSERT_EQ(doc["flags"].size(), 3u);
    EXPECT_EQ(doc["flags"][0]["kind"], "negative_speed");
    EXPECT_EQ(doc["flags"][0]["vehicle"], got[0].vehicle);
    EXPECT_EQ(doc["warnings"].size(), 3u);
    EXPECT_NE(doc["warnings"][0].get<std::string>().find("reverses"), std::string::npos);
  }
  // A calm run flags nothing (the paper's own platoon does: its leader starts from
  // rest behind followers at 10 m/s, and vehicle 1 brakes at 22.7 m/s^2).
  const Scenario calm = load_scenario(CCFM_EXAMPLES_DIR "/single_follower.toml");
  PlausibilityObserver none(calm.platoon.size());
  simulate(calm, none, nullptr, Engine::Auto);
  EXPECT_TRUE(none.result().empty());
}
