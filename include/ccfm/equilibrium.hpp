#pragma once
// Where the platoon settles on the continuum of equilibria (every spacing with
// equal speeds is one). For m = 0 it follows exactly from an invariant: with
// G'(h) = h^-l, a_i = kappa alpha_i d/dt G(h_i(t - tau_i)), so
//   u_i(t) - kappa alpha_i G(h_i(t - tau_i)) = u_i(0) - kappa alpha_i G(h_i(-tau_i))
// for all t >= 0; once the speeds settle at the leader's final U,
//   h_i,final = G^-1( G(h_i(-tau_i)) + (U - u_i(0)) / (kappa alpha_i) ).
// For m != 0 there is no such invariant (the final headways depend on the transient).
#include <optional>
#include <vector>

#include "ccfm/model.hpp"
#include "ccfm/simulate.hpp"

namespace ccfm {

/// The inverse of headway_potential (model.hpp): the headway h > 0 with G(h) = g,
/// nullopt where no positive headway has that value.
std::optional<double> headway_from_potential(double l, double g);

/// For m = 0: each follower's final headway (m) if the run settles, from the
/// scenario's initial history; nullopt for every follower when m != 0, or for one
/// whose invariant has no headway (G^-1 undefined: the platoon cannot settle).
std::vector<std::optional<double>> invariant_final_headways(const SimulationCase& s);

}  // namespace ccfm
