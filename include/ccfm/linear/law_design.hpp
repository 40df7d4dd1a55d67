#pragma once
// Which values of one parameter to choose, for any law: one follower's
// verdicts (law_analysis.hpp) as one of its keys varies over a range, the
// others fixed. The range is scanned at 121 points (geometric when it spans
// more than a decade from a positive start) and each change of a verdict
// between neighbours is refined by bisection to 1e-9 of the range; the value
// with the fastest convergence is refined by golden section. Verdicts that
// change and change back between two neighbours (a window narrower than the
// grid's spacing) are not seen.
#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "ccfm/model/platoon.hpp"

namespace ccfm {

struct ParameterDesign {
  std::string key, unit;  // the law's key ("tau": the reaction delay, s)
  std::size_t vehicle = 0;
  double value = 0;  // its value in the platoon
  double from = 0, to = 0;
  /// The sub-intervals of [from, to] where each verdict holds.
  std::vector<std::pair<double, double>> locally_stable, non_oscillatory, string_stable;
  /// The value with the largest convergence rate among the stable ones, and that rate (1/s).
  std::optional<double> fastest, fastest_rate;
};

/// The parameter's default range: [value / 4, 4 value] within its table's
/// range ([0, 1] s for a zero delay, [0, 1] for another zero value).
std::pair<double, double> default_design_range(const Platoon& p, std::size_t vehicle, const std::string& key);

/// Vehicle `vehicle` (1-based) of a platoon under a law other than GHR, at the
/// steady flow at U, as `key` (one of its law's keys, or "tau") runs over
/// [from, to]. ValidationError naming the key when it is not one, or when the
/// range leaves the key's allowed range.
ParameterDesign design_parameter(const Platoon& p, std::size_t vehicle, const std::string& key, double U, double from,
                                 double to);

}  // namespace ccfm
