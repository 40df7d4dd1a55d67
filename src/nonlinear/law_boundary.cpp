// The Hopf point of a platoon under a law with a spacing policy: the critical
// vehicle's pair at its isolated equilibrium (boundary.hpp, analyze_law_boundary).
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "ccfm/core/error.hpp"
#include "ccfm/linear/law_analysis.hpp"
#include "ccfm/nonlinear/boundary.hpp"
#include "ccfm/numerics/normal_form.hpp"
#include "nonlinear/hopf_cycle.hpp"
#include "nonlinear/law_pair.hpp"

namespace ccfm {

namespace {
using cd = std::complex<double>;

// d lambda / d kappa at a root of D(lambda; kappa) = P(lambda) - kappa Q(lambda)
// (law_critical.hpp), Q from the loop's partials per unit kappa.
cd root_sensitivity(const FollowerLoop& unit, double kappa, cd lambda) {
  const LawPartials& d = unit.d;
  const double e = d.v - d.dv;
  const cd E = std::exp(-lambda * unit.tau);
  const cd Q = d.v_now * lambda + E * (e * lambda - d.s);
  const cd dQ = d.v_now + E * e - unit.tau * E * (e * lambda - d.s);
  const cd dP = 2.0 * lambda + 3.0 * unit.lag * lambda * lambda;
  return Q / (dP - kappa * dQ);
}

FollowerLoop scaled(FollowerLoop loop, double c) {
  loop.d = {c * loop.d.s, c * loop.d.v, c * loop.d.dv, c * loop.d.v_now};
  return loop;
}
}  // namespace

BoundaryAnalysis analyze_law_boundary(const Platoon& platoon, double U) {
  const PlatoonLawLinear lin = analyze_law_linear(platoon, U);
  BoundaryAnalysis r;
  r.law = lin.law;
  if (!lin.critical_vehicle)
    throw InputError("no follower of this " + r.law +
                     " platoon loses stability as kappa grows (each is unstable at every small kappa, or stable at "
                     "every kappa: `ccfm analyze` shows kappa_cr = -): there is no Hopf boundary to analyse");
  r.kappa_cr = *lin.vehicles[*lin.critical_vehicle - 1].kappa_cr;
  for (const VehicleLawLinear& v : lin.vehicles)
    if (v.kappa_cr && *v.kappa_cr <= r.kappa_cr * (1.0 + kSharedBoundaryTolerance))
      r.critical_vehicles.push_back(v.index);
  r.critical_vehicle = r.critical_vehicles.front();
  const VehicleLawLinear& crit = lin.vehicles[r.critical_vehicle - 1];
  r.omega0 = *crit.omega0;
  r.period = 2 * std::numbers::pi / r.omega0;
  r.critical_spacing = crit.equilibrium_spacing;
  const double w = r.omega0, kappa = platoon.kappa();

  std::vector<FollowerLoop> unit = follower_loops(platoon, U);
  for (FollowerLoop& l : unit) l = scaled(l, 1.0 / kappa);
  r.alpha_prime = root_sensitivity(unit[r.critical_vehicle - 1], r.kappa_cr, cd(0.0, w)).real();

  const DdeSystem sys = std::visit(
      [&](const auto& lf) {
        return detail::law_pair_system(lf.law, lf.params[r.critical_vehicle - 1], r.kappa_cr, crit.equilibrium_spacing,
                                       U, crit.tau, crit.actuator_lag);
      },
      *platoon.other_law());
  r.c1 = hopf_normal_form(DdeForms(sys), w, 0).c1;
  r.mu2 = -r.c1.real() / r.alpha_prime;
  r.beta2 = 2 * r.c1.real();

  // Behind it, at kappa_cr: u_i = H_i u_{i-1}, v_i = (1 - H_i) u_{i-1}, from |u_k| = |v_k| = 1.
  r.forced_response.assign(1, 1.0);
  double u = 1.0;
  bool resonant = false;
  for (std::size_t i = r.critical_vehicle + 1; i <= platoon.size(); ++i) {
    const FollowerLoop loop = scaled(unit[i - 1], r.kappa_cr);
    const cd jw(0.0, w), D = characteristic_function(loop, jw);
    const double size = w * w * std::hypot(1.0, loop.lag * w) + std::abs(loop.d.v_now) * w +
                        std::hypot(loop.d.s, (loop.d.v - loop.d.dv) * w);
    if (!resonant && std::abs(D) <= kSharedBoundaryTolerance * size) {
      resonant = true;
      r.resonant_vehicles.push_back(i);
    }
    if (resonant || !std::isfinite(u)) {
      r.forced_response.push_back(std::nullopt);
      continue;
    }
    const cd H = speed_transfer(loop, jw);
    const double rel = u * std::abs(1.0 - H);
    r.forced_response.push_back(std::isfinite(rel) ? std::optional<double>(rel) : std::nullopt);
    u *= std::abs(H);
  }

  detail::classify_cycle(r);
  if (r.classification == BoundaryClass::Degenerate) {
    r.explanation =
        "The first Lyapunov coefficient vanishes (a law linear in its inputs, such as the linear ACC "
        "law, has no nonlinearity to saturate the oscillation): past kappa_cr it grows without bound "
        "until the model breaks down or a nonlinearity the law does not have would act.";
  } else {
    const bool super = r.classification == BoundaryClass::Supercritical;
    r.explanation = std::string(super ? "Supercritical Hopf: just past kappa_cr a stable limit cycle appears around "
                                        "the equilibrium, its relative-speed amplitude growing like "
                                        "K sqrt(kappa - kappa_cr)."
                                      : "Subcritical Hopf: an unstable limit cycle exists below kappa_cr; a "
                                        "disturbance larger than it grows there, and past kappa_cr the oscillation "
                                        "runs away (until the spacing reaches zero or the law saturates).") +
                    " The " + r.law +
                    " law has a spacing policy: the equilibrium s*(U) is isolated, so the "
                    "spacing oscillates about it and does not drift.";
  }
  const double a_max = 0.25 * std::min(U > 0 ? U : std::numeric_limits<double>::infinity(), w * r.critical_spacing);
  if (r.amplitude_coefficient && *r.amplitude_coefficient > 0)
    r.prediction_range = std::min(kPredictionRange * r.kappa_cr, std::pow(a_max / *r.amplitude_coefficient, 2));
  if (r.critical_vehicles.size() > 1)
    r.explanation +=
        " Several followers share this kappa_cr; the first one's pair does not depend on those behind "
        "it, so the numbers above hold for it as for a lone pair.";
  return r;
}

}  // namespace ccfm
