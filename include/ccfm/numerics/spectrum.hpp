#pragma once
// The rightmost characteristic roots of a linear system with discrete delays,
//   x'(t) = A0 x(t) + sum_k A_k x(t - tau_k),
// where no closed form exists (the actuator lag ends Lambert W). Method, as in
// DDE-BIFTOOL and TRACE-DDE (Breda, Maset, Vermiglio, SIAM J. Sci. Comput. 27,
// 2005): the infinitesimal generator of the solution semigroup is discretised
// by Chebyshev collocation on [-tau_max, 0]; its eigenvalues approximate the
// roots of det Delta(lambda) = 0, Delta(lambda) = lambda I - A0 - sum_k A_k
// e^{-lambda tau_k}, with spectral accuracy for the rightmost ones. Each is
// then polished by Newton's method on det Delta and kept with its residual.
#include <complex>
#include <vector>

#include <Eigen/Dense>

namespace ccfm {

struct LinearDde {
  Eigen::MatrixXd A0;              // n x n, the undelayed part
  std::vector<double> delays;      // tau_k > 0, s
  std::vector<Eigen::MatrixXd> A;  // A_k, n x n, one per delay
  std::size_t states() const { return static_cast<std::size_t>(A0.rows()); }
  double max_delay() const;
};

/// Delta(lambda) and its derivative I + sum_k tau_k A_k e^{-lambda tau_k}.
Eigen::MatrixXcd characteristic_matrix(const LinearDde& sys, std::complex<double> lambda);
Eigen::MatrixXcd characteristic_matrix_derivative(const LinearDde& sys, std::complex<double> lambda);

struct CharacteristicRoot {
  std::complex<double> lambda;  // 1/s
  /// sigma_min of Delta(lambda) with each row divided by the sum of its terms'
  /// magnitudes (|lambda| + sum_j |A0_ij| + sum_k sum_j |A_k,ij| |e^{-lambda tau_k}|):
  /// 0 for an exact root, ~1e-16 after polishing.
  double residual = 0.0;
};

struct SpectrumOptions {
  int nodes = 0;                    // Chebyshev nodes N (0: chosen from the system, see spectrum.cpp)
  double min_real = -1e300;         // keep roots with Re >= min_real only
  double newton_tolerance = 1e-14;  // relative step size at which Newton stops
};

/// The roots found, polished and distinct, rightmost first; complex roots
/// appear with their conjugates. A system without delays is an eigenproblem.
std::vector<CharacteristicRoot> characteristic_roots(const LinearDde& sys, const SpectrumOptions& opt = {});

/// Newton's method on det Delta from a starting guess (used for polishing and
/// for following a root as a parameter moves).
CharacteristicRoot polish_root(const LinearDde& sys, std::complex<double> guess, double tolerance = 1e-14);

/// The number of roots inside the rectangle [re_lo, re_hi] x [im_lo, im_hi]
/// by the argument principle on det Delta along its edges (an independent
/// check of the engine; `samples` points per edge, refined where the phase jumps).
int count_roots_in_box(const LinearDde& sys, double re_lo, double re_hi, double im_lo, double im_hi,
                       int samples = 2000);

}  // namespace ccfm
