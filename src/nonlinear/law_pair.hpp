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

}  // namespace ccfm::detail
