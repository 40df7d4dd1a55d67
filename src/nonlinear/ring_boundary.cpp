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
#include "ccfm/model/laws/ghr_kernel.hpp"
#include "ccfm/nonlinear/boundary.hpp"
#include "ccfm/numerics/normal_form.hpp"
#include "nonlinear/hopf_cycle.hpp"

namespace ccfm {

namespace {

double rightmost_re(const Platoon& p, const Road& road, double kappa) {
  return analyze_ring(p.with_kappa(kappa), road).rightmost_root.real();
}

// The ring as a DDE in the deviations from its uniform flow: spacings y_1..y_{N-1}
// (y_N = -(y_1 + ... + y_{N-1}): the length is held, which removes the neutral
// family of other lengths), speeds w_1..w_N and, with a lag, accelerations a_n:
//   y_n' = w_{n-1} - w_n,  a_n = kappa f(s_n + y_n, U + w_n, w_{n-1} - w_n, U + w_n(t))
// (all but the last at t - tau_n), w_n' = a_n, or T a_n' = cmd - a_n with a lag.
template <Law L>
DdeSystem ring_dde(const L& law, const std::vector<typename L::Params>& params, const Platoon& p, const Road& road,
                   double kappa) {
  const std::size_t N = p.size();
  DdeSystem s;
  s.delays = {0.0};
  std::vector<std::size_t> delay_of(N, 0), w(N), a(N, 0);
  std::vector<bool> lagged(N);
  for (std::size_t n = 0; n < N; ++n) {
    const double tau = p.follower(n + 1).tau;
    if (tau > 0) {
      auto it = std::find(s.delays.begin(), s.delays.end(), tau);
      delay_of[n] = static_cast<std::size_t>(it - s.delays.begin());
      if (it == s.delays.end()) s.delays.push_back(tau);
    }
  }
  std::size_t idx = N - 1;  // y_1..y_{N-1} first
  for (std::size_t n = 0; n < N; ++n) w[n] = idx++;
  for (std::size_t n = 0; n < N; ++n) {
    lagged[n] = p.follower(n + 1).actuator_lag > 0;
    if (lagged[n]) a[n] = idx++;
  }
  s.n = idx;
  s.equilibrium.assign(s.n, 0.0);
  std::vector<double> spacing(N), lag(N);
  for (std::size_t n = 0; n < N; ++n) {
    spacing[n] = p.follower(n + 1).headway;
    lag[n] = p.follower(n + 1).actuator_lag;
  }
  const double U = road.speed;
  s.rhs = [=, &law](const std::vector<std::vector<Dual3>>& x, std::vector<Dual3>& out) {
    const auto y = [&](std::size_t j, std::size_t n) {
      if (n + 1 < N) return x[j][n];
      Dual3 sum(0.0);
      for (std::size_t m = 0; m + 1 < N; ++m) sum = sum + x[j][m];
      return -sum;
    };
    for (std::size_t n = 0; n < N; ++n) {
      const std::size_t prev = (n + N - 1) % N, j = delay_of[n];
      if (n + 1 < N) out[n] = x[0][w[prev]] - x[0][w[n]];
      const LawInputs<Dual3> in{Dual3(spacing[n]) + y(j, n), Dual3(U) + x[j][w[n]], x[j][w[prev]] - x[j][w[n]],
                                Dual3(U) + x[0][w[n]]};
      const Dual3 cmd = Dual3(kappa) * law.acceleration(params[n], in);
      if (lagged[n]) {
        out[w[n]] = x[0][a[n]];
        out[a[n]] = (cmd - x[0][a[n]]) * Dual3(1.0 / lag[n]);
      } else {
        out[w[n]] = cmd;
      }
    }
  };
  return s;
}

// A GHR ring with m = 0 and no lag. Each car keeps v_n - kappa alpha_n G(s_n(t - tau_n))
// (G' = s^-l: the law is kappa alpha_n d/dt G(s_n(t - tau_n))), so the speeds follow
// from the spacings and the constants; at the uniform flow (U, b_n) the constants are
// U - kappa alpha_n G(b_n), and the spacings' deviations y_n obey
//   y_n' = kappa alpha_{n-1} [G(b_{n-1} + y_{n-1}) - G(b_{n-1})](t - tau_{n-1})
//        - kappa alpha_n [G(b_n + y_n) - G(b_n)](t - tau_n),
// y_N = -(y_1 + ... + y_{N-1}) (the length held). This removes GHR's continuum (every
// common speed, every spacing) by its invariants, and the equilibrium is isolated.
DdeSystem ghr_m0_ring_dde(const Platoon& p, double kappa) {
  const std::size_t N = p.size();
  DdeSystem s;
  s.delays = {0.0};
  std::vector<std::size_t> delay_of(N, 0);
  std::vector<double> gain(N), b(N);
  for (std::size_t n = 0; n < N; ++n) {
    const Vehicle& v = p.follower(n + 1);
    auto it = std::find(s.delays.begin(), s.delays.end(), v.tau);
    delay_of[n] = static_cast<std::size_t>(it - s.delays.begin());
    if (it == s.delays.end()) s.delays.push_back(v.tau);
    gain[n] = kappa * v.alpha;
    b[n] = v.headway;
  }
  s.n = N - 1;
  s.equilibrium.assign(s.n, 0.0);
  const double l = p.l();
  s.rhs = [=](const std::vector<std::vector<Dual3>>& x, std::vector<Dual3>& out) {
    const auto y = [&](std::size_t j, std::size_t n) {
      if (n + 1 < N) return x[j][n];
      Dual3 sum(0.0);
      for (std::size_t m = 0; m + 1 < N; ++m) sum = sum + x[j][m];
      return -sum;
    };
    // Car n's speed deviation kappa alpha_n [G(b_n + y_n) - G(b_n)], at its delay.
    const auto w = [&](std::size_t n) {
      const Dual3 g = headway_potential(l, Dual3(b[n]) + y(delay_of[n], n)) - Dual3(headway_potential(l, b[n]));
      return Dual3(gain[n]) * g;
    };
    for (std::size_t n = 0; n + 1 < N; ++n) out[n] = w((n + N - 1) % N) - w(n);
  };
  return s;
}

}  // namespace

BoundaryAnalysis analyze_ring_boundary(const Platoon& platoon, const Road& road) {
  if (!platoon.other_law()) {
    // GHR's equilibria are a continuum (every common speed, every spacing): with
    // m = 0 and no lag its invariants reduce the ring to the spacings, else not.
    const char* why = platoon.m() != 0.0   ? "m != 0 (the speed's power ties the cycle to the continuum of speeds)"
                      : platoon.has_lag()  ? "an actuator lag"
                      : platoon.size() < 2 ? "a single car (its spacing is the ring's length for ever)"
                                           : nullptr;
    if (why)
      throw InputError(std::string("hopf on a GHR ring is written for m = 0 without lag, where each car's "
                                   "v - kappa alpha G(s(t - tau)) is conserved and the ring reduces to its "
                                   "spacings; this ring has ") +
                       why + " (`ccfm analyze` gives its linear verdict)");
  }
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

  const DdeSystem sys =
      platoon.other_law()
          ? std::visit([&](const auto& lf) { return ring_dde(lf.law, lf.params, platoon, road, r.kappa_cr); },
                       *platoon.other_law())
          : ghr_m0_ring_dde(platoon, r.kappa_cr);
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
