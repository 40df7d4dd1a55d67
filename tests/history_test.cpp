// The delayed-state store: its interpolant is exact where cubic Hermite must
// be, a repeated time is a jump read from its later row, and the ring buffer
// keeps what lookups need while its memory stays bounded.
#include "ccfm/sim/history.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "ccfm/core/hermite.hpp"

using namespace ccfm;

namespace {
// x = 1 + 2t - 0.5t^2 + 0.25t^3 (per column j, scaled by j + 1): u = x', a = u'.
double X(double t, int j) { return (j + 1) * (1 + 2 * t - 0.5 * t * t + 0.25 * t * t * t); }
double U(double t, int j) { return (j + 1) * (2 - t + 0.75 * t * t); }
double A(double t, int j) { return (j + 1) * (-1 + 1.5 * t); }

void push_at(History& h, double t) {
  double x[2], u[2], a[2];
  for (int j = 0; j < 2; ++j) x[j] = X(t, j), u[j] = U(t, j), a[j] = A(t, j);
  h.push(t, x, u, a);
}
}  // namespace

TEST(History, CubicHermiteIsExactForACubicAndItsDerivative) {
  History h(2);
  for (double t : {0.0, 0.3, 0.5, 1.1, 1.2}) push_at(h, t);  // uneven spacing on purpose
  const History::Base b = h.base();
  for (double s : {0.0, 0.05, 0.25, 0.4, 0.8, 1.15, 1.2}) {
    const History::Span sp = h.locate(s);
    for (int j = 0; j < 2; ++j) {
      // Cubic Hermite reproduces cubics: only rounding is left (a few ulps of values ~5).
      EXPECT_NEAR(sp.x(b, static_cast<std::size_t>(j)), X(s, j), 1e-13) << s;
      EXPECT_NEAR(sp.u(b, static_cast<std::size_t>(j)), U(s, j), 1e-13) << s;
    }
  }
}

TEST(History, MidpointsAreStoredAndReadAsSuch) {
  History h(2);
  for (int k = 0; k <= 4; ++k) push_at(h, 0.25 * k);
  const History::Span sp = h.locate(0.375);
  EXPECT_EQ(sp.at, History::Span::At::Midpoint);
  EXPECT_NEAR(sp.x(h.base(), 1), X(0.375, 1), 1e-13);
  EXPECT_EQ(h.locate(0.5).at, History::Span::At::Row);
  // The same weights as the helper's at theta = 1/2.
  const HermiteWeights w = hermite_weights(0.5, 0.25);
  EXPECT_DOUBLE_EQ(w.w00, 0.5);
  EXPECT_DOUBLE_EQ(w.w10, 0.25 / 8);
  EXPECT_DOUBLE_EQ(w.w01, 0.5);
  EXPECT_DOUBLE_EQ(w.w11, -0.25 / 8);
}

TEST(History, ARepeatedTimeIsAJumpReadFromTheLaterRow) {
  History h(1);
  double x = 0, u = 1, a0 = 0, a1 = 5;
  h.push(0.0, &x, &u, &a0);
  h.push(1.0, &x, &u, &a0);
  h.push(1.0, &x, &u, &a1);  // the acceleration jumps at t = 1
  x = 1;
  h.push(2.0, &x, &u, &a1);
  const History::Span sp = h.locate(1.0);
  EXPECT_EQ(sp.at, History::Span::At::Row);
  EXPECT_EQ(h.base().a[sp.lo], 5.0);
  double y = -1;
  EXPECT_THROW(h.push(1.5, &y, &y, &y), std::logic_error);  // time went backwards
}

TEST(History, DroppingKeepsWhatLookupsNeedAndBoundsTheMemory) {
  History h(2);
  const double dt = 0.01, tau = 0.5;
  for (int k = 0; k <= 5000; ++k) {
    const double t = k * dt;
    push_at(h, t);
    h.drop_before(t - tau);
    // A lookup a delay back is still bracketed by stored rows.
    if (t >= tau) {
      EXPECT_LE(h.time(0), t - tau + 1e-12);
      EXPECT_NEAR(h.locate(t - tau).x(h.base(), 0), X(t - tau, 0), 1e-9 * std::abs(X(t - tau, 0)));
    }
  }
  EXPECT_LE(h.peak_size(), static_cast<std::size_t>(tau / dt) + 3);
}

// The hinted search finds the binary search's row wherever the hint is left,
// through pushes, drops, repeated times (derivative jumps) and growth.
TEST(History, HintedLocateEqualsTheBinarySearch) {
  History h(2, false, 4);
  const double z[2] = {0, 0};
  std::size_t hint = 0, far_hint = 0;
  double t = 0;
  for (int k = 0; k < 400; ++k) {
    double x[2] = {t, 2 * t}, u[2] = {1, 2}, a[2] = {0, 0};
    h.push(t, x, u, a);
    if (k % 37 == 5) h.push(t, x, u, z);  // a repeated time: the later row is read
    t += 0.01 + 0.005 * (k % 3);
    if (k % 5 == 0) h.drop_before(t - 0.3);
    for (double back : {0.3, 0.2, 0.05, 0.0}) {
      const double s = std::max(h.time(0), h.time(h.size() - 1) - back);
      const History::Span a1 = h.locate(s), a2 = h.locate(s, hint);
      EXPECT_EQ(a1.lo, a2.lo);
      EXPECT_EQ(a1.hi, a2.hi);
      EXPECT_EQ(a1.w01, a2.w01);
      EXPECT_EQ(static_cast<int>(a1.at), static_cast<int>(a2.at));
    }
    const History::Span b = h.locate(h.time(0), far_hint);  // a hint far ahead, searched backwards
    EXPECT_EQ(b.lo, h.locate(h.time(0)).lo);
    far_hint = 1000000;
  }
}

// On a fixed grid the Span of a delayed time comes from the integers (j, c,
// tau/H): it must be the interpolant at that time (a cubic reproduced to
// rounding, as from the times), and one Span for every step of a stretch.
TEST(History, GridSpansInterpolateAtTheDelayedTimeAndRepeatAlongTheGrid) {
  const double H = 0.05;
  History h(2);
  for (int k = 0; k <= 400; ++k) push_at(h, static_cast<double>(k) * H);
  const History::Base b = h.base();
  for (double tau : {0.3 + 1e-3, 0.4487989505128276, 1.234, 0.05 * 7}) {
    for (double c : {0.5, 1.0}) {
      History::Span first{};
      for (long long k = 100; k < 400; k += 37) {
        const double t = static_cast<double>(k) * H, s = t + c * H - tau;
        std::size_t hint = 0;
        const History::Span sp = h.locate(s, hint, {H, k, c, tau / H});
        const std::size_t r = hint;  // nothing dropped: the row's index
        for (int j = 0; j < 2; ++j)
          EXPECT_NEAR(sp.x(b, static_cast<std::size_t>(j)), X(s, j), 1e-11 * std::abs(X(s, j))) << tau << " " << k;
        EXPECT_EQ(History::grid_index(h.time(r), H), static_cast<long long>(r));
        if (k == 100) first = sp;
        // The same weights at every step (the kind too); only the rows move.
        EXPECT_EQ(sp.at, first.at);
        EXPECT_EQ(sp.w00, first.w00);
        EXPECT_EQ(sp.w11, first.w11);
      }
    }
  }
  // Off the grid (a time that is not k H, a negative one) there is no index.
  EXPECT_EQ(History::grid_index(0.123, H), -1);
  EXPECT_EQ(History::grid_index(-0.05, H), -1);
  EXPECT_EQ(History::grid_index(3 * H, H), 3);
}
