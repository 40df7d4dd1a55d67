#include "ccfm/linear/ring_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <utility>

#include <Eigen/Dense>

#include "ccfm/numerics/spectrum.hpp"

namespace ccfm {

namespace {

using cd = std::complex<double>;

// Writes the complex entry z as the real 2 x 2 block [[Re z, -Im z], [Im z, Re z]].
void put_block(Eigen::MatrixXd& M, Eigen::Index r, Eigen::Index c, cd z) {
  M(2 * r, 2 * c) += z.real();
  M(2 * r, 2 * c + 1) -= z.imag();
  M(2 * r + 1, 2 * c) += z.imag();
  M(2 * r + 1, 2 * c + 1) += z.real();
}

LinearDde with_delay(Eigen::MatrixXd A0, Eigen::MatrixXd A1, double tau) {
  LinearDde sys;
  sys.A0 = std::move(A0);
  if (tau == 0.0) {
    sys.A0 += A1;
  } else {
    sys.delays = {tau};
    sys.A = {std::move(A1)};
  }
  return sys;
}

// The scale of the ring's roots, for telling a neutral (zero) root from a slow one.
double root_scale(const std::vector<FollowerLoop>& loops) {
  double s = 1.0;
  for (const FollowerLoop& l : loops)
    s = std::max({s, std::abs(l.d.v) + std::abs(l.d.dv) + std::abs(l.d.v_now), std::sqrt(std::abs(l.d.s)),
                  l.lag > 0 ? 1.0 / l.lag : 0.0});
  return s;
}

struct Top {
  cd root;
  std::size_t neutral = 0;
  bool found = false;
  std::vector<cd> next;  // the rightmost few that are not neutral (root first): seeds for the modes between
};

// The rightmost root that is not neutral (|lambda| within rounding of 0), and how many were.
Top rightmost_dynamic(const LinearDde& sys, double zero_tol) {
  constexpr std::size_t kSeeds = 3;
  Top t;
  for (const CharacteristicRoot& r : characteristic_roots(sys)) {
    if (std::abs(r.lambda) <= zero_tol) {
      ++t.neutral;
      continue;
    }
    if (!t.found) {
      t.root = r.lambda;
      t.found = true;
    }
    if (t.next.size() < kSeeds) t.next.push_back(r.lambda);
  }
  return t;
}

// Mode theta's g and dg/dlambda at x; `reduced`: g / lambda (where the spacing
// is neutral or theta = 0, as ring_mode_system leaves that root out).
std::pair<cd, cd> mode_value(const FollowerLoop& l, double theta, bool reduced, cd x) {
  const LawPartials& d = l.d;
  const cd c = std::polar(1.0, -theta);
  const cd B = d.v - d.dv + c * d.dv, C = (c - 1.0) * d.s, E = std::exp(-x * l.tau);
  if (reduced) return {(1.0 + l.lag * x) * x - d.v_now - E * B, 1.0 + 2.0 * l.lag * x + l.tau * E * B};
  return {(1.0 + l.lag * x) * x * x - d.v_now * x - E * (B * x + C),
          2.0 * x + 3.0 * l.lag * x * x - d.v_now + l.tau * E * (B * x + C) - E * B};
}

// Newton's method on mode theta's g (reduced as ring_mode_system is) from
// `guess`; none unless it converges.
std::optional<cd> newton_on_mode(const FollowerLoop& l, double theta, cd guess) {
  const bool reduced = l.neutral_spacing() || theta == 0.0;
  cd x = guess;
  for (int it = 0; it < 40; ++it) {
    const auto [g, dg] = mode_value(l, theta, reduced, x);
    const cd step = g / dg;
    x -= step;
    if (!std::isfinite(x.real()) || !std::isfinite(x.imag())) return std::nullopt;
    if (std::abs(step) <= 1e-14 * std::max(1.0, std::abs(x))) return x;
  }
  return std::nullopt;
}

// Where the modes are many: the spectrum engine on kSampled of them (k = 0..4
// among them), and between two sampled modes the lower one's rightmost three
// roots (each and its conjugate, as its system holds both signs of theta)
// followed from mode to mode by Newton's method, 2 pi / N apart; the best mode
// is then confirmed by the engine.
constexpr std::size_t kAllModes = 128, kSampled = 32;

// The wave angle theta in (-pi, pi] of the root's mode: the winding of its
// eigenvector's spacings (speeds, when the spacing is neutral) round the ring,
// v_n / v_{n-1} = e^{i theta}. The eigenvector by two steps of inverse
// iteration on Delta near lambda.
double winding_angle(const LinearDde& sys, cd lambda, const std::vector<Eigen::Index>& column) {
  const Eigen::MatrixXcd D = characteristic_matrix(sys, lambda * (1.0 + 1e-10) + 1e-12);
  const Eigen::PartialPivLU<Eigen::MatrixXcd> lu(D);
  Eigen::VectorXcd v = Eigen::VectorXcd::Ones(D.rows());
  for (int it = 0; it < 3; ++it) {
    v = lu.solve(v);
    v /= v.norm();
  }
  const std::size_t N = column.size();
  double sum = 0.0;
  for (std::size_t n = 0; n < N; ++n) sum += std::arg(v(column[n]) / v(column[(n + N - 1) % N]));
  const double m = std::round(sum / (2 * std::numbers::pi));
  return 2 * std::numbers::pi * m / static_cast<double>(N);
}

}  // namespace

cd ring_mode_function(const FollowerLoop& loop, double theta, cd lambda) {
  return mode_value(loop, theta, false, lambda).first;
}

LinearDde ring_mode_system(const FollowerLoop& loop, double theta) {
  const LawPartials& d = loop.d;
  const double T = loop.lag;
  // Modes 0 and N / 2 are real (c = 1, -1): written as they are, not doubled.
  const bool real = std::abs(std::sin(theta)) < 1e-15;
  const cd c = real ? cd(std::cos(theta) > 0 ? 1.0 : -1.0) : std::polar(1.0, -theta);
  // Complex state order [y,] w [, a], as follower_system's; row `acc` takes the command.
  const bool with_y = !loop.neutral_spacing() && c != 1.0, with_a = T > 0.0;
  const Eigen::Index y = 0, w = with_y ? 1 : 0, a = w + 1;
  const Eigen::Index n = (with_y ? 1 : 0) + 1 + (with_a ? 1 : 0);
  const Eigen::Index dim = real ? n : 2 * n;
  Eigen::MatrixXd A0 = Eigen::MatrixXd::Zero(dim, dim), A1 = Eigen::MatrixXd::Zero(dim, dim);
  const auto put = [&](Eigen::MatrixXd& M, Eigen::Index r, Eigen::Index col, cd z) {
    if (real)
      M(r, col) += z.real();
    else
      put_block(M, r, col, z);
  };
  if (with_y) put(A0, y, w, c - 1.0);  // y' = w_{n-1} - w_n = (c - 1) w
  const Eigen::Index acc = with_a ? a : w;
  const double scale = with_a ? 1.0 / T : 1.0;
  if (with_a) {
    put(A0, w, a, 1.0);
    put(A0, a, a, -1.0 / T);
  }
  put(A0, acc, w, scale * d.v_now);
  put(A1, acc, w, scale * (d.v - d.dv + c * d.dv));
  if (with_y) put(A1, acc, y, scale * d.s);
  return with_delay(std::move(A0), std::move(A1), loop.tau);
}

LinearDde ring_system(const std::vector<FollowerLoop>& loops) {
  const std::size_t N = loops.size();
  const bool with_y =
      std::any_of(loops.begin(), loops.end(), [](const FollowerLoop& l) { return !l.neutral_spacing(); });
  std::vector<Eigen::Index> y(N), w(N), a(N, -1);
  Eigen::Index n = 0;
  for (std::size_t i = 0; i < N; ++i) {
    if (with_y) y[i] = n++;
    w[i] = n++;
    if (loops[i].lag > 0) a[i] = n++;
  }
  std::vector<double> delays;
  for (const FollowerLoop& l : loops)
    if (l.tau > 0 && std::find(delays.begin(), delays.end(), l.tau) == delays.end()) delays.push_back(l.tau);
  LinearDde sys;
  sys.A0 = Eigen::MatrixXd::Zero(n, n);
  sys.delays = delays;
  sys.A.assign(delays.size(), Eigen::MatrixXd::Zero(n, n));
  for (std::size_t i = 0; i < N; ++i) {
    const FollowerLoop& l = loops[i];
    const std::size_t prev = (i + N - 1) % N;  // car 1 follows car N
    if (with_y) {
      sys.A0(y[i], w[prev]) += 1.0;
      sys.A0(y[i], w[i]) -= 1.0;
    }
    const bool lagged = a[i] >= 0;
    const Eigen::Index acc = lagged ? a[i] : w[i];
    const double scale = lagged ? 1.0 / l.lag : 1.0;
    if (lagged) {
      sys.A0(w[i], a[i]) = 1.0;
      sys.A0(a[i], a[i]) = -1.0 / l.lag;
    }
    sys.A0(acc, w[i]) += scale * l.d.v_now;
    Eigen::MatrixXd& Ad =
        l.tau > 0 ? sys.A[static_cast<std::size_t>(std::find(delays.begin(), delays.end(), l.tau) - delays.begin())]
                  : sys.A0;
    if (with_y) Ad(acc, y[i]) += scale * l.d.s;
    Ad(acc, w[i]) += scale * (l.d.v - l.d.dv);
    Ad(acc, w[prev]) += scale * l.d.dv;
  }
  return sys;
}

namespace {

double mode_angle(std::size_t k, std::size_t N) {
  return 2 * std::numbers::pi * static_cast<double>(k) / static_cast<double>(N);
}

// Every mode k = 0..N/2 of a ring of identical cars `loop`: its rightmost few
// roots that are not neutral (both signs of theta: each as found). The
// spectrum engine takes every mode up to kAllModes of them, else kSampled
// (k = 0..4 among them) with the others followed by Newton (see kSampled).
struct ModeScan {
  std::vector<std::vector<cd>> roots;  // [k]
  std::size_t neutral = 0;
};
ModeScan scan_modes(const FollowerLoop& loop, std::size_t N, double zero_tol) {
  const std::size_t modes = N / 2 + 1;
  std::vector<std::size_t> sampled;
  for (std::size_t j = 0; j < std::min(modes, kSampled); ++j)
    sampled.push_back(modes <= kAllModes ? j : j * (modes - 1) / (kSampled - 1));
  if (modes <= kAllModes)
    for (std::size_t k = kSampled; k < modes; ++k) sampled.push_back(k);
  for (std::size_t k = 0; k <= std::min<std::size_t>(4, modes - 1); ++k) sampled.push_back(k);
  std::sort(sampled.begin(), sampled.end());
  sampled.erase(std::unique(sampled.begin(), sampled.end()), sampled.end());
  ModeScan scan;
  scan.roots.resize(modes);
  for (const std::size_t k : sampled) {
    const Top t = rightmost_dynamic(ring_mode_system(loop, mode_angle(k, N)), zero_tol);
    scan.neutral += t.neutral;
    scan.roots[k] = t.next;
  }
  for (std::size_t j = 0; j + 1 < sampled.size(); ++j) {
    std::vector<cd> branches;  // followed from mode to mode, 2 pi / N apart
    for (const cd seed : scan.roots[sampled[j]]) branches.insert(branches.end(), {seed, std::conj(seed)});
    for (std::size_t k = sampled[j] + 1; k < sampled[j + 1]; ++k) {
      std::vector<cd> next;
      for (const cd start : branches)
        if (const auto root = newton_on_mode(loop, mode_angle(k, N), start); root && std::abs(*root) > zero_tol)
          next.push_back(*root);
      scan.roots[k] = next;
      branches = std::move(next);
    }
  }
  return scan;
}

// log H_n(x) and its derivative for one loop: H = N / D written out (divided by
// lambda where the spacing is neutral, as H is), so that a product over the
// ring stays in range.
void add_log_transfer(const FollowerLoop& l, cd x, cd& L, cd& dL) {
  const LawPartials& d = l.d;
  const cd E = std::exp(-x * l.tau);
  const double b = d.v - d.dv;
  cd D, dD, Nq, dN;
  if (l.neutral_spacing()) {
    D = (1.0 + l.lag * x) * x - d.v_now - E * b;
    dD = 1.0 + 2.0 * l.lag * x + l.tau * E * b;
    Nq = E * d.dv;
    dN = -l.tau * Nq;
  } else {
    D = (1.0 + l.lag * x) * x * x - d.v_now * x - E * (b * x - d.s);
    dD = 2.0 * x + 3.0 * l.lag * x * x - d.v_now + l.tau * E * (b * x - d.s) - E * b;
    Nq = E * (d.dv * x + d.s);
    dN = -l.tau * Nq + E * d.dv;
  }
  L += std::log(Nq) - std::log(D);
  dL += dN / Nq - dD / D;
}

// Newton's method on the ring's prod_n H_n(lambda) = 1, as sum_n log H_n = 2 pi i m
// for the nearest integer m; none unless it converges.
std::optional<cd> newton_on_ring(const std::vector<FollowerLoop>& loops, cd x) {
  for (int it = 0; it < 60; ++it) {
    cd L = 0.0, dL = 0.0;
    for (const FollowerLoop& l : loops) add_log_transfer(l, x, L, dL);
    const cd r = L - cd(0.0, 2 * std::numbers::pi * std::round(L.imag() / (2 * std::numbers::pi)));
    const cd step = r / dL;
    x -= step;
    if (!std::isfinite(x.real()) || !std::isfinite(x.imag())) return std::nullopt;
    if (std::abs(step) <= 1e-13 * std::max(1.0, std::abs(x))) return x;
  }
  return std::nullopt;
}

FollowerLoop blend(const FollowerLoop& a, const FollowerLoop& b, double s) {
  const auto mix = [s](double x, double y) { return x + s * (y - x); };
  FollowerLoop l = b;
  l.d = {mix(a.d.s, b.d.s), mix(a.d.v, b.d.v), mix(a.d.dv, b.d.dv), mix(a.d.v_now, b.d.v_now)};
  l.tau = mix(a.tau, b.tau);
  l.lag = mix(a.lag, b.lag);
  return l;
}

// The ring's rightmost candidate, its mode and signed angle.
struct Critical {
  bool found = false;
  cd root;
  std::size_t k = 0;
  double theta = 0.0;  // signed: the mode whose g vanishes at the root with Im >= 0
};
void consider(Critical& c, std::size_t k, double theta, cd root) {
  if (c.found && !(root.real() > c.root.real())) return;
  c.found = true;
  c.k = k;
  // The candidate as the root with Im >= 0, of mode theta or (conjugated) -theta.
  c.root = root.imag() < 0 ? std::conj(root) : root;
  c.theta = root.imag() < 0 ? -theta : theta;
}

}  // namespace

RingAnalysis analyze_ring(const Platoon& platoon, const Road& road, const RingOptions& options) {
  RingAnalysis r;
  r.speed = road.speed;
  const std::vector<FollowerLoop> loops = follower_loops(platoon, road.speed);
  const std::size_t N = loops.size();
  double mean_spacing = 0.0;
  for (std::size_t i = 1; i <= N; ++i) {
    r.spacing.push_back(platoon.follower(i).headway);
    mean_spacing += r.spacing.back() / static_cast<double>(N);
  }
  r.identical =
      std::all_of(loops.begin(), loops.end(), [&](const FollowerLoop& l) { return same_dynamics(l, loops[0]); });
  const double zero_tol = 1e-9 * root_scale(loops);
  Critical c;
  // Which sign of theta a root of the pair's system belongs to: where g vanishes.
  const auto signed_angle = [&](const FollowerLoop& l, std::size_t k, cd x) {
    const double th = mode_angle(k, N);
    return std::abs(ring_mode_function(l, -th, x)) < std::abs(ring_mode_function(l, th, x)) ? -th : th;
  };
  r.method = r.identical ? "wave_numbers" : N <= options.full_loop_up_to ? "full_loop" : "continuation";
  if (r.identical) {
    const ModeScan scan = scan_modes(loops[0], N, zero_tol);
    r.neutral_roots = scan.neutral;
    for (std::size_t k = 0; k < scan.roots.size(); ++k)
      for (const cd x : scan.roots[k]) consider(c, k, signed_angle(loops[0], k, x), x);
    if (c.found) {  // the best mode's root from the engine, whichever way it was found
      const Top t = rightmost_dynamic(ring_mode_system(loops[0], mode_angle(c.k, N)), zero_tol);
      if (t.found) {
        c.found = false;
        consider(c, c.k, signed_angle(loops[0], c.k, t.root), t.root);
      }
    }
  } else if (N <= options.full_loop_up_to) {
    const LinearDde sys = ring_system(loops);
    const Top t = rightmost_dynamic(sys, zero_tol);
    r.neutral_roots = t.neutral;
    if (t.found) {
      // The winding of the spacings (or, when every spacing is neutral, of the speeds).
      const bool with_y =
          std::any_of(loops.begin(), loops.end(), [](const FollowerLoop& l) { return !l.neutral_spacing(); });
      std::vector<Eigen::Index> column;
      Eigen::Index idx = 0;
      for (const FollowerLoop& l : loops) {
        column.push_back(idx);  // y (or w when there is no y): the car's first state
        idx += (with_y ? 1 : 0) + 1 + (l.lag > 0 ? 1 : 0);
      }
      const cd x(t.root.real(), std::abs(t.root.imag()));
      const double theta = winding_angle(sys, x, column);
      consider(c,
               static_cast<std::size_t>(std::lround(std::abs(theta) * static_cast<double>(N) / (2 * std::numbers::pi))),
               theta, x);
    }
  } else {
    // Continuation from the ring of mean cars: each of its modes' rightmost
    // roots followed by Newton on prod H_n = 1 as the cars move from the mean
    // to their own (kHomotopySteps equal steps); a root keeps its mode's k.
    constexpr int kHomotopySteps = 16;
    FollowerLoop mean = loops[0];
    mean.d = {};
    mean.tau = mean.lag = 0.0;
    for (const FollowerLoop& l : loops) {
      const double w = 1.0 / static_cast<double>(N);
      mean.d = {mean.d.s + w * l.d.s, mean.d.v + w * l.d.v, mean.d.dv + w * l.d.dv, mean.d.v_now + w * l.d.v_now};
      mean.tau += w * l.tau;
      mean.lag += w * l.lag;
    }
    const ModeScan scan = scan_modes(mean, N, zero_tol);
    std::vector<std::vector<FollowerLoop>> stages(kHomotopySteps);
    for (int j = 0; j < kHomotopySteps; ++j)
      for (const FollowerLoop& l : loops) stages[j].push_back(blend(mean, l, (j + 1.0) / kHomotopySteps));
    for (std::size_t k = 0; k < scan.roots.size(); ++k)
      for (const cd seed : scan.roots[k]) {
        std::optional<cd> x = seed;
        for (int j = 0; j < kHomotopySteps && x; ++j) x = newton_on_ring(stages[j], *x);
        if (x && std::abs(*x) > zero_tol) consider(c, k, signed_angle(mean, k, seed), *x);
      }
  }
  if (!c.found) {
    // Nothing but neutral roots (a GHR ring of one car without lag): neutrally stable, not decaying.
    r.locally_stable = false;
    return r;
  }
  r.rightmost_root = c.root;
  r.critical_mode = c.k;
  r.convergence_rate = -r.rightmost_root.real();
  r.omega = r.rightmost_root.imag();
  r.locally_stable = r.rightmost_root.real() < 0;
  if (r.critical_mode > 0 && c.theta != 0.0) r.wave_speed = road.speed + mean_spacing * r.omega / c.theta;
  return r;
}

double ghr_ring_boundary_beta_tau(std::size_t N) {
  if (N < 2) return std::numeric_limits<double>::infinity();
  const double x = std::numbers::pi / static_cast<double>(N);
  return x / (2 * std::sin(x));
}

}  // namespace ccfm
