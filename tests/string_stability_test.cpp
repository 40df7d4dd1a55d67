// String stability: the peak of |H(jw)| against a dense frequency scan, the
// classical threshold g tau = 1/2, and the leader-to-vehicle amplification.
#include "ccfm/linear/string_stability.hpp"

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
  // Including a peak close to w = 0 (g tau just above 1/2) and a sharp one near the
  // boundary (g tau just below pi/2), the two ends the 64-point grid must bracket.
  for (double gt : {0.5001, 0.501, 0.55, 0.8, 1.2, 1.5}) {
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

TEST(StringStability, SharpPeakNearTheBoundaryIsBracketed) {
  // g tau = 1.57: |H| peaks at ~2337 with a relative width ~1e-3. The dense scan
  // (step 2e-6 g) sees the top to ~1e-5; the direct complex evaluation at the
  // refined frequency agrees to 1e-9 (|H|^2 = g^2 / D with D ~ g^2 / 2337^2, so
  // rounding in D is amplified by ~2337^2 ~ 5e6 over 1e-16).
  const DelayLoop loop{1.57 / 0.4, 0.4};
  const GainPeak p = peak_gain(loop);
  const double scan = dense_scan({loop}, 4 * loop.gain);
  EXPECT_GE(p.gain, scan * (1 - 1e-12));
  EXPECT_NEAR(p.gain, scan, 1e-5 * scan);
  EXPECT_NEAR(std::abs(speed_transfer(loop, {0.0, p.frequency})), p.gain, 1e-9 * p.gain);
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

namespace {
// sup_w of the product by an independent route: complex transfer functions
// (not the log-gain formula), a scan of 20000 log-spaced points, then golden
// section on the best cell down to 1e-13 in w.
double product_sup(const std::vector<DelayLoop>& loops, double w_lo, double w_hi) {
  auto f = [&](double w) {
    double s = 0.0;
    for (const auto& l : loops) s += std::log(std::abs(speed_transfer(l, {0.0, w})));
    return s;
  };
  const int n = 20000;
  double best = -1e300, wb = w_lo;
  for (int k = 0; k <= n; ++k) {
    const double w = w_lo * std::pow(w_hi / w_lo, static_cast<double>(k) / n);
    if (const double v = f(w); v > best) best = v, wb = w;
  }
  const double step = std::pow(w_hi / w_lo, 1.0 / n);
  double a = wb / step, b = wb * step;
  const double r = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int it = 0; it < 200 && b - a > 1e-13 * b; ++it) {
    const double c = b - r * (b - a), d = a + r * (b - a);
    (f(c) > f(d) ? b : a) = f(c) > f(d) ? d : c;
  }
  return std::exp(f(0.5 * (a + b)));
}
}  // namespace

TEST(StringStability, LongHeterogeneousPlatoonsUseTheLocalGridToWithinItsStatedError) {
  // 600 distinct string-unstable loops (past the 256 exact runs): the local-grid
  // refinement against an independent sup of the product at several prefixes.
  std::vector<DelayLoop> loops;
  for (int j = 0; j < 600; ++j) loops.push_back({1.1 + 0.0005 * (j % 97), 0.5 + 0.0003 * (j % 89)});
  const auto amp = leader_amplification(loops);
  for (std::size_t i : {255u, 300u, 450u, 599u}) {
    const std::vector<DelayLoop> prefix(loops.begin(), loops.begin() + static_cast<long>(i) + 1);
    const double sup = product_sup(prefix, 0.05, 5.0);
    EXPECT_NEAR(amp[i].gain, sup, 1e-9 * sup) << i;
  }
}

TEST(StringStability, RepeatedVehiclesCostOneTerm) {
  // 200000 identical string-unstable followers: the product is |H|^N, whose sup
  // is peak_gain^N at the single loop's peak frequency (log-gain comparison).
  const DelayLoop l{1.2, 0.5};
  const std::vector<DelayLoop> loops(200000, l);
  const auto amp = leader_amplification(loops);
  const GainPeak one = peak_gain(l);
  for (std::size_t i : {0u, 9u, 999u}) {
    const double n = static_cast<double>(i + 1);
    EXPECT_NEAR(std::log(amp[i].gain), n * std::log(one.gain), 1e-9 * n * std::log(one.gain)) << i;
    EXPECT_NEAR(amp[i].frequency, one.frequency, 1e-6 * one.frequency) << i;
  }
}
