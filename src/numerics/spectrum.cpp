#include "ccfm/numerics/spectrum.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Eigenvalues>

namespace ccfm {

namespace {
using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;

// Chebyshev extremal points x_j = cos(j pi / N) on [-1, 1] and their
// differentiation matrix (Trefethen, Spectral Methods in MATLAB, cheb.m).
void chebyshev(int N, Eigen::VectorXd& x, Eigen::MatrixXd& D) {
  x.resize(N + 1);
  for (int j = 0; j <= N; ++j) x(j) = std::cos(kPi * j / N);
  Eigen::VectorXd c(N + 1);
  for (int j = 0; j <= N; ++j) c(j) = ((j == 0 || j == N) ? 2.0 : 1.0) * (j % 2 ? -1.0 : 1.0);
  D.setZero(N + 1, N + 1);
  for (int i = 0; i <= N; ++i)
    for (int j = 0; j <= N; ++j)
      if (i != j) D(i, j) = c(i) / c(j) / (x(i) - x(j));
  for (int i = 0; i <= N; ++i) D(i, i) = -D.row(i).sum();
}

// The Lagrange basis of the nodes x evaluated at s (barycentric form, weights
// (-1)^j halved at the ends: exact at the nodes, stable between them).
Eigen::VectorXd lagrange_at(const Eigen::VectorXd& x, double s) {
  const auto n = x.size();
  Eigen::VectorXd l = Eigen::VectorXd::Zero(n);
  for (Eigen::Index j = 0; j < n; ++j)
    if (s == x(j)) {
      l(j) = 1.0;
      return l;
    }
  double total = 0.0;
  for (Eigen::Index j = 0; j < n; ++j) {
    const double w = (j % 2 ? -1.0 : 1.0) * ((j == 0 || j == n - 1) ? 0.5 : 1.0);
    l(j) = w / (s - x(j));
    total += l(j);
  }
  return l / total;
}

// sigma_min of Delta with each row divided by the sum of its terms' magnitudes:
// a row-wise relative residual, so that a stiff row (a lag of 1e-6 s puts 1e6
// in A0) cannot make a non-root look converged.
double relative_residual(const LinearDde& sys, cd lambda) {
  Eigen::MatrixXcd D = characteristic_matrix(sys, lambda);
  const auto n = D.rows();
  for (Eigen::Index i = 0; i < n; ++i) {
    double scale = std::abs(lambda) + sys.A0.row(i).cwiseAbs().sum();
    for (std::size_t k = 0; k < sys.delays.size(); ++k)
      scale += sys.A[k].row(i).cwiseAbs().sum() * std::exp(-lambda.real() * sys.delays[k]);
    D.row(i) /= std::max(scale, 1e-300);
  }
  const Eigen::JacobiSVD<Eigen::MatrixXcd> svd(D);
  return svd.singularValues().minCoeff();
}

// Enough nodes that the rightmost roots are converged to well below Newton's
// basin (tested against Lambert W and the argument principle): 24 for one
// delay, more when the delays differ in scale (the grid spans tau_max).
int default_nodes(const LinearDde& sys) {
  double tmin = sys.max_delay();
  for (double t : sys.delays) tmin = std::min(tmin, t);
  const double spread = tmin > 0 ? sys.max_delay() / tmin : 1.0;
  return std::clamp(static_cast<int>(16 * std::sqrt(spread)), 16, 96);
}
}  // namespace

double LinearDde::max_delay() const {
  double t = 0.0;
  for (double d : delays) t = std::max(t, d);
  return t;
}

Eigen::MatrixXcd characteristic_matrix(const LinearDde& sys, cd lambda) {
  const auto n = static_cast<Eigen::Index>(sys.states());
  Eigen::MatrixXcd D = lambda * Eigen::MatrixXcd::Identity(n, n) - sys.A0.cast<cd>();
  for (std::size_t k = 0; k < sys.delays.size(); ++k) D -= std::exp(-lambda * sys.delays[k]) * sys.A[k].cast<cd>();
  return D;
}

Eigen::MatrixXcd characteristic_matrix_derivative(const LinearDde& sys, cd lambda) {
  const auto n = static_cast<Eigen::Index>(sys.states());
  Eigen::MatrixXcd D = Eigen::MatrixXcd::Identity(n, n);
  for (std::size_t k = 0; k < sys.delays.size(); ++k)
    D += sys.delays[k] * std::exp(-lambda * sys.delays[k]) * sys.A[k].cast<cd>();
  return D;
}

CharacteristicRoot polish_root(const LinearDde& sys, cd guess, double tolerance) {
  // Newton on det Delta: (det Delta)'/det Delta = trace(Delta^{-1} Delta').
  cd z = guess;
  for (int it = 0; it < 50; ++it) {
    const Eigen::MatrixXcd D = characteristic_matrix(sys, z);
    const Eigen::PartialPivLU<Eigen::MatrixXcd> lu(D);
    const cd tr = lu.solve(characteristic_matrix_derivative(sys, z)).trace();
    if (!std::isfinite(tr.real()) || !std::isfinite(tr.imag()) || tr == cd(0.0)) break;
    const cd step = 1.0 / tr;
    z -= step;
    if (!std::isfinite(z.real()) || !std::isfinite(z.imag())) return {guess, 1.0};
    if (std::abs(step) <= tolerance * (1.0 + std::abs(z))) break;
  }
  // A real system's real root stays real: drop the imaginary rounding.
  if (std::abs(z.imag()) <= 1e-12 * (1.0 + std::abs(z.real()))) z.imag(0.0);
  return {z, relative_residual(sys, z)};
}

std::vector<CharacteristicRoot> characteristic_roots(const LinearDde& sys, const SpectrumOptions& opt) {
  const auto n = static_cast<Eigen::Index>(sys.states());
  std::vector<cd> guesses;
  const double tmax = sys.max_delay();
  if (tmax <= 0) {
    Eigen::MatrixXd A = sys.A0;
    for (const auto& Ak : sys.A) A += Ak;
    const Eigen::EigenSolver<Eigen::MatrixXd> es(A, false);
    for (Eigen::Index j = 0; j < n; ++j) guesses.push_back(es.eigenvalues()(j));
  } else {
    const int N = opt.nodes > 0 ? opt.nodes : default_nodes(sys);
    Eigen::VectorXd x;
    Eigen::MatrixXd D;
    chebyshev(N, x, D);
    // Nodes theta_j = tmax (x_j - 1) / 2 on [-tmax, 0], theta_0 = 0. Block row 0
    // is the equation itself (A0 at theta = 0, A_k at the interpolant's value at
    // -tau_k); rows j >= 1 differentiate the interpolant (the semigroup's shift).
    const auto M = static_cast<Eigen::Index>(N + 1) * n;
    Eigen::MatrixXd G = Eigen::MatrixXd::Zero(M, M);
    G.block(0, 0, n, n) = sys.A0;
    for (std::size_t k = 0; k < sys.delays.size(); ++k) {
      const Eigen::VectorXd l = lagrange_at(x, 1.0 - 2.0 * sys.delays[k] / tmax);
      for (int m = 0; m <= N; ++m)
        if (l(m) != 0.0) G.block(0, m * n, n, n) += l(m) * sys.A[k];
    }
    const double scale = 2.0 / tmax;
    for (int j = 1; j <= N; ++j)
      for (int m = 0; m <= N; ++m)
        for (Eigen::Index s = 0; s < n; ++s) G(j * n + s, m * n + s) = scale * D(j, m);
    const Eigen::EigenSolver<Eigen::MatrixXd> es(G, false);
    for (Eigen::Index j = 0; j < M; ++j) guesses.push_back(es.eigenvalues()(j));
  }
  std::vector<CharacteristicRoot> roots;
  for (const cd g : guesses) {
    if (g.real() < opt.min_real - 1.0 - 0.5 * std::abs(opt.min_real)) continue;  // far left: not wanted
    if (g.imag() < -1e-9 * (1.0 + std::abs(g))) continue;                        // conjugates are added below
    const CharacteristicRoot r = polish_root(sys, g, opt.newton_tolerance);
    if (!(r.residual < 1e-9) || r.lambda.real() < opt.min_real) continue;
    roots.push_back(r);
    if (r.lambda.imag() != 0.0) roots.push_back({std::conj(r.lambda), r.residual});
  }
  std::sort(roots.begin(), roots.end(), [](const auto& a, const auto& b) {
    return a.lambda.real() != b.lambda.real() ? a.lambda.real() > b.lambda.real() : a.lambda.imag() > b.lambda.imag();
  });
  // Several eigenvalues polish to one root (a double root, or a spurious
  // eigenvalue's Newton path): keep one, the best-resolved.
  std::vector<CharacteristicRoot> out;
  for (const auto& r : roots) {
    bool dup = false;
    for (auto& o : out)
      if (std::abs(o.lambda - r.lambda) <= 1e-7 * (1.0 + std::abs(r.lambda))) {
        if (r.residual < o.residual) o = r;
        dup = true;
        break;
      }
    if (!dup) out.push_back(r);
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    return a.lambda.real() != b.lambda.real() ? a.lambda.real() > b.lambda.real() : a.lambda.imag() > b.lambda.imag();
  });
  return out;
}

namespace {
cd det_at(const LinearDde& sys, cd z) { return characteristic_matrix(sys, z).determinant(); }

// The change of arg det Delta from a to b, subdividing where it jumps by more
// than pi/4 (so that no half-turn is missed).
double phase_change(const LinearDde& sys, cd a, cd b, cd fa, cd fb, int depth) {
  const double d = std::arg(fb / fa);
  if (std::abs(d) < kPi / 4 || depth > 40) return d;
  const cd m = 0.5 * (a + b), fm = det_at(sys, m);
  return phase_change(sys, a, m, fa, fm, depth + 1) + phase_change(sys, m, b, fm, fb, depth + 1);
}
}  // namespace

int count_roots_in_box(const LinearDde& sys, double re_lo, double re_hi, double im_lo, double im_hi, int samples) {
  const cd corners[5] = {{re_lo, im_lo}, {re_hi, im_lo}, {re_hi, im_hi}, {re_lo, im_hi}, {re_lo, im_lo}};
  double total = 0.0;
  for (int e = 0; e < 4; ++e) {
    cd prev = corners[e], fprev = det_at(sys, prev);
    for (int s = 1; s <= samples; ++s) {
      const cd z = corners[e] + (corners[e + 1] - corners[e]) * (static_cast<double>(s) / samples);
      const cd fz = det_at(sys, z);
      total += phase_change(sys, prev, z, fprev, fz, 0);
      prev = z;
      fprev = fz;
    }
  }
  return static_cast<int>(std::lround(total / (2 * kPi)));
}

}  // namespace ccfm
