#include "ccfm/linear/law_analysis.hpp"

#include <algorithm>
#include <cmath>

#include "ccfm/linear/law_critical.hpp"
#include "linear/golden_section.hpp"

namespace ccfm {

namespace {
// For each vehicle, sup_w sum_{j <= i} log|H_j(jw)| on a grid of 4096 log-spaced
// frequencies up to the largest W above which every |H_j| < 1, the prefix's
// largest sample refined by golden section on the prefix written as runs of
// equal loops (while it has at most 64 runs; beyond, the grid's parabolic
// vertex, whose error is O(spacing^3) = 4e-8 relative in w).
void leader_amplification(const std::vector<FollowerLoop>& loops, std::vector<VehicleLawLinear>& out) {
  double W = 0;
  for (const FollowerLoop& l : loops) W = std::max(W, unit_gain_bound(l.d));
  if (!(W > 0)) return;
  constexpr int kPoints = 4096;
  const double lo = std::log(1e-6 * W), hi = std::log(W), dl = (hi - lo) / (kPoints - 1);
  std::vector<double> grid(kPoints), sum(kPoints, 0.0);
  for (int k = 0; k < kPoints; ++k) grid[static_cast<std::size_t>(k)] = std::exp(lo + dl * k);
  const auto log_gain = [](const FollowerLoop& l, double w) { return log_speed_gain(l, w); };
  std::vector<std::pair<const FollowerLoop*, double>> runs;  // the prefix: each run's loop and length
  bool policies = true;  // every loop so far has a spacing policy: |H(0)| = 1, the product's w -> 0 limit is 1
  std::vector<double> row(kPoints);  // log |H| of the latest distinct loop on the grid: a `count` run reuses it
  for (std::size_t i = 0; i < loops.size(); ++i) {
    if (!out[i].loop.locally_stable) return;
    policies = policies && !loops[i].neutral_spacing();
    if (!runs.empty() && same_dynamics(*runs.back().first, loops[i])) {
      runs.back().second += 1;
    } else {
      runs.push_back({&loops[i], 1.0});
      for (std::size_t k = 0; k < grid.size(); ++k) row[k] = log_gain(loops[i], grid[k]);
    }
    for (std::size_t k = 0; k < grid.size(); ++k) sum[k] += row[k];
    const auto k = static_cast<std::size_t>(std::max_element(sum.begin(), sum.end()) - sum.begin());
    double best = sum[k];
    if (k > 0 && k + 1 < grid.size()) {
      if (runs.size() <= 64) {
        const auto f = [&](double w) {
          double s = 0;
          for (const auto& [l, m] : runs) s += m * log_gain(*l, w);
          return s;
        };
        best = std::max(best, detail::golden_section_maximum(f, grid[k - 1], grid[k + 1]).second);
      } else {
        const double a = sum[k - 1], b = sum[k], c = sum[k + 1], den = a - 2 * b + c;
        if (den < 0) best = std::max(best, b - 0.125 * (c - a) * (c - a) / den);
      }
    }
    out[i].leader_amplification = std::exp(policies ? std::max(best, 0.0) : best);
  }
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
    v.equilibrium_spacing = loop.spacing;  // follower_loops found it
    v.tau = loop.tau;
    v.actuator_lag = loop.lag;
    v.partials = loop.d;
    if (i > 1 && same_dynamics(loop, loops[i - 2])) {
      // A `count` run repeats one loop: its spectrum, scans and crossings once.
      const VehicleLawLinear& prev = out.vehicles.back();
      v.loop = prev.loop;
      v.kappa_cr = prev.kappa_cr;
      v.tau_cr = prev.tau_cr;
      v.omega0 = prev.omega0;
    } else {
      v.loop = analyze_loop(loop);
      if (const auto c = critical_gain_scale(loop)) {
        v.kappa_cr = platoon.kappa() * c->value;
        v.omega0 = c->omega;
      }
      if (const auto t = critical_loop_delay(loop)) v.tau_cr = t->value;
    }
    out.locally_stable = out.locally_stable && v.loop.locally_stable;
    out.non_oscillatory = out.non_oscillatory && v.loop.non_oscillatory;
    out.string_stable = out.string_stable && v.loop.string_stable;
    if (i == 1 || v.loop.convergence_rate < out.convergence_rate) {
      out.convergence_rate = v.loop.convergence_rate;
      out.slowest_vehicle = i;
    }
    if (v.kappa_cr && (!out.critical_vehicle || *v.kappa_cr < *out.vehicles[*out.critical_vehicle - 1].kappa_cr))
      out.critical_vehicle = i;
    out.vehicles.push_back(std::move(v));
  }
  leader_amplification(loops, out.vehicles);
  return out;
}

}  // namespace ccfm
