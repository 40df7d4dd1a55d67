// MetricsObserver on a trajectory known in closed form: v(t) = 0.5 e^{-t} m/s
// and headway 20 + t m, sampled every 0.1 s for 10 s.
#include "ccfm/sim/metrics.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "sim/metrics_lanes.hpp"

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

// The block pass's SIMD lanes against a plain loop over the same rows: max and
// min are exact, so every lane width gives the same numbers, and the last row
// outside the band is the same row. The SSE2 pass is what a processor without
// AVX2 runs; here it is forced, as the widest pass is by default. A third of
// the trials barely leave the band (a few rows outside, anywhere, or none):
// the last such row is looked for only when the peak says there is one.
TEST(Metrics, EveryLaneWidthFindsTheSameExtremesAsAPlainLoop) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> dv(-1.0, 1.0), dx(15.0, 25.0);
  const double eps = 0.01;
  int none_outside = 0, far_from_end = 0;  // the cases the search from the end must get right
  for (int trial = 0; trial < 400; ++trial) {
    const std::size_t n = 1 + rng() % 70;
    const double amp = trial % 3 == 0 ? 0.0102 : 0.05;
    std::vector<double> ul(n + 1), u(n + 1), xl(n + 1), x(n + 1);
    for (std::size_t k = 0; k <= n; ++k) {
      u[k] = 10.0 + amp * dv(rng);
      // Some rows exactly on the band's edge (not outside: |v| > eps is strict) or equal to others.
      ul[k] = rng() % 7 == 0 ? u[k] + (rng() % 2 ? eps : -eps) : (rng() % 5 == 0 ? u[k] : u[k] + amp * dv(rng));
      x[k] = -dx(rng);
      xl[k] = rng() % 9 == 0 ? x[k] + 20.0 : x[k] + dx(rng);
    }
    const std::size_t k0 = 1 + rng() % 3, k1 = std::max(k0, n - rng() % 3);
    if (k1 > n) continue;
    double peak = 0.0, lo = INFINITY, hi = -INFINITY;
    std::size_t last = 0;
    for (std::size_t k = k0; k <= k1; ++k) {
      const double v = std::abs(ul[k] - u[k]), g = xl[k] - x[k];
      peak = std::max(peak, v), lo = std::min(lo, g), hi = std::max(hi, g);
      if (v > eps) last = k;
    }
    none_outside += last == 0;
    far_from_end += last > 0 && last + 8 <= k1;
    for (const auto lanes : {detail::Lanes::Widest, detail::Lanes::Sse2, detail::Lanes::Scalar}) {
      SCOPED_TRACE("lanes " + std::to_string(static_cast<int>(lanes)) + ", rows " + std::to_string(k0) + ".." +
                   std::to_string(k1));
      const detail::Extremes e = detail::extremes(ul.data(), u.data(), xl.data(), x.data(), k0, k1, eps, lanes);
      EXPECT_EQ(e.peak, peak);
      EXPECT_EQ(e.lo, lo);
      EXPECT_EQ(e.hi, hi);
      EXPECT_EQ(e.last_outside, last);
    }
  }
  EXPECT_GT(none_outside, 20);
  EXPECT_GT(far_from_end, 20);
}
