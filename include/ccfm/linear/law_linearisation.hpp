#pragma once
// Any law, linearised about its steady flow. With a = f(s, v, dv, v_now), the
// inputs at t - tau except v_now, and the deviations y (spacing), w (own
// speed), w_p (the predecessor's speed) from the equilibrium (s*, v*):
//   y' = w_p - w,   T a' + a = f_s y(t-tau) + f_v w(t-tau) + f_dv (w_p - w)(t-tau) + f_vnow w
// (T the actuator lag; T = 0: a is that sum), w' = a. With the predecessor
// steady (w_p = 0) this is the follower's own loop; its characteristic
// function, with E = e^{-lambda tau},
//   D(lambda) = (1 + T lambda) lambda^2 - f_vnow lambda - E ((f_v - f_dv) lambda - f_s),
// and the speed transfer from the predecessor H(lambda) = E (f_dv lambda + f_s) / D(lambda).
// A law without a spacing policy (GHR) has f_s = 0 and a continuum of
// equilibria: lambda = 0 is then a neutral root of the spacing, which carries
// no dynamics, and the loop reduces to the speed alone (ccfm's DelayLoop for GHR:
// g = f_dv - f_v). docs/laws.md derives this.
#include <complex>
#include <optional>
#include <string>
#include <vector>

#include "ccfm/linear/string_stability.hpp"
#include "ccfm/model/law.hpp"
#include "ccfm/model/platoon.hpp"

namespace ccfm {

struct LinearDde;  // spectrum.hpp

/// The exact partial derivatives of a law at one point: f_s in 1/s^2, the others in 1/s.
struct LawPartials {
  double s = 0.0, v = 0.0, dv = 0.0, v_now = 0.0;
};

/// By dual numbers, in two evaluations of the law (directions s, v, dv; then v_now).
template <Law L>
LawPartials law_partials(const L& law, const typename L::Params& p, const LawInputs<double>& at) {
  const LawInputs<Dual3> x{Dual3::variable(at.s, 1, 0, 0), Dual3::variable(at.v, 0, 1, 0),
                           Dual3::variable(at.dv, 0, 0, 1), Dual3(at.v_now)};
  const Dual3 a = law.acceleration(p, x);
  const LawInputs<Dual3> y{Dual3(at.s), Dual3(at.v), Dual3(at.dv), Dual3::variable(at.v_now, 1, 0, 0)};
  return {a[1], a[2], a[4], law.acceleration(p, y)[1]};
}

/// One follower's linearised loop behind a steady predecessor.
struct FollowerLoop {
  LawPartials d;
  double tau = 0.0;      // s
  double lag = 0.0;      // actuator lag T, s
  double spacing = 0.0;  // m, the equilibrium spacing it is linearised at
  /// Whether the spacing is a neutral direction (f_s = 0: a continuum of equilibria).
  bool neutral_spacing() const { return d.s == 0.0; }
};

/// Whether two loops have the same dynamics (partials, delay and lag; the spacing aside).
inline bool same_dynamics(const FollowerLoop& a, const FollowerLoop& b) {
  return a.d.s == b.d.s && a.d.v == b.d.v && a.d.dv == b.d.dv && a.d.v_now == b.d.v_now && a.tau == b.tau &&
         a.lag == b.lag;
}

/// The follower's loop at the steady flow (s*, v*): the partials at dv = 0, v_now = v*.
template <Law L>
FollowerLoop follower_loop(const L& law, const typename L::Params& p, double spacing, double speed, double tau,
                           double lag = 0.0) {
  return {law_partials(law, p, {spacing, speed, 0.0, speed}), tau, lag, spacing};
}

/// The loop as a linear DDE for the spectrum engine: states (y, w) and a with
/// lag; without y when the spacing is neutral, so that the roots found are the
/// loop's dynamics and not the continuum's zero.
LinearDde follower_system(const FollowerLoop& loop);
/// D(lambda) above; the roots of the loop are its zeros (and 0 when the spacing is neutral).
std::complex<double> characteristic_function(const FollowerLoop& loop, std::complex<double> lambda);
/// H(lambda) above: the predecessor-to-follower speed transfer.
std::complex<double> speed_transfer(const FollowerLoop& loop, std::complex<double> lambda);
/// log |H(jw)|, in real arithmetic (|e^{-jw tau}| = 1: one sincos, no complex
/// division): the frequency scans' inner loop.
double log_speed_gain(const FollowerLoop& loop, double w);

/// Every follower's loop behind a leader steady at U (m/s), kappa scaling the
/// law: at the law's equilibrium spacing s*(U), or for GHR (a continuum) at
/// the nominal headway b. ValidationError naming the vehicle when the law has
/// no equilibrium at U.
std::vector<FollowerLoop> follower_loops(const Platoon& platoon, double U);

/// What one follower's loop says, for any law: the spectrum engine for the
/// roots, a frequency scan for string stability.
struct LoopAnalysis {
  std::complex<double> rightmost_root;  // 1/s; a continuum's neutral root excluded
  double convergence_rate = 0.0;        // -Re(rightmost root), 1/s
  bool locally_stable = false;          // Re(rightmost root) < 0
  bool non_oscillatory = false;         // stable, and the rightmost root real (monotone settling)
  bool string_stable = false;           // stable, and sup_w |H(jw)| <= 1
  /// sup_w |H(jw)| and where (frequency 0: the w -> 0 limit); none unless locally stable.
  std::optional<GainPeak> peak;
};

/// The verdicts in words, as the sweep and analyze print them: "unstable", or
/// "stable, [non-]oscillatory, string [un]stable".
std::string describe(const LoopAnalysis& r);
/// Worse verdicts rank higher: stable non-oscillatory string-stable 0, then
/// oscillatory 1, string unstable 2, both 3, unstable 4.
int verdict_rank(const LoopAnalysis& r);

/// The rightmost root counts as real when |Im| <= kRealRootTolerance max(1, |lambda|):
/// a double real root is found by any route only to ~sqrt(eps) and may come out as a pair.
inline constexpr double kRealRootTolerance = 1e-6;
/// sup |H| <= 1 + kGainTolerance counts as string stable.
inline constexpr double kGainTolerance = 1e-9;

/// A frequency W (rad/s) above which |H(jw)| < 1 (docs/laws.md).
double unit_gain_bound(const LawPartials& d);

/// The loop's verdicts. sup |H| is taken over a 4096-point logarithmic grid of
/// (1e-6 W, W], where W bounds every frequency with |H| >= 1 (docs/laws.md),
/// its largest sample refined by golden section; the w -> 0 limit and the sign
/// of |H|'s curvature there are exact (from the partials).
LoopAnalysis analyze_loop(const FollowerLoop& loop);

}  // namespace ccfm
