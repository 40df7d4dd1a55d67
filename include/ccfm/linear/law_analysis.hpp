#pragma once
// A platoon's linear verdicts under any law, follower by follower, each behind
// a predecessor in steady flow at the leader's final speed U: its loop from the
// law's exact partials at the equilibrium spacing s*(U), the roots from the
// spectrum engine, string stability from the transfer function. This is what
// `ccfm analyze` reports for a law other than GHR; GHR keeps its closed forms
// (linear.hpp), against which this route is tested.
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "ccfm/linear/law_linearisation.hpp"
#include "ccfm/model/platoon.hpp"

namespace ccfm {

struct VehicleLawLinear {
  std::size_t index = 0;             // 1-based
  double equilibrium_spacing = 0.0;  // m, s*(U) (GHR: the headway b)
  double tau = 0.0, actuator_lag = 0.0;
  LawPartials partials;  // kappa-scaled: f_s in 1/s^2, f_v, f_dv, f_v_now in 1/s
  LoopAnalysis loop;
  /// Where the loop loses stability (law_critical.hpp): the kappa, the delay,
  /// and the crossing root's frequency at the kappa (rad/s); none where it does not.
  std::optional<double> kappa_cr, tau_cr, omega0;
  /// sup_w prod_{j <= i} |H_j(jw)|, a leader oscillation's worst amplification
  /// at this vehicle; none unless every vehicle up to it is locally stable.
  std::optional<double> leader_amplification;
};

struct PlatoonLawLinear {
  std::string law;   // its name
  double speed = 0;  // U, m/s
  std::vector<VehicleLawLinear> vehicles;
  std::size_t slowest_vehicle = 0;              // the smallest convergence rate (the largest Re of a rightmost root)
  std::optional<std::size_t> critical_vehicle;  // the smallest kappa_cr: the first to lose stability as kappa grows
  double convergence_rate = 0.0;                // the platoon's: the slowest vehicle's, 1/s
  bool locally_stable = false, non_oscillatory = false, string_stable = false;  // every vehicle's
};

/// ValidationError (field "leader.speed") when a follower's law has no
/// equilibrium at U. Runs of identical followers are analysed once.
PlatoonLawLinear analyze_law_linear(const Platoon& platoon, double U);

}  // namespace ccfm
