#pragma once
// What happens just past the stability boundary (paper Sec. 8, corrected by
// docs/nonlinear-boundary.md): the Hopf normal form of the critical
// vehicle, and the continuum of equilibria (every spacing with equal speeds)
// that turns the paper's limit cycle into a transient for m != 0.
//
// kappa multiplies the accelerations only (a_i = kappa alpha_i ...), as in the
// simulator; headways obey y_i' = v_i. (The paper scales y_i' by kappa too; the
// linear results are identical, and the drift below differs by that factor.)
#include <complex>
#include <optional>
#include <string>
#include <vector>

#include "ccfm/model/platoon.hpp"
#include "ccfm/model/road.hpp"
#include "ccfm/numerics/dde_system.hpp"

namespace ccfm {

enum class BoundaryClass { Elliptic, Hyperbolic, Supercritical, Subcritical, Degenerate };
std::string to_string(BoundaryClass c);

/// Followers whose kappa_cr equals the smallest within this relative tolerance
/// share the boundary: kappa_cr = pi/(2 beta* tau) takes a few roundings
/// (1e-16 each), so identical vehicles agree to ~1e-15, and 1e-9 joins only
/// vehicles a user would call identical.
inline constexpr double kSharedBoundaryTolerance = 1e-9;

struct BoundaryAnalysis {
  std::size_t critical_vehicle = 0;            // the first (frontmost) vehicle to lose stability
  std::vector<std::size_t> critical_vehicles;  // every vehicle at the same kappa_cr, front to back
  double kappa_cr = 0, omega0 = 0, period = 0;
  std::complex<double> c1;    // first Lyapunov coefficient, q normalised to the critical relative speed
  double alpha_prime = 0;     // Re dlambda/dkappa at kappa_cr
  double mu2 = 0, beta2 = 0;  // -Re c1 / alpha', 2 Re c1
  BoundaryClass classification = BoundaryClass::Degenerate;
  bool headway_drifts = false;                  // the critical headway keeps moving while it oscillates
  double mean_relative_speed_coefficient = 0;   // <v_k> / A^2 (= m / (2U)), 1/(m/s)
  double headway_drift_coefficient = 0;         // d headway_k/dt / A^2 (= m / (2U)), 1/(m/s)
  double g = 0;                                 // -d Re(lambda)/d headway, 1/(s m)
  std::optional<double> amplitude_coefficient;  // K: A ~ K sqrt(|kappa - kappa_cr|) (m/s), for a limit cycle
  std::string limit_cycle_side;                 // "above" / "below" kappa_cr, when a cycle exists
  std::optional<double> peak_amplitude_slope;   // elliptic: A_peak / (kappa - kappa_cr), m/s
  std::optional<double> headway_shift_slope;    // elliptic: final shift / (kappa - kappa_cr), m
  // How far from kappa_cr the predictions above mean something: |kappa - kappa_cr|
  // up to the smaller of kPredictionRange kappa_cr (the leading-order expansion) and
  // where the predicted relative-speed amplitude reaches a quarter of the speed U or
  // of omega0 b (a spacing excursion A/omega0 of b/4); none without a prediction.
  std::optional<double> prediction_range;
  bool c1_convention = false;  // c1 computed with h11 = 0 along the headway (m, l both non-zero)
  /// |v_i| per unit |v_k| for i = k, k+1, ..., N in the linearised platoon at kappa_cr:
  /// |1 - H_i(i w0)| times the product of |H_j(i w0)| for k < j < i. nullopt from the
  /// first vehicle driven at resonance (a critical vehicle with the same frequency)
  /// onwards, where linear theory has no finite response, or where the product overflows.
  std::vector<std::optional<double>> forced_response;
  std::vector<std::size_t> resonant_vehicles;  // critical vehicles behind k at k's frequency
  std::string explanation;                     // what happens past the boundary, in words
  /// The law ("ghr", or another: then the equilibrium is isolated, the critical
  /// vehicle at its law's spacing s*(U), and the continuum's numbers above are 0).
  std::string law = "ghr";
  double critical_spacing = 0;  // m: the critical vehicle's equilibrium spacing (GHR: its headway b)
  /// On a ring (analyze_ring_boundary): the critical mode's wave number and the
  /// wave's road-frame speed at onset (m/s); c1 and K are then normalised on
  /// car 1's spacing (m), critical_vehicle is 1 and forced_response is empty.
  std::optional<std::size_t> ring_mode;
  std::optional<double> wave_speed;
};

/// The relative distance to kappa_cr within which the normal form's leading order
/// is held to 5-15% by the tests (tests/boundary_simulation_test.cpp).
inline constexpr double kPredictionRange = 0.05;

/// The analysis at the critical vehicle's Hopf point, the platoon behind a
/// leader at constant speed U. O(N) in time and memory: the platoon's matrix is
/// block lower triangular, so vehicle i's response needs vehicles <= i only.
/// Throws InputError if no vehicle has a delay (there is no boundary).
/// Under another law, analyze_law_boundary.
BoundaryAnalysis analyze_boundary(const Platoon& platoon, double U);

/// The same for a law with a spacing policy (law_boundary.cpp): the critical
/// vehicle is the one with the smallest numerical kappa_cr (law_critical.hpp);
/// its pair (relative speed v, spacing deviation y) behind a steady
/// predecessor, v' = -kappa_cr f(s* + y(t - tau), U - v(t - tau), v(t - tau), U - v(t)),
/// y' = v, gives the normal form, whose equilibrium is isolated: a
/// supercritical (stable limit cycle past kappa_cr) or subcritical Hopf, or
/// degenerate (a law linear in its inputs). InputError when no follower loses
/// stability as kappa grows.
BoundaryAnalysis analyze_law_boundary(const Platoon& platoon, double U);

/// The Hopf point of a ring road's uniform flow as kappa grows (ring_boundary.cpp):
/// kappa_cr by bisection on the ring's rightmost root (ring_analysis.hpp), and
/// the normal form of the critical mode on the whole ring with its length held
/// (y_N = -(y_1 + ... + y_{N-1})), normalised on car 1's spacing: super- or
/// subcritical, K the spacing amplitude coefficient (m). InputError under GHR
/// (its continuum) or when the flow does not lose stability as kappa grows.
BoundaryAnalysis analyze_ring_boundary(const Platoon& platoon, const Road& road);

/// The DDE of the critical vehicle's pair (relative speed v, headway deviation y)
/// behind a constant leader, at gain kappa: delays {0, tau}.
DdeSystem pair_system(const Vehicle& v, double m, double l, double kappa, double U);
/// The whole platoon in (v_1, y_1, ..., v_N, y_N), leader at constant speed U.
DdeSystem platoon_system(const Platoon& p, double kappa, double U);

}  // namespace ccfm
