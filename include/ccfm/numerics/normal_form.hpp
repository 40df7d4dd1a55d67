#pragma once
// The centre-manifold normal form of a Hopf point of a delay differential
// equation x'(t) = F(x(t - tau_0), ..., x(t - tau_{J-1})), in the
// characteristic-matrix formulation (Kuznetsov; Janssens; Bosschaert et al.):
//   Delta(lambda) = lambda I - sum_j A_j e^{-lambda tau_j}
//   Delta(i w) q = 0,  p* Delta(i w) = 0,  p* Delta'(i w) q = 1,  phi(theta) = e^{i w theta} q
//   h20 = Delta(2 i w)^{-1} B(phi, phi),  h11 = Delta(0)^{-1} B(phi, conj phi)
//   c1  = 1/2 p* [C(phi, phi, conj phi) + B(conj phi, h20) + 2 B(phi, h11)]
// The Jacobians A_j and the forms B, C are exact: F is evaluated on Dual3 numbers.
#include <complex>
#include <cstddef>
#include <functional>
#include <vector>

#include <Eigen/Dense>

#include "ccfm/core/dual.hpp"
#include "ccfm/numerics/dde_system.hpp"

namespace ccfm {

/// Per-delay complex vectors: the value of a function of theta at theta = -tau_j.
using DelayedVector = std::vector<Eigen::VectorXcd>;

class DdeForms {
 public:
  explicit DdeForms(DdeSystem sys);
  const DdeSystem& system() const { return sys_; }
  const std::vector<Eigen::MatrixXd>& jacobians() const { return A_; }
  Eigen::MatrixXcd characteristic_matrix(std::complex<double> lambda) const;
  Eigen::MatrixXcd characteristic_derivative(std::complex<double> lambda) const;
  /// e^{lambda theta} v sampled at the delays.
  DelayedVector exponential(std::complex<double> lambda, const Eigen::VectorXcd& v) const;
  Eigen::VectorXcd B(const DelayedVector& a, const DelayedVector& b) const;
  Eigen::VectorXcd C(const DelayedVector& a, const DelayedVector& b, const DelayedVector& c) const;

 private:
  // D^k F at x* along real per-delay directions (k = number of non-null directions).
  Eigen::VectorXd derivative(const std::vector<Eigen::VectorXd>* a, const std::vector<Eigen::VectorXd>* b,
                             const std::vector<Eigen::VectorXd>* c, int mask) const;
  DdeSystem sys_;
  std::vector<Eigen::MatrixXd> A_;
};

struct HopfNormalForm {
  double omega = 0.0;
  Eigen::VectorXcd q, p;  // q(normalize) = 1; p* Delta'(i w) q = 1
  Eigen::VectorXcd h20, h11;
  std::complex<double> c1;
  double null_residual = 0.0;  // |Delta(i w) q| / |Delta(i w)|: how close i w is to a root
};

/// The normal form at the imaginary root i*omega. `continuum` lists states along
/// which Delta(0) is singular because every value is an equilibrium (headways):
/// h11 is solved on the other states and set to 0 on these.
HopfNormalForm hopf_normal_form(const DdeForms& forms, double omega, std::size_t normalize,
                                const std::vector<std::size_t>& continuum = {});

}  // namespace ccfm
