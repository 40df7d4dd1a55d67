#include "ccfm/sim/equilibrium.hpp"

#include <cmath>

#include "ccfm/sim/simulate.hpp"

namespace ccfm {

std::optional<double> headway_from_potential(double l, double g) {
  const double h = l == 1.0 ? std::exp(g) : std::pow((1.0 - l) * g, 1.0 / (1.0 - l));
  if (!std::isfinite(h) || !(h > 0)) return std::nullopt;
  return h;
}

std::vector<InvariantStart> invariant_starts(const SimulationCase& s) {
  const Platoon& p = s.platoon;
  const InitialState init = initial_state(s);
  std::vector<InvariantStart> out;
  out.reserve(p.size());
  for (std::size_t i = 1; i <= p.size(); ++i) {
    // The history is linear, so the headway at -tau_i follows from the relative speed.
    out.push_back({init.headway[i - 1] - (init.speed[i - 1] - init.speed[i]) * p.follower(i).tau, init.speed[i]});
  }
  return out;
}

std::optional<double> settled_spacing(double l, double kappa_alpha, const InvariantStart& start, double V) {
  if (!(start.delayed_headway > 0)) return std::nullopt;
  // Exact at the start speed: G^-1(G(h)) would round.
  if (V == start.speed) return start.delayed_headway;
  return headway_from_potential(l, headway_potential(l, start.delayed_headway) + (V - start.speed) / kappa_alpha);
}

std::vector<std::optional<double>> invariant_final_headways(const SimulationCase& s) {
  const Platoon& p = s.platoon;
  std::vector<std::optional<double>> out(p.size());
  if (p.m() != 0.0 || p.other_law()) return out;  // the invariant is GHR's with m = 0
  const double U = s.leader.final_speed();
  const std::vector<InvariantStart> starts = invariant_starts(s);
  for (std::size_t i = 1; i <= p.size(); ++i)
    out[i - 1] = settled_spacing(p.l(), p.kappa() * p.follower(i).alpha, starts[i - 1], U);
  return out;
}

}  // namespace ccfm
