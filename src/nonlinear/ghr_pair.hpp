#pragma once
// Private to the nonlinear layer: GHR's follower behind a steady predecessor
// where its cycle is not tied to the continuum of equilibria, as a scalar delay
// equation (the normal form's and the periodic orbits' system). Each reaches
// the law's output through the follower's actuator lag when it has one
// (with_actuator_lag, actuator_lag.hpp).
#include <vector>

#include "ccfm/core/dual.hpp"
#include "ccfm/model/laws/ghr_kernel.hpp"
#include "ccfm/model/platoon.hpp"
#include "ccfm/numerics/dde_system.hpp"
#include "sim/actuator_lag.hpp"

namespace ccfm::detail {

// l = 0 (the RCCFM): the relative speed alone, v' = -kappa alpha (U - v(t-tau))^m v(t-tau).
inline DdeSystem speed_system(const Vehicle& v, double m, double kappa, double U) {
  DdeSystem s;
  s.n = 1;
  s.delays = {0.0, v.tau};
  s.equilibrium = {0.0};
  const double gain = kappa * v.alpha;
  const Power pm(m), pl(0.0);
  s.rhs = [=](const std::vector<std::vector<Dual3>>& x, std::vector<Dual3>& out) {
    const Dual3& vd = x[1][0];
    out[0] = -ccfm_acceleration<Dual3>(gain, pm, pl, Dual3(U) - vd, Dual3(U), Dual3(0.0), Dual3(1.0));
  };
  return detail::with_actuator_lag(std::move(s), v.actuator_lag, 0);
}

// m = 0: u_k = kappa alpha G(h(t - tau)) + const with G' = h^{-l}, so on each
// invariant level set the headway deviation z obeys z' = kappa alpha (G(b) - G(b + z(t - tau))).
// With lag T, T u' + u - kappa alpha G(h(t - tau)) is the invariant, and z' follows
// that right-hand side through the lag: z'' = (kappa alpha (G(b) - G(b + z(t - tau))) - z') / T.
inline DdeSystem headway_system(const Vehicle& v, double l, double kappa) {
  DdeSystem s;
  s.n = 1;
  s.delays = {0.0, v.tau};
  s.equilibrium = {0.0};
  const double gain = kappa * v.alpha, b = v.headway;
  s.rhs = [=](const std::vector<std::vector<Dual3>>& x, std::vector<Dual3>& out) {
    out[0] = Dual3(gain) * (headway_potential(l, Dual3(b)) - headway_potential(l, Dual3(b) + x[1][0]));
  };
  return detail::with_actuator_lag(std::move(s), v.actuator_lag, 0);
}

// The vehicles behind a GHR critical vehicle, each driven by its predecessor's
// periodic speed deviation du (forced_response: the inputs' equations unused),
// without lag. m = 0: on the invariant's level set through (b, U) its speed is
// U + kappa alpha (G(b + z(t - tau)) - G(b)), so with z its headway deviation,
// states [du, du', z] (du' unused): z' = du - kappa alpha (G(b + z(t - tau)) - G(b)).
inline DdeSystem forced_headway_system(const Vehicle& v, double l, double kappa) {
  DdeSystem s;
  s.n = 3;
  s.delays = {0.0, v.tau};
  s.equilibrium = {0.0, 0.0, 0.0};
  const double gain = kappa * v.alpha, b = v.headway;
  s.rhs = [=](const std::vector<std::vector<Dual3>>& x, std::vector<Dual3>& out) {
    out[0] = out[1] = Dual3(0.0);
    out[2] = x[0][0] - Dual3(gain) * (headway_potential(l, Dual3(b) + x[1][2]) - headway_potential(l, Dual3(b)));
  };
  return s;
}

// l = 0: states [du, du', v], v its relative speed: v' = du' - kappa alpha (U + du - v)^m v, all at t - tau.
inline DdeSystem forced_speed_system(const Vehicle& v, double m, double kappa, double U) {
  DdeSystem s;
  s.n = 3;
  s.delays = {0.0, v.tau};
  s.equilibrium = {0.0, 0.0, 0.0};
  const double gain = kappa * v.alpha;
  const Power pm(m), pl(0.0);
  s.rhs = [=](const std::vector<std::vector<Dual3>>& x, std::vector<Dual3>& out) {
    const Dual3 &du = x[1][0], &vd = x[1][2];
    out[0] = out[1] = Dual3(0.0);
    out[2] =
        x[0][1] - ccfm_acceleration<Dual3>(gain, pm, pl, Dual3(U) + du - vd, Dual3(U) + du, Dual3(0.0), Dual3(1.0));
  };
  return s;
}

}  // namespace ccfm::detail
