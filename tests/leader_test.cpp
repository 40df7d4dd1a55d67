// Leader profiles: position is the integral of speed, acceleration its
// derivative (checked numerically, independently of the closed forms).
#include "ccfm/model/leader.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "ccfm/core/error.hpp"

using namespace ccfm;

namespace {
std::vector<LeaderProfile> profiles() {
  return {LeaderProfile(ConstantSpeed{10}),        LeaderProfile(ExponentialApproach{10, 10}),
          LeaderProfile(SpeedStep{10, 5, 2}),      LeaderProfile(SpeedDip{10, 3, 1, 4}),
          LeaderProfile(SineSpeed{10, 0.5, 31.4}), LeaderProfile(SpeedTable{{-1, 0.5, 3, 6}, {4, 6, 12, 10}, ""})};
}
}  // namespace

TEST(Leader, PositionIsTheIntegralOfSpeed) {
  for (const auto& p : profiles()) {
    EXPECT_NEAR(p.position(0.0), 0.0, 1e-12) << p.name();
    // Composite Simpson on a fine grid; error ~ h^4 except across jumps (step).
    // A jump (the step profile's) inside one panel costs up to h * jump; a kink
    // (the table's) ~ h^2 * slope change; smooth profiles ~ h^4.
    double x = 0.0;
    const double h = 1e-4;
    for (int k = 0; k < 80000; ++k) {
      const double t = k * h;
      x += h / 6 * (p.speed(t) + 4 * p.speed(t + h / 2) + p.speed(t + h));
    }
    const double tol = p.name() == "step" ? 5.0 * h : 1e-7;
    EXPECT_NEAR(p.position(8.0), x, tol) << p.name();
  }
}

TEST(Leader, AccelerationIsTheDerivativeOfSpeed) {
  for (const auto& p : profiles())
    for (double t : {0.3, 1.7, 2.9, 4.4, 7.0}) {
      const double h = 1e-6;
      const double fd = (p.speed(t + h) - p.speed(t - h)) / (2 * h);
      if (std::abs(fd) > 1e3) continue;  // across a jump of the step profile
      EXPECT_NEAR(p.acceleration(t), fd, 1e-5 * (1 + std::abs(fd))) << p.name() << " t=" << t;
    }
}

TEST(Leader, FinalAndInitialSpeeds) {
  EXPECT_EQ(LeaderProfile(ExponentialApproach{10, 10}).initial_speed(), 0.0);
  EXPECT_EQ(LeaderProfile(ExponentialApproach{10, 10}).final_speed(), 10.0);
  EXPECT_EQ(LeaderProfile(SpeedStep{10, 5, 2}).initial_speed(), 5.0);
  EXPECT_EQ(LeaderProfile(SpeedTable{{0, 1}, {3, 7}, ""}).final_speed(), 7.0);
}

TEST(Leader, RejectsBadParameters) {
  EXPECT_THROW(LeaderProfile(ConstantSpeed{0}), ValidationError);
  EXPECT_THROW(LeaderProfile(ExponentialApproach{10, -1}), ValidationError);
  EXPECT_THROW(LeaderProfile(SineSpeed{10, 11, 5}), ValidationError);            // would go negative
  EXPECT_THROW(LeaderProfile(SpeedTable{{0, 0}, {1, 2}, ""}), ValidationError);  // times not increasing
  EXPECT_THROW(LeaderProfile(SpeedTable{{1, 2}, {1, 2}, ""}), ValidationError);  // starts after 0
}
