#include "ccfm/linear/law_critical.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <vector>

#include "ccfm/numerics/spectrum.hpp"

namespace ccfm {

namespace {
using cd = std::complex<double>;

FollowerLoop scaled(FollowerLoop loop, double c) {
  loop.d = {c * loop.d.s, c * loop.d.v, c * loop.d.dv, c * loop.d.v_now};
  return loop;
}

bool stable(const FollowerLoop& loop) {
  return characteristic_roots(follower_system(loop)).front().lambda.real() < 0.0;
}

// P conj(Q) at jw (see the header): its imaginary part vanishes at a crossing.
// In real arithmetic: P = -w^2 - j T w^3, Q = (s e w - c f_s) + j (f_vnow w + c e w + s f_s)
// with c, s = cos, sin(w tau) and e = f_v - f_dv.
cd p_conj_q(const FollowerLoop& loop, double w) {
  const LawPartials& d = loop.d;
  const double c = std::cos(w * loop.tau), s = std::sin(w * loop.tau), e = d.v - d.dv;
  const double pr = -w * w, pi = -loop.lag * w * w * w;
  const double qr = s * e * w - c * d.s, qi = d.v_now * w + c * e * w + s * d.s;
  return {pr * qr + pi * qi, pi * qr - pr * qi};
}
double gain_at(const FollowerLoop& loop, double w) {
  const LawPartials& d = loop.d;
  const cd jw(0.0, w);
  const cd P = (1.0 + loop.lag * jw) * jw * jw;
  const cd Q = d.v_now * jw + std::exp(-jw * loop.tau) * ((d.v - d.dv) * jw - d.s);
  return std::abs(P) / std::abs(Q);
}

// The real roots x > 0 of a3 x^3 + a2 x^2 + a1 x + a0, each by bisection on an
// interval where the polynomial is monotone (split at its critical points).
std::vector<double> positive_roots(double a3, double a2, double a1, double a0) {
  const std::array<double, 4> c{a3, a2, a1, a0};
  std::size_t lead = 0;
  while (lead < 3 && c[lead] == 0.0) ++lead;
  if (lead == 3) return {};
  double top = 1.0;  // Cauchy's bound on the roots' moduli
  for (std::size_t i = lead + 1; i < 4; ++i) top = std::max(top, 1.0 + std::abs(c[i] / c[lead]));
  const auto p = [&](double x) { return ((a3 * x + a2) * x + a1) * x + a0; };
  // The critical points, where p' = 3 a3 x^2 + 2 a2 x + a1 vanishes, split (0, top) into monotone pieces.
  std::vector<double> cuts{0.0, top};
  if (a3 != 0.0) {
    const double disc = 4 * a2 * a2 - 12 * a3 * a1;
    if (disc >= 0)
      for (const double s : {-1.0, 1.0}) cuts.push_back((-2 * a2 + s * std::sqrt(disc)) / (6 * a3));
  } else if (a2 != 0.0) {
    cuts.push_back(-a1 / (2 * a2));
  }
  std::erase_if(cuts, [&](double x) { return !(x >= 0 && x <= top); });
  std::sort(cuts.begin(), cuts.end());
  std::vector<double> out;
  for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
    double lo = cuts[k], hi = cuts[k + 1];
    const double plo = p(lo), phi = p(hi);
    if (plo == 0.0 && lo > 0) out.push_back(lo);
    if (!(plo * phi < 0)) continue;
    for (int it = 0; it < 200 && hi - lo > 1e-16 * hi; ++it) {
      const double mid = 0.5 * (lo + hi);
      ((p(mid) > 0) == (plo > 0) ? lo : hi) = mid;
    }
    out.push_back(0.5 * (lo + hi));
  }
  return out;
}
}  // namespace

std::optional<Crossing> critical_gain_scale(const FollowerLoop& loop) {
  const LawPartials& d = loop.d;
  const double A = std::abs(d.v_now) + std::abs(d.v - d.dv), S = std::abs(d.s);
  const double ref = std::sqrt(S) + A;
  if (!(ref > 0)) return std::nullopt;
  // |P| >= w^2 and |Q| <= A w + S: no crossing at w has c below w^2 / (A w + S).
  const auto lower_bound = [&](double w) { return w * w / (A * w + S); };
  constexpr double kMaxScale = 1e12;
  std::optional<Crossing> best;
  const double max_step = loop.tau > 0 ? 0.05 / loop.tau : std::numeric_limits<double>::infinity();
  double w0 = 1e-6 * ref, f0 = p_conj_q(loop, w0).imag();
  for (std::size_t k = 0; k < 4000000; ++k) {
    const double w1 = w0 + std::min(0.003 * w0, max_step), f1 = p_conj_q(loop, w1).imag();
    if (f0 * f1 <= 0 && f0 != f1) {
      double lo = w0, hi = w1, flo = f0;
      for (int it = 0; it < 200 && hi - lo > 1e-15 * hi; ++it) {
        const double mid = 0.5 * (lo + hi), fm = p_conj_q(loop, mid).imag();
        if ((fm > 0) == (flo > 0)) {
          lo = mid;
          flo = fm;
        } else {
          hi = mid;
        }
      }
      const double w = 0.5 * (lo + hi);
      if (p_conj_q(loop, w).real() > 0) {
        const double c = gain_at(loop, w);
        if (!best || c < best->value) best = Crossing{c, w};
      }
    }
    w0 = w1;
    f0 = f1;
    if (lower_bound(w0) > (best ? best->value : kMaxScale)) break;
  }
  // Below the first crossing no root meets the axis: stability there is that of any c in (0, c_cr).
  if (!best || !stable(scaled(loop, 0.5 * best->value))) return std::nullopt;
  return best;
}

std::optional<Crossing> critical_loop_delay(const FollowerLoop& loop) {
  FollowerLoop undelayed = loop;
  undelayed.tau = 0.0;
  if (!stable(undelayed)) return std::nullopt;
  const LawPartials& d = loop.d;
  const double T = loop.lag, e = d.v - d.dv;
  std::optional<Crossing> best;
  for (const double x : positive_roots(T * T, 1 + 2 * T * d.v_now, d.v_now * d.v_now - e * e, -d.s * d.s)) {
    const double w = std::sqrt(x);
    const cd jw(0.0, w);
    const cd N = (1.0 + T * jw) * jw * jw - d.v_now * jw, M = e * jw - d.s;
    if (std::abs(M) == 0.0) continue;
    double theta = -std::arg(N / M);
    if (theta < 0) theta += 2 * std::numbers::pi;
    const double tau = theta / w;
    if (!best || tau < best->value) best = Crossing{tau, w};
  }
  return best;
}

}  // namespace ccfm
