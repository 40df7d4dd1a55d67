#pragma once
// What happens just past the stability boundary (paper Sec. 8, corrected by
// ../shared/notes/nonlinear-boundary.md): the Hopf normal form of the critical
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

#include "ccfm/normal_form.hpp"
#include "ccfm/platoon.hpp"

namespace ccfm {

enum class BoundaryClass { Elliptic, Hyperbolic, Supercritical, Subcritical, Degenerate };
std::string to_string(BoundaryClass c);

struct BoundaryAnalysis {
  std::size_t critical_vehicle = 0;
  double kappa_cr = 0, omega0 = 0, period = 0;
  std::complex<double> c1;       // first Lyapunov coefficient, q normalised to the critical relative speed
  double alpha_prime = 0;        // Re dlambda/dkappa at kappa_cr
  double mu2 = 0, beta2 = 0;     // -Re c1 / alpha', 2 Re c1
  BoundaryClass classification = BoundaryClass::Degenerate;
  bool headway_drifts = false;   // the critical headway keeps moving while it oscillates
  double mean_relative_speed_coefficient = 0;  // <v_k> / A^2 (= m / (2U)), 1/(m/s)
  double headway_drift_coefficient = 0;        // d headway_k/dt / A^2 (= m / (2U)), 1/(m/s)
  double g = 0;                  // -d Re(lambda)/d headway, 1/(s m)
  std::optional<double> amplitude_coefficient;  // K: A ~ K sqrt(|kappa - kappa_cr|) (m/s), for a limit cycle
  std::string limit_cycle_side;                 // "above" / "below" kappa_cr, when a cycle exists
  std::optional<double> peak_amplitude_slope;   // elliptic: A_peak / (kappa - kappa_cr), m/s
  std::optional<double> headway_shift_slope;    // elliptic: final shift / (kappa - kappa_cr), m
  bool c1_convention = false;    // c1 computed with h11 = 0 along the headway (m, l both non-zero)
  std::vector<double> forced_response;  // |q_{v_i}|: relative-speed amplitude of vehicle i per unit A (i >= k)
  std::string explanation;       // what happens past the boundary, in words
};

/// The analysis at the critical vehicle's Hopf point, the platoon behind a
/// leader at constant speed U. Throws std::domain_error if no vehicle has a delay.
BoundaryAnalysis analyze_boundary(const Platoon& platoon, double U);

/// The DDE of the critical vehicle's pair (relative speed v, headway deviation y)
/// behind a constant leader, at gain kappa: delays {0, tau}.
DdeSystem pair_system(const Vehicle& v, double m, double l, double kappa, double U);
/// The whole platoon in (v_1, y_1, ..., v_N, y_N), leader at constant speed U.
DdeSystem platoon_system(const Platoon& p, double kappa, double U);

}  // namespace ccfm
