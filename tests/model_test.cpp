// The right-hand side and the linear analysis provably agree: the Jacobian of
// the vehicle law, taken exactly by evaluating it on dual numbers at the
// equilibrium, is the gain kappa beta* that the linear analysis uses.
#include <gtest/gtest.h>

#include <cmath>

#include "ccfm/core/dual.hpp"
#include "ccfm/linear/linear.hpp"
#include "ccfm/model/laws/ghr_kernel.hpp"
#include "ccfm/sim/equilibrium.hpp"

using namespace ccfm;

TEST(Model, DualJacobianAtEquilibriumIsKappaBetaStar) {
  struct Case {
    double m, l, kappa, alpha, tau, b, U;
  };
  for (const Case c : {Case{2, 1, 1, 0.7, 0.3, 20, 10}, Case{0, 0, 1.3, 1.1, 0.5, 25, 12},
                       Case{-0.7, 1.6, 0.9, 3.0, 0.2, 7.5, 4.2}, Case{1.5, 2.2, 2.0, 0.05, 1.0, 50, 31}}) {
    const Platoon p(c.m, c.l, c.kappa, {Vehicle(c.alpha, c.tau, c.b)});
    const VehicleLinear v = analyze_linear(p, c.U).vehicles[0];
    // Directions: e1 = the leader's speed, e2 = own speed, e3 = own position.
    const Dual3 u_lead = Dual3::variable(c.U, 1, 0, 0), u_self = Dual3::variable(c.U, 0, 1, 0);
    const Dual3 x_self = Dual3::variable(-c.b, 0, 0, 1), x_lead(0.0);
    const Dual3 a = ccfm_acceleration(c.kappa * c.alpha, Power(c.m), Power(c.l), u_self, u_lead, x_self, x_lead);
    const double tol = 1e-13 * v.gain;                     // a few roundings of the same products
    EXPECT_NEAR(a.value(), 0.0, 1e-15) << c.m;             // an equilibrium
    EXPECT_NEAR(a[1], v.gain, tol) << c.m << " " << c.l;   // d a / d u_lead
    EXPECT_NEAR(a[2], -v.gain, tol) << c.m << " " << c.l;  // d a / d u_self
    EXPECT_NEAR(a[4], 0.0, tol) << c.m << " " << c.l;      // the spacing enters only with the speed difference
    // And the second-order term the normal form uses, d2 a / (d u_lead d x_self) = l kappa beta* / b.
    EXPECT_NEAR(a[5], c.l * v.gain / c.b, 1e-13 * std::max(1.0, v.gain)) << c.m << " " << c.l;
  }
}

// The m = 0 invariant's headway term: its derivative (exact, on dual numbers)
// is the law's headway factor h^-l, and headway_from_potential inverts it.
TEST(Model, HeadwayPotentialIsTheIntegralOfTheHeadwayFactorAndInverts) {
  for (double l : {0.0, 0.5, 1.0, 1.5, 2.0, 2.7}) {
    for (double h : {0.5, 3.0, 20.0, 140.0}) {
      const Dual3 g = headway_potential(l, Dual3::variable(h, 1, 0, 0));
      EXPECT_NEAR(g[1], std::pow(h, -l), 1e-14 * std::pow(h, -l)) << l << " " << h;
      const auto back = headway_from_potential(l, g.value());
      ASSERT_TRUE(back) << l << " " << h;
      EXPECT_NEAR(*back, h, 1e-12 * h) << l << " " << h;
    }
  }
  // For l > 1, G < 0 on (0, inf): a value >= 0 has no headway.
  EXPECT_FALSE(headway_from_potential(2.0, 0.1));
}
