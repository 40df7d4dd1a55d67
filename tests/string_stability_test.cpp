// String stability: the peak of |H(jw)| against a dense frequency scan, the
// classical threshold g tau = 1/2, and the leader-to-vehicle amplification.
#include "ccfm/string_stability.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace ccfm;

namespace {
// Brute force: 2e6 linearly spaced frequencies on (0, 4 g_max].
double dense_scan(const std::vector<DelayLoop>& loops, double w_max) {
  double best = 0.0;
  const int n = 2'000'000;
  for (int k = 1; k <= n; ++k) {
    const double w = w_max * k / n;
    double prod = 1.0;
    for (const auto& l : loops) prod *= std::abs(speed_transfer(l, {0.0, w}));
    best = std::max(best, prod);
  }
  return best;
}
}  // namespace

TEST(StringStability, PeakGainMatchesDenseScan) {
  for (double gt : {0.55, 0.8, 1.2, 1.5}) {
    const DelayLoop loop{gt / 0.4, 0.4};
    const GainPeak p = peak_gain(loop);
    const double scan = dense_scan({loop}, 4 * loop.gain);
    // The refined peak is at least the scan's best, and the scan (grid step
    // ~2e-6 g) comes within 1e-6 relative of it.
    EXPECT_GE(p.gain, scan * (1 - 1e-12)) << gt;
    EXPECT_NEAR(p.gain, scan, 1e-6 * scan) << gt;
    EXPECT_NEAR(std::abs(speed_transfer(loop, {0.0, p.frequency})), p.gain, 1e-12 * p.gain);
  }
}

TEST(StringStability, ThresholdIsOneHalf) {
  for (double tau : {0.1, 0.45, 2.0}) {
    const DelayLoop below{0.499 / tau, tau}, above{0.501 / tau, tau};
    EXPECT_EQ(peak_gain(below).gain, 1.0);
    EXPECT_LE(dense_scan({below}, 4 * below.gain), 1.0 + 1e-12);
    EXPECT_GT(peak_gain(above).gain, 1.0);
    EXPECT_GT(dense_scan({above}, 4 * above.gain), 1.0);
  }
}

TEST(StringStability, LeaderAmplificationMatchesDenseScanOfTheProduct) {
  const std::vector<DelayLoop> loops{{2.5, 0.5}, {3.0, 0.1}, {4.0, 0.3}};
  const auto amp = leader_amplification(loops);
  ASSERT_EQ(amp.size(), 3u);
  for (std::size_t i = 0; i < loops.size(); ++i) {
    const std::vector<DelayLoop> prefix(loops.begin(), loops.begin() + static_cast<long>(i) + 1);
    const double scan = dense_scan(prefix, 16.0);
    EXPECT_NEAR(amp[i].gain, scan, 1e-6 * scan) << i;
  }
  // A string-stable second loop (g tau = 0.3) damps what the first amplifies.
  EXPECT_LT(amp[1].gain, peak_gain(loops[0]).gain);
}

TEST(StringStability, UnstableLoopHasNoPeak) {
  EXPECT_THROW(peak_gain({4.0, std::numbers::pi / 8 + 0.1}), std::domain_error);
}
