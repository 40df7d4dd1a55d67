#pragma once
// The linear verdicts at the equilibria the run moves the platoon through, not
// only at the nominal one (the leader's final speed U, each follower at its
// headway b). The leader's profile visits a range of speeds, and at each the
// followers settle to a spacing of their own:
// - m = 0: exactly the spacing the invariant gives (equilibrium.hpp). It grows
//   with the speed, and beta* = alpha / h^l falls with the spacing, so the lowest
//   speed is the worst (for l = 0 nothing depends on the speed or spacing).
// - m != 0: no invariant; beta* = alpha U^m / b^l is judged at the nominal
//   spacings at the worst end of the speed range (the highest for m > 0, the
//   lowest for m < 0). When the run leaves its initial equilibrium the spacings
//   drift, and only a simulation can tell where to: `needs_simulation`.
// A collision is nonlinear: where a verdict fails on the way (string unstable,
// oscillatory), whether a headway reaches zero is a simulation's question too.
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "ccfm/linear/linear.hpp"
#include "ccfm/sim/simulate.hpp"

namespace ccfm {

enum class SpacingBasis {
  Invariant,  // m = 0: the settled spacings, exact
  Nominal,    // m != 0: each follower's headway b
  Law,        // another law: each follower at its law's s*(v)
};
std::string to_string(SpacingBasis b);

struct OperatingRange {
  double min_speed = 0, max_speed = 0;  // m/s, over the leader's profile
  // The equilibrium with the largest kappa beta* tau: the leader's speed there
  // (m/s) and the critical vehicle's spacing (m).
  double worst_speed = 0, worst_spacing = 0;
  std::vector<double> spacing_at_worst;  // every follower's there (m), 0-based
  std::string worst_rule;                // why that point, in words
  SpacingBasis basis = SpacingBasis::Nominal;
  // m = 0: each follower's spacing at U (nullopt where it has none); empty for m != 0.
  std::vector<std::optional<double>> final_spacing;
  // Each true only if it holds at every equilibrium of the range (every
  // verdict is monotone in the gain, so the worst point decides).
  bool locally_stable = false, non_oscillatory = false, string_stable = false;
  std::size_t critical_vehicle = 0;  // at the worst point
  double worst_beta_tau = 0;         // its kappa beta* tau there (infinite where no equilibrium is)
  // Whether the run leaves its initial equilibrium (the leader changes speed,
  // the platoon starts elsewhere, or a perturbation).
  bool transient = false;
  // Whether only a simulation can answer what the run does: the spacings
  // (m != 0) or a collision (a verdict fails on the way).
  bool needs_simulation = false;
  std::string note;  // what the verdicts rest on, in words
};

struct OperatingRangeOptions {
  const PlatoonLinear* at_nominal = nullptr;  // the analysis at (U, b) if already made: reused at the nominal point
  LinearOptions linear = {};                  // for the analysis at the worst point
  PlatoonLinear* at_worst = nullptr;          // receives that analysis (empty where no equilibrium is)
  std::function<void(std::size_t, std::size_t)> progress = {};
};
OperatingRange analyze_operating_range(const SimulationCase& s, const OperatingRangeOptions& options = {});

/// Under a law other than GHR: the verdicts at every steady flow on a grid of
/// `speeds` speeds over the leader's profile (both ends included; one point for a
/// constant leader), each follower at its law's s*(v). The worst point is the
/// slowest loop's (the largest real part of a rightmost root); where a follower
/// has no equilibrium at a grid speed nothing holds, and the note says why.
/// worst_beta_tau is GHR's and NaN here; needs_simulation where the run leaves
/// its equilibrium (the leader's speed changes, a follower starts off s*(U), a
/// perturbation) and a verdict fails on the way.
OperatingRange analyze_law_operating_range(const SimulationCase& s, std::size_t speeds = 33);

/// Whether the run leaves its initial equilibrium: the leader's speed changes or is
/// not where the followers start, or a follower starts off its headway b.
bool leaves_equilibrium(const SimulationCase& s);

/// The platoon with follower i's headway replaced by spacing[i - 1] (the
/// linear analysis at another equilibrium of the continuum).
Platoon at_spacings(const Platoon& p, const std::vector<double>& spacing);

}  // namespace ccfm
