#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <utility>
#include <variant>

#include "ccfm/core/error.hpp"
#include "ccfm/model/platoon.hpp"
#include "ccfm/model/road.hpp"

namespace ccfm {

namespace {

// Runs of consecutive cars with the same parameters (a `count`): (first car, length).
std::vector<std::pair<std::size_t, double>> parameter_runs(const Platoon& p) {
  std::vector<std::pair<std::size_t, double>> runs;
  std::visit(
      [&](const auto& lf) {
        for (std::size_t j = 0; j < lf.params.size(); ++j)
          if (j > 0 && std::memcmp(&lf.params[j], &lf.params[j - 1], sizeof lf.params[j]) == 0)
            runs.back().second += 1;
          else
            runs.push_back({j + 1, 1.0});
      },
      *p.other_law());
  return runs;
}

// The sum of the cars' equilibrium spacings at speed U, a run's once; +inf where
// some car has none (past OVM's V(inf), s* grows without bound as U approaches it).
double total_spacing(const Platoon& p, const std::vector<std::pair<std::size_t, double>>& runs, double U) {
  double sum = 0.0;
  for (const auto& [i, count] : runs) {
    const EquilibriumSpacing e = p.equilibrium(i, U);
    if (e.kind != EquilibriumSpacing::Kind::Spacing || !(e.spacing > 0)) return std::numeric_limits<double>::infinity();
    sum += count * e.spacing;
  }
  return sum;
}

}  // namespace

RingFlow ring_flow(const Platoon& p, double length, std::optional<double> speed) {
  const std::size_t N = p.size();
  if (!(length > 0) || !std::isfinite(length))
    throw ValidationError("road.length", format_number(length), "must be > 0");
  RingFlow f;
  if (!p.other_law()) {
    if (!speed)
      throw ValidationError("road.speed", "(missing)",
                            "is required on a ring under the GHR law: its equilibria are a continuum (any speed "
                            "at any spacing), so the ring's length does not fix the flow's speed");
    f.speed = *speed;
    f.spacing.assign(N, length / static_cast<double>(N));
    return f;
  }
  if (speed)
    throw ValidationError("road.speed", format_number(*speed),
                          "is GHR's only: under the " + p.law_name() +
                              " law the ring's length fixes the uniform flow's speed (the cars' equilibrium "
                              "spacings sum to it); leave it out");
  // The lowest U with total_spacing(U) = L: a bracket on a grid (0, then 400
  // speeds geometric from 1 mm/s to 100 m/s), then bisection to rounding.
  constexpr double kTop = 100.0;
  constexpr int kGrid = 400;
  const auto runs = parameter_runs(p);
  const auto total = [&](double U) { return total_spacing(p, runs, U); };
  double lo = 0.0, s_lo = total(0.0);
  if (s_lo > length && std::isfinite(s_lo))
    throw ValidationError("road.length", format_number(length),
                          "must be >= " + format_number(s_lo) + " m: the " + std::to_string(N) +
                              " cars' equilibrium spacings at rest sum to that, so the ring has no uniform flow");
  if (!std::isfinite(s_lo)) s_lo = 0.0;  // s*(0) = 0 (OVM): the flow's spacing grows from nothing
  double hi = -1.0;
  for (int k = 0; k <= kGrid; ++k) {
    const double U = 1e-3 * std::pow(kTop / 1e-3, static_cast<double>(k) / kGrid);
    if (total(U) >= length) {
      hi = U;
      break;
    }
    lo = U;
  }
  if (hi < 0)
    throw ValidationError("road.length", format_number(length),
                          "must be <= " + format_number(total(kTop)) + " m: the " + std::to_string(N) +
                              " cars' equilibrium spacings sum to less than the ring's length at every speed up to " +
                              format_number(kTop) + " m/s, so the ring has no uniform flow");
  for (int it = 0; it < 200 && hi - lo > 4 * std::numeric_limits<double>::epsilon() * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (total(mid) >= length ? hi : lo) = mid;
  }
  // The spacings at the bracket's lower end (finite there), scaled to sum to L
  // exactly: the residual is the bisection's, a few ulps.
  f.speed = lo;
  double sum = 0.0;
  for (std::size_t i = 1; i <= N; ++i) {
    const EquilibriumSpacing e = p.equilibrium(i, lo);
    f.spacing.push_back(e.kind == EquilibriumSpacing::Kind::Spacing && e.spacing > 0 ? e.spacing : 0.0);
    sum += f.spacing.back();
  }
  if (!(sum > 0)) throw ValidationError("road.length", format_number(length), "gives no uniform flow");
  for (double& s : f.spacing) s *= length / sum;
  return f;
}

}  // namespace ccfm
