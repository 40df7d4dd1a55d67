#pragma once
// Where the platoon settles on the continuum of equilibria (every spacing with
// equal speeds is one). For m = 0 it follows exactly from an invariant: with
// G'(h) = h^-l, a_i = kappa alpha_i d/dt G(h_i(t - tau_i)), so
//   u_i(t) - kappa alpha_i G(h_i(t - tau_i)) = u_i(0) - kappa alpha_i G(h_i(-tau_i))
// for all t >= 0; whenever the platoon moves together at a speed V,
//   h_i(V) = G^-1( G(h_i(-tau_i)) + (V - u_i(0)) / (kappa alpha_i) ),
// the same for every leader profile that brings it there. For m != 0 there is no
// such invariant (u_i(t - tau)^m is not u_i(t)^m): the spacings depend on the
// transient and only a simulation tells them.
#include <optional>
#include <vector>

#include "ccfm/model/laws/ghr_kernel.hpp"
#include "ccfm/sim/simulate.hpp"

namespace ccfm {

/// The inverse of headway_potential (model.hpp): the headway h > 0 with G(h) = g,
/// nullopt where no positive headway has that value.
std::optional<double> headway_from_potential(double l, double g);

/// Where follower i starts on its invariant: the headway at -tau_i (m) and the
/// speed at t = 0 (m/s), from the scenario's initial history.
struct InvariantStart {
  double delayed_headway;
  double speed;
};
std::vector<InvariantStart> invariant_starts(const SimulationCase& s);

/// For m = 0: the spacing (m) a follower with gain kappa*alpha settles to when the
/// platoon moves at V (m/s); its start's headway exactly when V is its start speed.
/// nullopt where the invariant leaves no positive spacing (it cannot be at rest
/// relative to its leader at V: too slow collides, too fast for l > 1 opens without bound).
std::optional<double> settled_spacing(double l, double kappa_alpha, const InvariantStart& start, double V);

/// For m = 0: each follower's final headway (m) if the run settles, from the
/// scenario's initial history; nullopt for every follower when m != 0, or for one
/// whose invariant has no headway (G^-1 undefined: the platoon cannot settle).
std::vector<std::optional<double>> invariant_final_headways(const SimulationCase& s);

}  // namespace ccfm
