#include "ccfm/linear/ring_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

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
};

// The rightmost root that is not neutral (|lambda| within rounding of 0), and how many were.
Top rightmost_dynamic(const LinearDde& sys, double zero_tol) {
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
  }
  return t;
}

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
  const LawPartials& d = loop.d;
  const cd c = std::polar(1.0, -theta), E = std::exp(-lambda * loop.tau);
  return (1.0 + loop.lag * lambda) * lambda * lambda - d.v_now * lambda -
         E * ((d.v - d.dv + c * d.dv) * lambda + (c - 1.0) * d.s);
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

RingAnalysis analyze_ring(const Platoon& platoon, const Road& road) {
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
  double theta = 0.0;  // the critical mode's, signed so that its root has Im >= 0
  bool found = false;
  if (r.identical) {
    for (std::size_t k = 0; k <= N / 2; ++k) {
      const double th = 2 * std::numbers::pi * static_cast<double>(k) / static_cast<double>(N);
      const Top t = rightmost_dynamic(ring_mode_system(loops[0], th), zero_tol);
      r.neutral_roots += t.neutral;
      if (t.found && (!found || t.root.real() > r.rightmost_root.real())) {
        found = true;
        r.rightmost_root = t.root;
        r.critical_mode = k;
        theta = th;
      }
    }
    if (found) {
      const cd lam(r.rightmost_root.real(), std::abs(r.rightmost_root.imag()));
      // The mode's system holds theta and -theta: the root belongs to the one where g vanishes.
      if (std::abs(ring_mode_function(loops[0], -theta, lam)) < std::abs(ring_mode_function(loops[0], theta, lam)))
        theta = -theta;
    }
  } else {
    const LinearDde sys = ring_system(loops);
    const Top t = rightmost_dynamic(sys, zero_tol);
    r.neutral_roots = t.neutral;
    if (t.found) {
      found = true;
      r.rightmost_root = t.root;
      // The winding of the spacings (or, when every spacing is neutral, of the speeds).
      const bool with_y =
          std::any_of(loops.begin(), loops.end(), [](const FollowerLoop& l) { return !l.neutral_spacing(); });
      std::vector<Eigen::Index> column;
      Eigen::Index idx = 0;
      for (const FollowerLoop& l : loops) {
        column.push_back(idx);  // y (or w when there is no y): the car's first state
        idx += (with_y ? 1 : 0) + 1 + (l.lag > 0 ? 1 : 0);
      }
      theta = winding_angle(sys, cd(t.root.real(), std::abs(t.root.imag())), column);
      r.critical_mode =
          static_cast<std::size_t>(std::lround(std::abs(theta) * static_cast<double>(N) / (2 * std::numbers::pi)));
    }
  }
  if (!found) {
    // Nothing but neutral roots (a GHR ring of one car without lag): neutrally stable, not decaying.
    r.locally_stable = false;
    return r;
  }
  r.rightmost_root = {r.rightmost_root.real(), std::abs(r.rightmost_root.imag())};
  r.convergence_rate = -r.rightmost_root.real();
  r.omega = r.rightmost_root.imag();
  r.locally_stable = r.rightmost_root.real() < 0;
  if (r.critical_mode > 0 && theta != 0.0) r.wave_speed = road.speed + mean_spacing * r.omega / theta;
  return r;
}

}  // namespace ccfm
