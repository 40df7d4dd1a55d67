#pragma once
// Private to the nonlinear layer: a ring road's uniform flow as a delay equation
// in the cars' deviations from it, with the ring's length held, which removes the
// neutral family of other lengths (the normal form's and the periodic orbits'
// system; docs/ring.md).
#include "ccfm/model/platoon.hpp"
#include "ccfm/model/road.hpp"
#include "ccfm/numerics/dde_system.hpp"

namespace ccfm::detail {

/// InputError unless the ring reduces to an isolated equilibrium: any law with a
/// spacing policy, or GHR with m = 0 and no lag, with two cars or more.
void require_reducible_ring(const Platoon& platoon);

/// The ring at kappa: under a law, the spacings y_1..y_{N-1} (y_N = -their sum),
/// then the speeds w_1..w_N, then each lagged car's acceleration; under GHR with
/// m = 0, the spacings alone (each car's v - kappa alpha G(s(t - tau)) conserved).
DdeSystem ring_system(const Platoon& platoon, const Road& road, double kappa);

}  // namespace ccfm::detail
