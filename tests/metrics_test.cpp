// MetricsObserver on a trajectory known in closed form: v(t) = 0.5 e^{-t} m/s
// and headway 20 + t m, sampled every 0.1 s for 10 s.
#include "ccfm/metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace ccfm;

namespace {
RunMetrics feed(double until, StopCause stop) {
  MetricsObserver m(1, 0.01, 10.0, 2.0);
  double x0[2], u0[2], x1[2], u1[2], a[2] = {0, 0};
  auto state = [](double t, double* x, double* u) {
    u[0] = 10.0;
    u[1] = 10.0 - 0.5 * std::exp(-t);
    x[0] = 10.0 * t;
    x[1] = x[0] - (20.0 + t);
  };
  state(0, x1, u1);
  m.start({0, 0, x1, u1, a, x1, u1, a, 2});
  for (int k = 1; k * 0.1 <= until + 1e-9; ++k) {
    state((k - 1) * 0.1, x0, u0);
    state(k * 0.1, x1, u1);
    m.step({(k - 1) * 0.1, k * 0.1, x0, u0, a, x1, u1, a, 2});
  }
  m.finish({stop, until, 0, ""});
  return m.result();
}
}  // namespace

TEST(Metrics, SettlingPeakWindowAndHeadwaysOfAKnownTrajectory) {
  const RunMetrics r = feed(10.0, StopCause::Completed);
  const VehicleMetrics& v = r.vehicles[0];
  // |v| > 0.01 while t < ln 50 = 3.912 s: the last sample outside the band is 3.9 s.
  ASSERT_TRUE(v.settling_time);
  EXPECT_NEAR(*v.settling_time, 3.9, 1e-9);
  EXPECT_NEAR(*r.platoon_settling_time, 3.9, 1e-9);
  EXPECT_DOUBLE_EQ(v.peak_relative_speed, 0.5);
  ASSERT_TRUE(v.window_amplitude);  // over [8, 10] s: (v(8) - v(10)) / 2
  EXPECT_NEAR(*v.window_amplitude, 0.25 * (std::exp(-8.0) - std::exp(-10.0)), 1e-12);
  EXPECT_NEAR(v.final_headway, 30.0, 1e-9);
  EXPECT_NEAR(v.min_headway, 20.0, 1e-9);
  EXPECT_NEAR(v.max_headway, 30.0, 1e-9);
  EXPECT_NEAR(v.final_relative_speed, 0.5 * std::exp(-10.0), 1e-12);
}

TEST(Metrics, AnEarlyStopHasNoWindowAndAnUnsettledVehicleNoSettlingTime) {
  const RunMetrics r = feed(2.0, StopCause::Collision);
  EXPECT_FALSE(r.vehicles[0].window_amplitude);  // the final window was never reached
  EXPECT_FALSE(r.vehicles[0].settling_time);     // |v(2)| = 0.068 > epsilon
  EXPECT_FALSE(r.platoon_settling_time);
  EXPECT_NEAR(r.final_time, 2.0, 1e-9);
}
