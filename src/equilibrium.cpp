#include "ccfm/equilibrium.hpp"

#include <cmath>

#include "ccfm/simulate.hpp"

namespace ccfm {

std::optional<double> headway_from_potential(double l, double g) {
  const double h = l == 1.0 ? std::exp(g) : std::pow((1.0 - l) * g, 1.0 / (1.0 - l));
  if (!std::isfinite(h) || !(h > 0)) return std::nullopt;
  return h;
}

std::vector<std::optional<double>> invariant_final_headways(const SimulationCase& s) {
  const Platoon& p = s.platoon;
  std::vector<std::optional<double>> out(p.size());
  if (p.m() != 0.0) return out;
  const double l = p.l(), U = s.leader.final_speed();
  const InitialState init = initial_state(s);
  for (std::size_t i = 1; i <= p.size(); ++i) {
    const Vehicle& v = p.follower(i);
    // The history is linear, so the headway at -tau_i follows from the relative speed.
    const double h0 = init.position[i - 1] - init.position[i];
    const double h_delayed = h0 - (init.speed[i - 1] - init.speed[i]) * v.tau;
    if (!(h_delayed > 0)) continue;
    out[i - 1] =
        headway_from_potential(l, headway_potential(l, h_delayed) + (U - init.speed[i]) / (p.kappa() * v.alpha));
  }
  return out;
}

}  // namespace ccfm
