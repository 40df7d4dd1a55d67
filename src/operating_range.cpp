#include "ccfm/operating_range.hpp"

#include <limits>

#include "ccfm/linear.hpp"

namespace ccfm {

OperatingRange analyze_operating_range(const Platoon& platoon, const LeaderProfile& leader,
                                       const PlatoonLinear* at_final,
                                       const std::function<void(std::size_t, std::size_t)>& progress) {
  OperatingRange r;
  const auto [lo, hi] = leader.speed_range();
  r.min_speed = lo;
  r.max_speed = hi;
  const double m = platoon.m();
  if (m > 0) {
    r.worst_speed = hi;
    r.worst_rule = "m > 0: beta* grows with the speed, so the highest speed is the worst";
  } else if (m < 0) {
    r.worst_speed = lo;
    r.worst_rule = "m < 0: beta* falls with the speed, so the lowest speed is the worst";
  } else {
    r.worst_speed = leader.final_speed();
    r.worst_rule = "m = 0: beta* does not depend on the speed";
  }
  if (m < 0 && r.worst_speed <= 0.0) {
    // u^m is infinite at rest: nothing holds there.
    r.worst_beta_tau = std::numeric_limits<double>::infinity();
    r.critical_vehicle = 1;
    return r;
  }
  const bool reuse = at_final && r.worst_speed == leader.final_speed();
  const PlatoonLinear computed = reuse ? PlatoonLinear{} : analyze_linear(platoon, r.worst_speed, progress);
  const PlatoonLinear& lin = reuse ? *at_final : computed;
  r.locally_stable = lin.locally_stable;
  r.non_oscillatory = lin.non_oscillatory;
  r.string_stable = lin.string_stable;
  r.critical_vehicle = lin.critical_vehicle;
  r.worst_beta_tau = lin.vehicles[lin.critical_vehicle - 1].beta_tau;
  return r;
}

}  // namespace ccfm
