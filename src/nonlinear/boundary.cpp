#include "ccfm/nonlinear/boundary.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "ccfm/core/error.hpp"
#include "ccfm/linear/delay_loop.hpp"
#include "ccfm/model/laws/ghr_kernel.hpp"
#include "nonlinear/ghr_pair.hpp"
#include "nonlinear/hopf_cycle.hpp"
#include "sim/actuator_lag.hpp"

namespace ccfm {

namespace {
constexpr double kPi = std::numbers::pi;
using cd = std::complex<double>;
using detail::headway_system;
using detail::speed_system;
}  // namespace

std::string to_string(BoundaryClass c) {
  switch (c) {
    case BoundaryClass::Elliptic: return "elliptic";
    case BoundaryClass::Hyperbolic: return "hyperbolic";
    case BoundaryClass::Supercritical: return "supercritical";
    case BoundaryClass::Subcritical: return "subcritical";
    case BoundaryClass::Degenerate: return "degenerate";
  }
  return "?";
}

DdeSystem pair_system(const Vehicle& v, double m, double l, double kappa, double U) {
  DdeSystem s;
  s.n = 2;  // (v, y), and a third state, the acceleration, with a lag
  s.delays = {0.0, v.tau};
  s.equilibrium = {0.0, 0.0};
  const double gain = kappa * v.alpha, b = v.headway;
  const Power pm(m), pl(l);
  s.rhs = [=](const std::vector<std::vector<Dual3>>& x, std::vector<Dual3>& out) {
    const Dual3 &vd = x[1][0], &yd = x[1][1];
    // The follower's speed is U - v and its headway b + y; the leader sits at (U, b ahead).
    out[0] = -ccfm_acceleration<Dual3>(gain, pm, pl, Dual3(U) - vd, Dual3(U), Dual3(0.0) - yd - Dual3(b), Dual3(0.0));
    out[1] = x[0][0];
  };
  return detail::with_actuator_lag(std::move(s), v.actuator_lag, 0);
}

DdeSystem platoon_system(const Platoon& p, double kappa, double U) {
  p.require_ghr("the platoon's DDE system");
  DdeSystem s;
  const std::size_t N = p.size();
  s.n = 2 * N;
  s.delays = {0.0};
  std::vector<std::size_t> dj(N + 1, 0);
  for (std::size_t i = 1; i <= N; ++i) {
    const double tau = p.follower(i).tau;
    auto it = std::find(s.delays.begin(), s.delays.end(), tau);
    dj[i] = static_cast<std::size_t>(it - s.delays.begin());
    if (it == s.delays.end()) s.delays.push_back(tau);
  }
  // A lagged follower's acceleration is one more state, after all the (v, y) pairs.
  std::vector<std::size_t> acc_state(N + 1, 0);
  std::vector<double> lag(N + 1, 0.0);
  for (std::size_t i = 1; i <= N; ++i)
    if ((lag[i] = p.follower(i).actuator_lag) > 0) acc_state[i] = s.n++;
  s.equilibrium.assign(s.n, 0.0);
  const Power pm(p.m()), pl(p.l());
  std::vector<double> gain(N + 1), b(N + 1);
  for (std::size_t i = 1; i <= N; ++i) gain[i] = kappa * p.follower(i).alpha, b[i] = p.follower(i).headway;
  s.rhs = [=](const std::vector<std::vector<Dual3>>& x, std::vector<Dual3>& out) {
    // a_i from the states at t - tau_i; u_i = U - (v_1 + ... + v_i).
    auto accel = [&](std::size_t i) {
      const auto& xs = x[dj[i]];
      Dual3 u = Dual3(U);
      for (std::size_t j = 1; j <= i; ++j) u -= xs[2 * (j - 1)];
      const Dual3& v = xs[2 * (i - 1)];
      const Dual3 h = Dual3(b[i]) + xs[2 * (i - 1) + 1];
      return ccfm_acceleration<Dual3>(gain[i], pm, pl, u, u + v, Dual3(0.0), h);
    };
    Dual3 prev(0.0);  // the leader does not accelerate
    for (std::size_t i = 1; i <= N; ++i) {
      Dual3 ai = accel(i);
      if (lag[i] > 0) {  // T a_i' = a_cmd - a_i
        out[acc_state[i]] = (ai - x[0][acc_state[i]]) * Dual3(1.0 / lag[i]);
        ai = x[0][acc_state[i]];
      }
      out[2 * (i - 1)] = prev - ai;              // v_i' = a_{i-1} - a_i
      out[2 * (i - 1) + 1] = x[0][2 * (i - 1)];  // y_i' = v_i
      prev = ai;
    }
  };
  return s;
}

namespace {
// Every follower with a delay whose kappa_cr = pi/(2 beta* tau) is the smallest
// within kSharedBoundaryTolerance, front to back.
std::vector<std::size_t> find_critical_vehicles(const Platoon& p, double U, double& kappa_cr) {
  kappa_cr = std::numeric_limits<double>::infinity();
  std::vector<double> kc(p.size() + 1, std::numeric_limits<double>::infinity());
  for (std::size_t i = 1; i <= p.size(); ++i)
    if (p.follower(i).tau > 0)
      kappa_cr =
          std::min(kappa_cr, kc[i] = critical_kappa(p.beta_star(i, U), p.follower(i).tau, p.follower(i).actuator_lag));
  std::vector<std::size_t> out;
  for (std::size_t i = 1; i <= p.size(); ++i)
    if (std::isfinite(kc[i]) && kc[i] <= kappa_cr * (1.0 + kSharedBoundaryTolerance)) out.push_back(i);
  return out;
}

// The forced response behind vehicle k at frequency w with the gains at kappa:
// u_i = H_i u_{i-1} and v_i = (1 - H_i) u_{i-1}, from |u_k| = |v_k| = 1 (nothing
// ahead of k moves). One pass, O(N).
void forced_response(const Platoon& p, double U, double kappa, std::size_t k, double w, BoundaryAnalysis& r) {
  r.forced_response.assign(1, 1.0);
  double u = 1.0;  // |u_{i-1}| per unit |v_k|
  bool resonant = false;
  const cd s(0.0, w);
  for (std::size_t i = k + 1; i <= p.size(); ++i) {
    const Vehicle& v = p.follower(i);
    const double g = kappa * p.beta_star(i, U);
    const cd ge = g * std::exp(cd(0.0, -w * v.tau));
    const cd own = v.actuator_lag * s * s + s;  // T s^2 + s
    const cd den = own + ge;
    // T s^2 + s + g e^{-s tau} vanishes at s = i w only where vehicle i has a root there: resonance.
    if (!resonant && std::abs(den) <= kSharedBoundaryTolerance * (w + g)) {
      resonant = true;
      r.resonant_vehicles.push_back(i);
    }
    if (resonant || !std::isfinite(u)) {
      r.forced_response.push_back(std::nullopt);
      continue;
    }
    const double rel = u * std::abs(own / den);
    r.forced_response.push_back(std::isfinite(rel) ? std::optional<double>(rel) : std::nullopt);
    u *= std::abs(ge / den);
  }
}

std::string list_of(const std::vector<std::size_t>& v, std::size_t max_shown = 6) {
  std::string out;
  for (std::size_t j = 0; j < v.size() && j < max_shown; ++j) out += (j ? ", " : "") + std::to_string(v[j]);
  if (v.size() > max_shown) out += ", ... " + std::to_string(v.back()) + " (" + std::to_string(v.size()) + " in all)";
  return out;
}
}  // namespace

BoundaryAnalysis analyze_boundary(const Platoon& platoon, double U) {
  if (platoon.other_law()) return analyze_law_boundary(platoon, U);
  BoundaryAnalysis r;
  r.critical_vehicles = find_critical_vehicles(platoon, U, r.kappa_cr);
  if (r.critical_vehicles.empty())
    throw InputError(
        "no follower has a reaction delay (every tau = 0): the platoon is stable at every kappa and has "
        "no Hopf boundary to analyse");
  r.critical_vehicle = r.critical_vehicles.front();
  const Vehicle& veh = platoon.follower(r.critical_vehicle);
  r.critical_spacing = veh.headway;
  const double m = platoon.m(), l = platoon.l(), tau = veh.tau, b = veh.headway, T = veh.actuator_lag;
  r.omega0 = hopf_frequency(tau, T);
  r.period = 2 * kPi / r.omega0;
  const double w = r.omega0, wt2 = w * w * tau * tau;
  r.alpha_prime = hopf_transversality(tau, r.kappa_cr, T);
  // -d Re(lambda) / d headway: beta* ~ b^-l, so it is kappa_cr l alpha' / b (the
  // paper's closed form for T = 0).
  r.g = T == 0.0 ? l * w * w * tau / (b * (1 + wt2)) : r.kappa_cr * l * r.alpha_prime / b;
  r.mean_relative_speed_coefficient = m / (2 * U);
  r.headway_drift_coefficient = m / (2 * U);

  // c1 where it is well defined, in the coordinates where it is.
  if (l == 0.0) {
    const DdeForms f(speed_system(veh, m, r.kappa_cr, U));
    r.c1 = hopf_normal_form(f, w, 0).c1;
  } else if (m == 0.0) {
    const DdeForms f(headway_system(veh, l, r.kappa_cr));
    // q_z = 1 there; the relative speed is z', so q_v = i w: rescale to q_v = 1.
    r.c1 = hopf_normal_form(f, w, 0).c1 / (w * w);
  } else {
    const DdeForms f(pair_system(veh, m, l, r.kappa_cr, U));
    r.c1 = hopf_normal_form(f, w, 0, {1}).c1;
    r.c1_convention = true;
  }
  r.mu2 = -r.c1.real() / r.alpha_prime;
  r.beta2 = 2 * r.c1.real();

  forced_response(platoon, U, r.kappa_cr, r.critical_vehicle, w, r);

  if (m == 0.0 && l == 0.0) {
    r.classification = BoundaryClass::Degenerate;
    r.explanation =
        "m = l = 0: the model is linear (a = kappa alpha (u_{i-1} - u_i)), so there is no nonlinear "
        "saturation: past kappa_cr the oscillation grows exponentially without bound.";
  } else if (m == 0.0 || l == 0.0) {
    r.headway_drifts = l == 0.0;
    detail::classify_cycle(r);
    if (r.classification == BoundaryClass::Degenerate) {
      r.explanation = "The first Lyapunov coefficient vanishes: the Hopf point is degenerate at this order.";
    } else {
      const bool super = r.classification == BoundaryClass::Supercritical;
      r.explanation = std::string(super ? "Supercritical Hopf: just past kappa_cr a stable limit cycle appears, "
                                          "its relative-speed amplitude growing like K sqrt(kappa - kappa_cr)."
                                        : "Subcritical Hopf: an unstable limit cycle exists below kappa_cr; past it "
                                          "the oscillation runs away (until the headway reaches zero).") +
                      (l == 0.0 ? " With l = 0 the speeds decouple from the headway, which drifts for ever at "
                                  "m A^2/(2U) per unit time while the cycle lasts."
                                : " With m = 0, v + alpha G(headway) is conserved, so the cycle lives on one "
                                  "level set and the headway stays bounded.");
    }
  } else if (m * l > 0) {
    r.classification = BoundaryClass::Elliptic;
    r.headway_drifts = true;
    r.peak_amplitude_slope = r.alpha_prime * std::sqrt(1.0 / (r.g * r.headway_drift_coefficient));
    r.headway_shift_slope = 2 * r.alpha_prime / r.g;
    r.explanation =
        "No limit cycle (m l > 0): every spacing with equal speeds is an equilibrium. Past kappa_cr the "
        "oscillation grows, but its mean relative speed m A^2/(2U) widens the critical headway, which "
        "lowers beta* until the pair is stable again: the oscillation peaks (A_peak grows linearly in "
        "kappa - kappa_cr) and dies out at a stable equilibrium with a larger headway.";
  } else {
    r.classification = BoundaryClass::Hyperbolic;
    r.headway_drifts = true;
    r.explanation =
        "No limit cycle (m l < 0): the oscillation shifts the headway in the direction that makes the "
        "pair less stable, so it runs away, usually until the model breaks down (headway -> 0).";
  }
  // Where the prediction stops meaning anything: an amplitude comparable with the
  // speed (the car would stop or reverse) or a spacing excursion comparable with the
  // headway (a collision) is outside any expansion about the equilibrium.
  const double a_max = 0.25 * std::min(U > 0 ? U : std::numeric_limits<double>::infinity(), w * b);
  const double by_order = kPredictionRange * r.kappa_cr;
  if (r.amplitude_coefficient && *r.amplitude_coefficient > 0)
    r.prediction_range = std::min(by_order, std::pow(a_max / *r.amplitude_coefficient, 2));
  else if (r.peak_amplitude_slope && *r.peak_amplitude_slope > 0)
    r.prediction_range = std::min(by_order, a_max / *r.peak_amplitude_slope);
  if (r.critical_vehicles.size() > 1) {
    r.explanation += " Several followers share this kappa_cr (vehicles " + list_of(r.critical_vehicles) +
                     "): the platoon's critical roots are repeated. The first critical vehicle's subsystem does "
                     "not depend on those behind it, so the numbers above (its normal form) hold for it as for a "
                     "lone pair; each other critical vehicle is at its own Hopf point too";
    if (!r.resonant_vehicles.empty())
      r.explanation += ", and from vehicle " + std::to_string(r.resonant_vehicles.front()) +
                       " on (same frequency) it is driven at resonance by the oscillation ahead: linear theory gives "
                       "no finite forced response there (null), the oscillation reaching it grows in time before its "
                       "own nonlinearity limits it";
    r.explanation += ".";
    if (r.classification == BoundaryClass::Elliptic && !r.resonant_vehicles.empty())
      r.explanation +=
          " Simulated just past kappa_cr, the oscillation grows down the platoon (each resonant vehicle "
          "adds a factor of time, t^(j-1) down a chain of j: the tail peaks first and highest), and "
          "every critical vehicle settles at a wider headway than the one ahead of it.";
  }
  return r;
}

}  // namespace ccfm
