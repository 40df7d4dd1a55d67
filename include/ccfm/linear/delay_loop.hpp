#pragma once
// The scalar delayed loop T lambda^2 + lambda + g e^{-lambda tau} = 0 that every
// linearised follower reduces to (T = 0, the paper's model: lambda + g
// e^{-lambda tau} = 0), the thresholds named once, and the loop's numbers at
// its Hopf boundary. Everything linear (linear.hpp, string_stability.hpp,
// design, boundary) derives its numbers from here. With T = 0 every function
// below is the paper's closed form; docs/actuator-lag.md derives the T > 0 ones.
#include <complex>
#include <numbers>
#include <string>

namespace ccfm {

struct LinearDde;  // spectrum.hpp: what needs the loop as a DDE includes it (and Eigen)

/// The follower's loop: relative speed v' = -a, T a' = g v(t - tau) - a.
struct DelayLoop {
  double gain;       // kappa beta*, 1/s
  double tau;        // s
  double lag = 0.0;  // actuator lag T, s
  double gain_tau() const { return gain * tau; }
};
/// The loop as a linear DDE for the spectrum engine: states v (T = 0) or (v, a).
LinearDde loop_system(const DelayLoop& loop);

/// The thresholds on g tau = kappa beta* tau.
namespace threshold {
inline constexpr double kNonOscillatory = 1.0 / std::numbers::e;  // <=: real rightmost root, monotone settling
inline constexpr double kStringStable = 0.5;                      // <=: sup |H(jw)| <= 1
inline constexpr double kHopf = std::numbers::pi / 2;             // <: locally stable; =: Hopf boundary
}  // namespace threshold

/// Where a product g tau sits: the thresholds 1/e (non-oscillatory), 1/2 (string
/// stable) and pi/2 (Hopf boundary), compared with a relative tolerance of
/// kBoundaryTolerance so that a delay typed as pi/7 counts as *on* the boundary.
enum class Regime {
  NonOscillatory,             // g tau <= 1/e: real rightmost root, monotone settling
  OscillatoryStringStable,    // 1/e < g tau <= 1/2
  OscillatoryStringUnstable,  // 1/2 < g tau < pi/2: stable, amplifies disturbances
  HopfBoundary,               // g tau = pi/2: a pair of roots on the imaginary axis
  Unstable,                   // g tau > pi/2
};
inline constexpr double kBoundaryTolerance = 1e-12;
Regime classify(double gain_tau);
/// The regime of a loop with lag, from the three gains below (T = 0: classify(g tau)).
Regime classify(const DelayLoop& loop);
/// x <= threshold, and |x - threshold| <= tolerance, both with kBoundaryTolerance relative.
bool at_most_threshold(double x, double threshold);
bool on_threshold(double x, double threshold);
std::string describe(Regime r);

/// The imaginary root on the Hopf boundary, rad/s: pi / (2 tau) for T = 0, else
/// the root of omega tau + atan(T omega) = pi/2 (infinite for tau = 0: no crossing).
double hopf_frequency(double tau, double lag = 0.0);
/// The gain g = kappa beta* on the boundary: pi / (2 tau), or omega0 sqrt(1 + T^2 omega0^2).
double critical_gain(double tau, double lag = 0.0);
/// The kappa that puts a loop of beta* (1/s) and tau (s) on its Hopf boundary: pi / (2 beta* tau) for T = 0.
inline double critical_kappa(double beta_star, double tau, double lag = 0.0) {
  return lag == 0.0 ? threshold::kHopf / (beta_star * tau) : critical_gain(tau, lag) / beta_star;
}
/// Re dlambda/dkappa there (transversality), 1/s: omega0^2 tau / (kappa_cr (1 + omega0^2 tau^2)) for T = 0.
double hopf_transversality(double tau, double kappa_cr, double lag = 0.0);
/// The delay that puts a loop of gain g on the boundary: pi / (2 g) for T = 0.
double critical_delay(double gain, double lag = 0.0);
/// The gain at which the two rightmost real roots merge (a double root): for
/// g at most this the rightmost root is real. 1 / (e tau) for T = 0; 1 / (4 T) for tau = 0.
double non_oscillatory_gain(double tau, double lag = 0.0);
/// The largest gain with sup |H(jw)| <= 1: 1 / (2 (tau + T)) (necessary from w -> 0, and sufficient).
double string_stable_gain(double tau, double lag = 0.0);
/// The delay of fastest convergence for gain g: tau* = 1 / (e g) for T = 0, where
/// g tau* = 1/e. With lag: the tau whose merge gain is g, or 0 when g > 1 / (4 T)
/// (then every delay slows convergence); docs/actuator-lag.md, tested against
/// an optimisation of the engine's rate.
double fastest_delay(double gain, double lag = 0.0);

}  // namespace ccfm
