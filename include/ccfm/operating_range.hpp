#pragma once
// The linear verdicts over the speeds the leader actually visits, not only at its
// final speed U: beta* = alpha U^m / b^l grows with the speed for m > 0 and falls
// for m < 0, so a platoon stable at U can be unstable while the leader is faster
// (m > 0) or slower (m < 0) on its way there. For m = 0 the speed does not matter.
#include <cstddef>
#include <functional>
#include <string>

#include "ccfm/leader.hpp"
#include "ccfm/linear.hpp"
#include "ccfm/platoon.hpp"

namespace ccfm {

struct OperatingRange {
  double min_speed = 0, max_speed = 0;  // m/s, over the leader's profile
  double worst_speed = 0;               // m/s: the end of the range with the largest beta*
  std::string worst_rule;               // why that end, in words
  // Each true only if it holds at every speed of the range (beta* is monotone in
  // the speed, so the worst end decides).
  bool locally_stable = false, non_oscillatory = false, string_stable = false;
  std::size_t critical_vehicle = 0;  // at the worst speed
  double worst_beta_tau = 0;         // its kappa beta* tau there (infinite at 0 m/s with m < 0)
};

/// `at_final`, the analysis at the final speed if already made, is reused when the
/// worst speed is the final one (m = 0, or a profile that ends at its extreme).
OperatingRange analyze_operating_range(const Platoon& platoon, const LeaderProfile& leader,
                                       const PlatoonLinear* at_final = nullptr,
                                       const std::function<void(std::size_t, std::size_t)>& progress = {});

}  // namespace ccfm
