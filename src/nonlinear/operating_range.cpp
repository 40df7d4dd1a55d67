#include "ccfm/nonlinear/operating_range.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "ccfm/core/ranges.hpp"
#include "ccfm/linear/linear.hpp"
#include "ccfm/sim/equilibrium.hpp"

namespace ccfm {

std::string to_string(SpacingBasis b) {
  return b == SpacingBasis::Invariant ? "invariant" : b == SpacingBasis::Law ? "law" : "nominal";
}

Platoon at_spacings(const Platoon& p, const std::vector<double>& spacing) {
  std::vector<Vehicle> vs = p.followers();
  for (std::size_t i = 0; i < vs.size(); ++i) vs[i].headway = spacing[i];
  return Platoon(p.m(), p.l(), p.kappa(), std::move(vs));
}

namespace {

// m = 0: the spacings at V, or the first follower (1-based) that has none there.
std::vector<double> spacings_at(const Platoon& p, const std::vector<InvariantStart>& starts, double V,
                                std::size_t& missing) {
  std::vector<double> h(p.size());
  missing = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto s = settled_spacing(p.l(), p.kappa() * p.followers()[i].alpha, starts[i], V);
    if (!s) {
      missing = i + 1;
      return {};
    }
    h[i] = *s;
  }
  return h;
}

std::string fmt_num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", x);
  return buf;
}

}  // namespace

namespace {
bool leaves_equilibrium(const SimulationCase& s, const std::vector<InvariantStart>& starts) {
  const auto [lo, hi] = s.leader.speed_range();
  const double U = s.leader.final_speed();
  if (lo != hi || lo != U) return true;
  for (std::size_t i = 0; i < starts.size(); ++i)
    if (starts[i].speed != U || starts[i].delayed_headway != s.platoon.followers()[i].headway) return true;
  return false;
}
}  // namespace

bool leaves_equilibrium(const SimulationCase& s) { return leaves_equilibrium(s, invariant_starts(s)); }

OperatingRange analyze_operating_range(const SimulationCase& s, const OperatingRangeOptions& options) {
  const Platoon& p = s.platoon;
  p.require_ghr("the operating-range analysis");
  OperatingRange r;
  const auto [lo, hi] = s.leader.speed_range();
  const double U = s.leader.final_speed(), m = p.m();
  r.min_speed = lo;
  r.max_speed = hi;
  // The starts (the initial history, O(N)) only where they are read: for m = 0, and
  // to tell whether a platoon behind a constant leader starts off its equilibrium.
  const bool leader_moves = lo != hi || lo != U;
  const std::vector<InvariantStart> starts =
      m == 0 || !leader_moves ? invariant_starts(s) : std::vector<InvariantStart>{};
  r.transient = leaves_equilibrium(s, starts);

  std::vector<double> spacing;
  for (const Vehicle& v : p.followers()) spacing.push_back(v.headway);
  if (m == 0) {
    r.basis = SpacingBasis::Invariant;
    r.final_spacing = invariant_final_headways(s);
    // h(V) grows with V: an equilibrium is missing at the low end (the spacing would
    // close) or, for l > 1, at the high end (it would open without bound).
    std::vector<double> at_lo;
    for (double V : {lo, hi}) {
      std::size_t missing = 0;
      std::vector<double> h = spacings_at(p, starts, V, missing);
      if (V == lo) at_lo = std::move(h);
      if (missing) {
        r.worst_speed = V;
        r.worst_spacing = V == lo ? 0.0 : kInf;
        r.critical_vehicle = missing;
        r.worst_beta_tau = kInf;
        r.worst_rule =
            "m = 0: the invariant leaves vehicle " + std::to_string(missing) + " no spacing at " + fmt_num(V) + " m/s";
        const bool final = V == U;
        r.needs_simulation = !final;
        r.note = V == lo
                     ? "vehicle " + std::to_string(missing) + "'s spacing would close before the platoon moved at " +
                           fmt_num(V) + " m/s: " +
                           (final ? "it cannot settle behind the leader (a collision)"
                                  : "a collision if the leader stays that slow long enough; simulate the run")
                     : "vehicle " + std::to_string(missing) + "'s spacing would open without bound at " + fmt_num(V) +
                           " m/s (l > 1): it cannot keep up" + (final ? std::string() : "; simulate the run");
        return r;
      }
    }
    if (p.l() > 0) {
      r.worst_speed = lo;
      r.worst_rule =
          "m = 0: the spacing grows with the speed and beta* = alpha/h^l falls with it, so the lowest "
          "speed is the worst";
    } else {
      r.worst_speed = U;
      r.worst_rule = "m = 0, l = 0: beta* = alpha depends on neither the speed nor the spacing";
    }
    std::size_t missing = 0;
    spacing = r.worst_speed == lo ? std::move(at_lo) : spacings_at(p, starts, r.worst_speed, missing);
  } else if (m > 0) {
    r.worst_speed = hi;
    r.worst_rule = "m > 0: at the nominal spacings beta* grows with the speed, so the highest speed is the worst";
  } else {
    r.worst_speed = lo;
    r.worst_rule = "m < 0: at the nominal spacings beta* falls with the speed, so the lowest speed is the worst";
    if (lo <= 0.0) {
      // u^m is infinite at rest: nothing holds there.
      r.worst_spacing = p.follower(1).headway;
      r.worst_beta_tau = kInf;
      r.critical_vehicle = 1;
      r.needs_simulation = r.transient;
      r.note = "m < 0: beta* is infinite at rest, a speed the leader's profile visits";
      return r;
    }
  }

  bool nominal = r.worst_speed == U;
  for (std::size_t i = 0; i < p.size(); ++i) nominal = nominal && spacing[i] == p.followers()[i].headway;
  const PlatoonLinear* given = nominal ? options.at_nominal : nullptr;
  PlatoonLinear computed = given ? PlatoonLinear{}
                                 : analyze_linear(nominal ? p : at_spacings(p, spacing), nominal ? U : r.worst_speed,
                                                  options.linear, options.progress);
  const PlatoonLinear& lin = given ? *given : computed;
  r.locally_stable = lin.locally_stable;
  r.non_oscillatory = lin.non_oscillatory;
  r.string_stable = lin.string_stable;
  r.critical_vehicle = lin.critical_vehicle;
  r.worst_beta_tau = lin.vehicles[lin.critical_vehicle - 1].beta_tau;
  r.worst_spacing = spacing[lin.critical_vehicle - 1];
  r.spacing_at_worst = std::move(spacing);
  if (options.at_worst) *options.at_worst = given ? *given : std::move(computed);

  const bool settles_quietly = r.locally_stable && r.non_oscillatory && r.string_stable;
  if (!r.transient) {
    r.note = "the platoon starts at its equilibrium and the leader holds U: the spacings stay at b";
  } else if (m != 0) {
    r.needs_simulation = true;
    r.note =
        "m != 0: the spacings drift during the transient (no invariant) and only a simulation tells where to; "
        "the verdicts are at the nominal headways";
  } else if (!settles_quietly) {
    r.needs_simulation = true;
    r.note = std::string("spacings from the m = 0 invariant (exact); ") +
             (!r.locally_stable  ? "not locally stable"
              : !r.string_stable ? "string unstable"
                                 : "oscillatory") +
             " at " + fmt_num(r.worst_speed) +
             " m/s: whether a headway reaches zero on the way is nonlinear, "
             "simulate the run";
  } else {
    r.note =
        "spacings from the m = 0 invariant (exact): non-oscillatory and string stable at every equilibrium on "
        "the way";
  }
  return r;
}

}  // namespace ccfm
