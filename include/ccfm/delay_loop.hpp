#pragma once
// The scalar delayed loop lambda + g e^{-lambda tau} = 0 that every linearised
// follower reduces to, the thresholds on g tau named once, and the loop's
// numbers at its Hopf boundary. Everything linear (linear.hpp,
// string_stability.hpp, design, boundary) derives its numbers from here.
#include <numbers>
#include <string>

namespace ccfm {

/// The scalar delayed loop lambda + gain e^{-lambda tau} = 0 (gain > 0, tau >= 0).
struct DelayLoop {
  double gain;  // kappa beta*, 1/s
  double tau;   // s
  double gain_tau() const { return gain * tau; }
};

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
/// x <= threshold, and |x - threshold| <= tolerance, both with kBoundaryTolerance relative.
bool at_most_threshold(double x, double threshold);
bool on_threshold(double x, double threshold);
std::string describe(Regime r);

/// The kappa that puts a loop of beta* (1/s) and tau (s) on its Hopf boundary: pi / (2 beta* tau).
inline double critical_kappa(double beta_star, double tau) { return threshold::kHopf / (beta_star * tau); }
/// The imaginary root on that boundary: omega0 = pi / (2 tau), rad/s.
inline double hopf_frequency(double tau) { return threshold::kHopf / tau; }
/// Re dlambda/dkappa there (transversality): omega0^2 tau / (kappa_cr (1 + omega0^2 tau^2)), 1/s.
inline double hopf_transversality(double tau, double kappa_cr) {
  const double w = hopf_frequency(tau);
  return w * w * tau / (kappa_cr * (1.0 + w * w * tau * tau));
}
/// The delay of fastest convergence for gain g: tau* = 1 / (e g), where g tau* = 1/e.
inline double fastest_delay(double gain) { return threshold::kNonOscillatory / gain; }

}  // namespace ccfm
