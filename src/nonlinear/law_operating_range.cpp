// The operating range under a law other than GHR (operating_range.hpp): the
// verdicts at the steady flows the leader's profile passes through, each
// follower at its law's own spacing s*(v). A law's partials depend on the
// speed in no monotone way (IDM's string stability can hold at one end of a
// range and fail at the other), so the range is searched on a grid.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "ccfm/core/error.hpp"
#include "ccfm/linear/law_linearisation.hpp"
#include "ccfm/nonlinear/operating_range.hpp"

namespace ccfm {

OperatingRange analyze_law_operating_range(const SimulationCase& s, std::size_t speeds) {
  const Platoon& p = s.platoon;
  if (!p.other_law()) throw std::logic_error("analyze_law_operating_range: a GHR platoon (analyze_operating_range)");
  OperatingRange r;
  r.basis = SpacingBasis::Law;
  const auto [lo, hi] = s.leader.speed_range();
  const double U = s.leader.final_speed();
  r.min_speed = lo;
  r.max_speed = hi;
  const std::size_t K = lo == hi ? 1 : std::max<std::size_t>(2, speeds);
  r.transient = leaves_equilibrium(s);
  for (std::size_t i = 1; i <= p.size() && !r.transient; ++i) {
    const EquilibriumSpacing e = p.equilibrium(i, U);
    r.transient = e.kind != EquilibriumSpacing::Kind::Spacing || e.spacing != p.follower(i).headway;
  }
  r.locally_stable = r.non_oscillatory = r.string_stable = true;
  r.worst_beta_tau = std::numeric_limits<double>::quiet_NaN();  // GHR's closed-form quantity
  double worst = -std::numeric_limits<double>::infinity();
  std::string missing;
  for (std::size_t k = 0; k < K; ++k) {
    // Both ends exactly, U among the points when it is an end (it usually is).
    const double v = K == 1       ? lo
                     : k + 1 == K ? hi
                                  : lo + (hi - lo) * static_cast<double>(k) / static_cast<double>(K - 1);
    std::vector<FollowerLoop> loops;
    try {
      loops = follower_loops(p, v);
    } catch (const ValidationError& e) {
      // No steady flow at v for some follower: nothing holds there.
      r.locally_stable = r.non_oscillatory = r.string_stable = false;
      if (missing.empty()) missing = e.what();
      if (worst < std::numeric_limits<double>::infinity()) {
        worst = std::numeric_limits<double>::infinity();
        r.worst_speed = v;
        r.spacing_at_worst.clear();
        r.worst_spacing = std::numeric_limits<double>::quiet_NaN();
        r.critical_vehicle = 0;
      }
      continue;
    }
    LoopAnalysis a;
    for (std::size_t i = 0; i < loops.size(); ++i) {
      // Runs of identical followers (a `count` table) are judged once per speed.
      if (i == 0 || !same_dynamics(loops[i], loops[i - 1])) a = analyze_loop(loops[i]);
      r.locally_stable = r.locally_stable && a.locally_stable;
      r.non_oscillatory = r.non_oscillatory && a.non_oscillatory;
      r.string_stable = r.string_stable && a.string_stable;
      if (a.rightmost_root.real() > worst) {
        worst = a.rightmost_root.real();
        r.worst_speed = v;
        r.critical_vehicle = i + 1;
        r.spacing_at_worst.clear();
        for (const FollowerLoop& l : loops) r.spacing_at_worst.push_back(l.spacing);
        r.worst_spacing = loops[i].spacing;
      }
    }
  }
  r.worst_rule = K == 1 ? std::string("the leader's one speed")
                        : "the slowest loop (the largest real part of a rightmost root) on a grid of " +
                              std::to_string(K) + " speeds over the profile's range, both ends included";
  const bool all_hold = r.locally_stable && r.non_oscillatory && r.string_stable;
  r.needs_simulation = r.transient && !all_hold;
  r.note =
      "each follower at its law's equilibrium spacing s*(v) at every speed v the leader's profile visits "
      "(quasi-steady: a profile that changes faster than the loops settle is a simulation's question)";
  if (!missing.empty())
    r.note += "; " + missing;
  else if (r.needs_simulation)
    r.note += "; a verdict fails on the way, and whether a headway reaches zero is a simulation's question";
  return r;
}

}  // namespace ccfm
