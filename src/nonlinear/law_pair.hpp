#pragma once
// Private to the nonlinear layer: a follower of any law behind a predecessor
// steady at U, as a delay equation in its deviations from the law's
// equilibrium (the normal form's and the periodic orbits' system).
#include "ccfm/model/law.hpp"
#include "ccfm/numerics/dde_system.hpp"
#include "sim/actuator_lag.hpp"

namespace ccfm::detail {

// (v, y) of a follower behind a steady predecessor: v' = -a, y' = v, with
// a = kappa f(s* + y(t - tau), U - v(t - tau), v(t - tau), U - v(t)), through the lag.
template <Law L>
DdeSystem law_pair_system(const L& law, const typename L::Params& p, double kappa, double spacing, double U, double tau,
                          double lag) {
  DdeSystem s;
  s.n = 2;
  s.delays = {0.0, tau};
  s.equilibrium = {0.0, 0.0};
  s.rhs = [=](const std::vector<std::vector<Dual3>>& x, std::vector<Dual3>& out) {
    const Dual3 &vd = x[1][0], &yd = x[1][1];
    const LawInputs<Dual3> in{Dual3(spacing) + yd, Dual3(U) - vd, vd, Dual3(U) - x[0][0]};
    out[0] = Dual3(-kappa) * law.acceleration(p, in);
    out[1] = x[0][0];
  };
  return detail::with_actuator_lag(std::move(s), lag, 0);
}

// A follower behind a predecessor whose speed is a given periodic input: states
// [du, du', v, y (, a)] with du = u_p - U and du' its rate the inputs (their
// equations unused: periodic_orbit.hpp's forced_response), then the follower's
// relative speed v = u_p - u, spacing deviation y and, with a lag T, its
// acceleration: v' = du' - a, y' = v, a = kappa f(s* + y(t - tau),
// U + du(t - tau) - v(t - tau), v(t - tau), U + du - v) (T a' = that - a with a lag).
template <Law L>
DdeSystem law_forced_system(const L& law, const typename L::Params& p, double kappa, double spacing, double U,
                            double tau, double lag) {
  DdeSystem s;
  s.n = lag > 0 ? 5 : 4;
  s.delays = {0.0, tau};
  s.equilibrium.assign(s.n, 0.0);
  s.rhs = [=](const std::vector<std::vector<Dual3>>& x, std::vector<Dual3>& out) {
    const LawInputs<Dual3> in{Dual3(spacing) + x[1][3], Dual3(U) + x[1][0] - x[1][2], x[1][2],
                              Dual3(U) + x[0][0] - x[0][2]};
    const Dual3 command = Dual3(kappa) * law.acceleration(p, in);
    out[0] = out[1] = Dual3(0.0);
    if (lag > 0) {
      out[2] = x[0][1] - x[0][4];
      out[4] = (command - x[0][4]) * Dual3(1.0 / lag);
    } else {
      out[2] = x[0][1] - command;
    }
    out[3] = x[0][2];
  };
  return s;
}

}  // namespace ccfm::detail
