#pragma once
// Linear analysis of the CCFM platoon about its equilibrium (paper Secs. 3-7).
// The linearised relative speeds obey
//   v_i' = a_{i-1} - a_i,  T_i a_i' = g_i v_i(t - tau_i) - a_i,  g_i = kappa beta_i*
// (T_i = 0: a_i = g_i v_i(t - tau_i), the paper's model), a lower-triangular
// system whose spectrum is the union of the roots of the scalar delayed loops
// T_i lambda^2 + lambda + g_i e^{-lambda tau_i} = 0: Lambert W for T_i = 0,
// the spectrum engine (spectrum.hpp) otherwise.
#include <complex>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "ccfm/linear/delay_loop.hpp"
#include "ccfm/model/platoon.hpp"

namespace ccfm {

/// lambda_k = W_k(-gain tau)/tau (for tau = 0 the single root -gain, any k).
std::complex<double> characteristic_root(const DelayLoop& loop, int branch);
/// The root of largest real part: the principal branch k = 0.
std::complex<double> rightmost_root(const DelayLoop& loop);
/// |lambda + g e^{-lambda tau}| / (|lambda| + g |e^{-lambda tau}|): 0 for an exact root.
double characteristic_residual(const DelayLoop& loop, std::complex<double> lambda);
/// -Re(rightmost root), 1/s; negative when the loop is unstable.
double convergence_rate(const DelayLoop& loop);
/// The same rate by the paper's route, [FB, Theorem 2]: the sigma that solves
/// sigma tau e^{-sigma tau} = g tau (g tau < 1/e), sigma tau = 1 (= 1/e), or
/// mu/sin(mu) e^{-mu cot mu} = g tau with sigma tau = mu cot mu (> 1/e).
/// (The paper calls the rate the *reciprocal* of the smallest sigma; it is sigma.)
double convergence_rate_fb(const DelayLoop& loop);

/// Everything the paper's linear sections say about one follower.
struct VehicleLinear {
  std::size_t index;           // 1-based
  double alpha, tau, headway;  // the vehicle's parameters, echoed (model units, s, m)
  double actuator_lag;         // s
  double beta_star;            // alpha U^m / b^l, 1/s
  double gain;                 // kappa beta*, 1/s
  double beta_tau;             // kappa beta* tau, dimensionless
  Regime regime;
  bool locally_stable, non_oscillatory, string_stable, small_delay_stable, on_boundary;
  double no_delay_eigenvalue;                    // -kappa beta*, 1/s (Sec. 3); with lag Re of the rightmost root
  std::optional<double> small_delay_eigenvalue;  // -g/(1 - g tau), 1/s (Sec. 4); none at g tau = 1 or with lag
  std::optional<double> kappa_cr, tau_cr_s, alpha_cr, omega0_rad_s, hopf_transversality;
  double paper_condition_lhs;                 // kappa U^m / b^l   (Sec. 5: stable iff lhs < rhs)
  std::optional<double> paper_condition_rhs;  // pi / (2 alpha tau); none for tau = 0
  std::complex<double> rightmost_root;
  double convergence_rate;                     // 1/s
  std::optional<double> tau_star_s;            // 1/(e kappa beta*), optimal delay (Sec. 7); with lag fastest_delay
  std::optional<double> peak_gain;             // sup_w |H(jw)|, none unless locally stable
  std::optional<double> peak_frequency;        // argmax, rad/s (0 when the sup is the w -> 0 limit)
  std::optional<double> leader_amplification;  // sup_w prod_{j<=i} |H_j(jw)|
};

struct PlatoonLinear {
  std::vector<VehicleLinear> vehicles;
  std::size_t critical_vehicle;  // largest kappa beta* tau: first to lose stability
  std::size_t slowest_vehicle;   // smallest convergence rate
  double convergence_rate;       // of the platoon: min over vehicles, 1/s
  bool locally_stable, non_oscillatory, string_stable;
};

/// The full linear analysis of a platoon behind a leader at final speed U (m/s).
/// O(N) for repeated vehicles; `progress(done, total)` is called every 4096
/// vehicles of its two passes (per vehicle, then leader amplification), total = 2N.
PlatoonLinear analyze_linear(const Platoon& platoon, double U,
                             const std::function<void(std::size_t, std::size_t)>& progress = {});

struct LinearOptions {
  bool leader_amplification = true;  // false: skip the product scan (leader_amplification stays empty)
};
PlatoonLinear analyze_linear(const Platoon& platoon, double U, const LinearOptions& options,
                             const std::function<void(std::size_t, std::size_t)>& progress = {});

}  // namespace ccfm
