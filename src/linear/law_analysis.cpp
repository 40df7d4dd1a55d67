#include "ccfm/linear/law_analysis.hpp"

namespace ccfm {

namespace {
bool same_loop(const FollowerLoop& a, const FollowerLoop& b) {
  return a.d.s == b.d.s && a.d.v == b.d.v && a.d.dv == b.d.dv && a.d.v_now == b.d.v_now && a.tau == b.tau &&
         a.lag == b.lag;
}
}  // namespace

PlatoonLawLinear analyze_law_linear(const Platoon& platoon, double U) {
  PlatoonLawLinear out;
  out.law = platoon.law_name();
  out.speed = U;
  const std::vector<FollowerLoop> loops = follower_loops(platoon, U);
  out.vehicles.reserve(loops.size());
  out.locally_stable = out.non_oscillatory = out.string_stable = true;
  for (std::size_t i = 1; i <= loops.size(); ++i) {
    const FollowerLoop& loop = loops[i - 1];
    VehicleLawLinear v;
    v.index = i;
    v.equilibrium_spacing = platoon.equilibrium_spacing(i, U);
    v.tau = loop.tau;
    v.actuator_lag = loop.lag;
    v.partials = loop.d;
    // A `count` run repeats one loop: its spectrum and frequency scan once.
    v.loop = i > 1 && same_loop(loop, loops[i - 2]) ? out.vehicles.back().loop : analyze_loop(loop);
    out.locally_stable = out.locally_stable && v.loop.locally_stable;
    out.non_oscillatory = out.non_oscillatory && v.loop.non_oscillatory;
    out.string_stable = out.string_stable && v.loop.string_stable;
    if (i == 1 || v.loop.convergence_rate < out.convergence_rate) {
      out.convergence_rate = v.loop.convergence_rate;
      out.slowest_vehicle = i;
    }
    out.vehicles.push_back(std::move(v));
  }
  return out;
}

}  // namespace ccfm
