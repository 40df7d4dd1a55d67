#include "ccfm/linear/delay_loop.hpp"
#include "ccfm/core/ranges.hpp"
#include "ccfm/numerics/spectrum.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ccfm {

namespace {

// Bisection for the root of an increasing f on [lo, hi].
template <class F>
double increasing_root(F f, double lo, double hi) {
  for (int it = 0; it < 200 && hi - lo > 4e-16 * std::max(1.0, std::abs(hi)); ++it) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) < 0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}
}  // namespace

LinearDde loop_system(const DelayLoop& loop) {
  LinearDde s;
  if (loop.lag == 0.0) {
    s.A0 = Eigen::MatrixXd::Zero(1, 1);
    s.A = {Eigen::MatrixXd::Constant(1, 1, -loop.gain)};
  } else {
    s.A0 = (Eigen::MatrixXd(2, 2) << 0.0, -1.0, 0.0, -1.0 / loop.lag).finished();
    Eigen::MatrixXd A1 = Eigen::MatrixXd::Zero(2, 2);
    A1(1, 0) = loop.gain / loop.lag;
    s.A = {A1};
  }
  s.delays = {loop.tau};
  if (loop.tau == 0.0) {  // no delay: an ODE
    s.A0 += s.A[0];
    s.A.clear();
    s.delays.clear();
  }
  return s;
}

double hopf_frequency(double tau, double lag) {
  if (lag == 0.0) return threshold::kHopf / tau;
  if (tau == 0.0) return kInf;
  // f(w) = w tau + atan(T w) - pi/2 is increasing and concave, and atan(x) <= x puts
  // the root at or above pi / (2 (tau + T)): Newton from there climbs to it
  // monotonically (each tangent lies above f), quadratically, in a few steps.
  double w = threshold::kHopf / (tau + lag);
  for (int it = 0; it < 60; ++it) {
    const double f = w * tau + std::atan(lag * w) - threshold::kHopf;
    const double step = f / (tau + lag / (1.0 + lag * lag * w * w));
    w -= step;
    if (std::abs(step) <= 1e-16 * w) break;
  }
  return w;
}

double critical_gain(double tau, double lag) {
  if (lag == 0.0) return threshold::kHopf / tau;
  const double w = hopf_frequency(tau, lag);
  return std::isfinite(w) ? w * std::sqrt(1.0 + lag * lag * w * w) : kInf;
}

double hopf_transversality(double tau, double kappa_cr, double lag) {
  const double w = hopf_frequency(tau, lag);
  if (lag == 0.0) return w * w * tau / (kappa_cr * (1.0 + w * w * tau * tau));
  // F = T l^2 + l + kappa beta* e^{-l tau}: dl/dkappa = -F_kappa / F_l, and on the
  // boundary kappa beta* e^{-i w tau} = T w^2 - i w.
  const std::complex<double> ge(lag * w * w, -w);
  const std::complex<double> dl = -(ge / kappa_cr) / (std::complex<double>(1.0, 2.0 * lag * w) - tau * ge);
  return dl.real();
}

double critical_delay(double gain, double lag) {
  if (lag == 0.0) return threshold::kHopf / gain;
  // w sqrt(1 + T^2 w^2) = g: w^2 = 2 g^2 / (1 + sqrt(1 + 4 T^2 g^2)).
  const double w = std::sqrt(2.0 * gain * gain / (1.0 + std::sqrt(1.0 + 4.0 * lag * lag * gain * gain)));
  return (threshold::kHopf - std::atan(lag * w)) / w;
}

double non_oscillatory_gain(double tau, double lag) {
  if (lag == 0.0) return threshold::kNonOscillatory / tau;
  // Real roots satisfy g = phi(l) = -l (T l + 1) e^{l tau}; they merge at phi's
  // maximum on (-1/T, 0), where tau T l^2 + (2 T + tau) l + 1 = 0.
  const double l = -2.0 / (std::sqrt(4.0 * lag * lag + tau * tau) + 2.0 * lag + tau);
  return -l * (lag * l + 1.0) * std::exp(l * tau);
}

double string_stable_gain(double tau, double lag) { return threshold::kStringStable / (tau + lag); }

double fastest_delay(double gain, double lag) {
  if (lag == 0.0) return threshold::kNonOscillatory / gain;
  if (gain >= non_oscillatory_gain(0.0, lag)) return 0.0;
  // The merge gain decreases in tau from 1 / (4 T); it equals g at tau*, which
  // lies below 1 / (e g) (the merge of T = 0, which is larger for every tau).
  return increasing_root([&](double t) { return gain - non_oscillatory_gain(t, lag); }, 0.0,
                         threshold::kNonOscillatory / gain);
}

Regime classify(const DelayLoop& loop) {
  if (loop.lag == 0.0) return classify(loop.gain_tau());
  const double g = loop.gain, gcr = critical_gain(loop.tau, loop.lag);
  if (on_threshold(g, gcr)) return Regime::HopfBoundary;
  if (g > gcr) return Regime::Unstable;
  if (at_most_threshold(g, non_oscillatory_gain(loop.tau, loop.lag))) return Regime::NonOscillatory;
  if (at_most_threshold(g, string_stable_gain(loop.tau, loop.lag))) return Regime::OscillatoryStringStable;
  return Regime::OscillatoryStringUnstable;
}

bool at_most_threshold(double x, double threshold) { return x <= threshold * (1.0 + kBoundaryTolerance); }
bool on_threshold(double x, double threshold) { return std::abs(x - threshold) <= kBoundaryTolerance * threshold; }

Regime classify(double gt) {
  if (on_threshold(gt, threshold::kHopf)) return Regime::HopfBoundary;
  if (gt > threshold::kHopf) return Regime::Unstable;
  if (at_most_threshold(gt, threshold::kNonOscillatory)) return Regime::NonOscillatory;
  if (at_most_threshold(gt, threshold::kStringStable)) return Regime::OscillatoryStringStable;
  return Regime::OscillatoryStringUnstable;
}

std::string describe(Regime r) {
  switch (r) {
    case Regime::NonOscillatory: return "stable, non-oscillatory";
    case Regime::OscillatoryStringStable: return "stable, oscillatory, string stable";
    case Regime::OscillatoryStringUnstable: return "stable, oscillatory, string unstable";
    case Regime::HopfBoundary: return "on the Hopf boundary";
    case Regime::Unstable: return "unstable";
  }
  return "?";
}

}  // namespace ccfm
