#include "ccfm/linear/design.hpp"

#include <cmath>
#include <limits>
#include <numbers>

#include "ccfm/core/error.hpp"
#include "ccfm/core/ranges.hpp"
#include "ccfm/linear/linear.hpp"
#include "ccfm/model/platoon.hpp"

namespace ccfm {

SensitivityRanges design_sensitivity(const DesignQuery& q) {
  using namespace ranges;
  require_range("tau", q.tau, kTauMinPositive, false, kTauMax, false);
  require_range("speed", q.speed, kSpeedMin, false, kSpeedMax, false);
  // Reuse the model's own validation of m, l, kappa and headway.
  const Platoon p(q.m, q.l, q.kappa, {Vehicle(1.0, q.tau, q.headway, q.lag)});
  SensitivityRanges r{};
  if (q.lag == 0.0) {
    // alpha giving a product g tau = x.
    const double per_alpha = p.beta_star(1, q.speed) * q.kappa * q.tau;
    auto alpha_at = [&](double x) { return x / per_alpha; };
    r.non_oscillatory_max = alpha_at(threshold::kNonOscillatory);
    r.string_stable_max = alpha_at(threshold::kStringStable);
    r.stable_max = alpha_at(threshold::kHopf);
    r.fastest_alpha = r.non_oscillatory_max;
    r.fastest_rate = convergence_rate(DelayLoop{r.fastest_alpha * per_alpha / q.tau, q.tau});
    return r;
  }
  // alpha giving a gain g.
  const double per_alpha = p.beta_star(1, q.speed) * q.kappa;
  r.non_oscillatory_max = non_oscillatory_gain(q.tau, q.lag) / per_alpha;
  r.string_stable_max = string_stable_gain(q.tau, q.lag) / per_alpha;
  r.stable_max = critical_gain(q.tau, q.lag) / per_alpha;
  r.fastest_alpha = r.non_oscillatory_max;
  r.fastest_rate = convergence_rate(DelayLoop{r.fastest_alpha * per_alpha, q.tau, q.lag});
  return r;
}

}  // namespace ccfm
