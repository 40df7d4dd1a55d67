// The Hopf point of a ring road's uniform flow (boundary.hpp,
// analyze_ring_boundary): the normal form of the critical mode on the whole
// ring, whose equilibrium is isolated once the ring's length is held
// (docs/ring.md).
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "ccfm/core/error.hpp"
#include "ccfm/linear/ring_analysis.hpp"
#include "ccfm/nonlinear/boundary.hpp"
#include "ccfm/numerics/normal_form.hpp"
#include "nonlinear/hopf_cycle.hpp"
#include "nonlinear/ring_system.hpp"

namespace ccfm {

namespace {

double rightmost_re(const Platoon& p, const Road& road, double kappa) {
  return analyze_ring(p.with_kappa(kappa), road).rightmost_root.real();
}

}  // namespace

BoundaryAnalysis analyze_ring_boundary(const Platoon& platoon, const Road& road) {
  detail::require_reducible_ring(platoon);
  BoundaryAnalysis r;
  r.law = platoon.law_name();
  // kappa_cr: the first crossing from stable to unstable on a geometric grid of
  // kappa over six decades about the scenario's, refined by bisection.
  const double k0 = platoon.kappa();
  constexpr int kGrid = 60;
  double lo = -1, hi = -1;
  double prev_k = k0 * 1e-3, prev_re = rightmost_re(platoon, road, prev_k);
  for (int j = 1; j <= kGrid; ++j) {
    const double k = k0 * std::pow(10.0, -3.0 + 6.0 * j / kGrid), re = rightmost_re(platoon, road, k);
    if ((prev_re < 0) != (re < 0)) {
      lo = prev_k;
      hi = k;
      break;
    }
    prev_k = k;
    prev_re = re;
  }
  if (lo < 0)
    throw InputError("the ring's uniform flow neither loses nor gains stability as kappa grows from " +
                     format_number(k0 * 1e-3) + " to " + format_number(k0 * 1e3) +
                     " (`ccfm analyze` gives its verdict): there is no Hopf boundary to analyse");
  const bool stable_below = prev_re < 0;  // delay-free flows turn stable as kappa grows
  for (int it = 0; it < 100 && hi - lo > 1e-13 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    ((rightmost_re(platoon, road, mid) < 0) == stable_below ? lo : hi) = mid;
  }
  r.kappa_cr = 0.5 * (lo + hi);
  const RingAnalysis at = analyze_ring(platoon.with_kappa(r.kappa_cr), road);
  r.omega0 = at.omega;
  r.period = 2 * std::numbers::pi / r.omega0;
  r.ring_mode = at.critical_mode;
  r.wave_speed = at.wave_speed;
  r.critical_vehicle = 1;
  r.critical_vehicles = {1};
  r.critical_spacing = platoon.follower(1).headway;
  // Re dlambda/dkappa by central differences (the root is smooth in kappa; 1e-6 apart
  // keeps the difference's error O(1e-12) and the roots' O(1e-14 / 1e-6)).
  const double h = 1e-6 * r.kappa_cr;
  r.alpha_prime = (rightmost_re(platoon, road, r.kappa_cr + h) - rightmost_re(platoon, road, r.kappa_cr - h)) / (2 * h);

  const DdeSystem sys = detail::ring_system(platoon, road, r.kappa_cr);
  // Normalised on car 1's spacing (its speed on a one-car ring, whose spacing is L for ever).
  r.c1 = hopf_normal_form(DdeForms(sys), r.omega0, platoon.size() > 1 ? 0 : sys.n - 1).c1;
  r.mu2 = -r.c1.real() / r.alpha_prime;
  r.beta2 = 2 * r.c1.real();
  detail::classify_cycle(r);
  const std::string mode = std::to_string(*r.ring_mode);
  const std::string unstable = stable_below ? "above" : "below", stable = stable_below ? "below" : "above";
  if (r.classification == BoundaryClass::Degenerate) {
    r.explanation = "The first Lyapunov coefficient vanishes (a law linear in its inputs): on the unstable side (" +
                    unstable + " kappa_cr) the mode-" + mode + " wave grows without bound until the model breaks down.";
  } else if (r.classification == BoundaryClass::Supercritical) {
    r.explanation = "Supercritical Hopf of mode k = " + mode + ": just " + unstable +
                    " kappa_cr (the unstable side) a small stop-and-go wave settles on the ring, its spacing "
                    "amplitude growing like K sqrt(|kappa - kappa_cr|); " +
                    stable + " it a small jam dies out.";
  } else {
    r.explanation = "Subcritical Hopf of mode k = " + mode + ": just " + stable +
                    " kappa_cr (the stable side) an unstable wave of spacing amplitude K sqrt(|kappa - kappa_cr|) "
                    "separates kicks that die out from kicks that grow into a large jam; " +
                    unstable + " it any kick grows into one.";
  }
  if (!platoon.other_law())
    r.explanation +=
        " (GHR, m = 0: each car keeps v - kappa alpha G(s(t - tau)), which reduces the ring to its "
        "spacings; a speed kick moves it to a nearby uniform flow of GHR's continuum, about which the "
        "wave forms: docs/ring.md)";
  const double a_max = 0.25 * r.critical_spacing;  // a spacing excursion of a quarter of the spacing
  if (r.amplitude_coefficient && *r.amplitude_coefficient > 0)
    r.prediction_range = std::min(kPredictionRange * r.kappa_cr, std::pow(a_max / *r.amplitude_coefficient, 2));
  return r;
}

}  // namespace ccfm
