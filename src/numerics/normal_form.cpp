#include "ccfm/numerics/normal_form.hpp"

#include <algorithm>
#include <stdexcept>

namespace ccfm {

namespace {
using cd = std::complex<double>;
constexpr cd kI(0.0, 1.0);

std::vector<Eigen::VectorXd> part(const DelayedVector& v, bool imag) {
  std::vector<Eigen::VectorXd> r;
  for (const auto& x : v) r.push_back(imag ? Eigen::VectorXd(x.imag()) : Eigen::VectorXd(x.real()));
  return r;
}

Eigen::VectorXcd null_vector(const Eigen::MatrixXcd& M) {
  Eigen::JacobiSVD<Eigen::MatrixXcd> svd(M, Eigen::ComputeFullV);
  return svd.matrixV().col(M.cols() - 1);
}
}  // namespace

DdeForms::DdeForms(DdeSystem sys) : sys_(std::move(sys)) {
  if (sys_.equilibrium.size() != sys_.n || sys_.delays.empty() || !sys_.rhs)
    throw std::invalid_argument("DdeForms: inconsistent system");
  const std::size_t J = sys_.delays.size();
  A_.assign(J, Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(sys_.n), static_cast<Eigen::Index>(sys_.n)));
  std::vector<std::vector<Dual3>> x(J, std::vector<Dual3>(sys_.n));
  std::vector<Dual3> out(sys_.n);
  for (std::size_t j = 0; j < J; ++j)
    for (std::size_t s = 0; s < sys_.n; ++s) {
      for (std::size_t jj = 0; jj < J; ++jj)
        for (std::size_t ss = 0; ss < sys_.n; ++ss) x[jj][ss] = Dual3(sys_.equilibrium[ss]);
      x[j][s] = Dual3::variable(sys_.equilibrium[s], 1.0, 0.0, 0.0);
      sys_.rhs(x, out);
      for (std::size_t r = 0; r < sys_.n; ++r)
        A_[j](static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(s)) = out[r][1];
    }
}

Eigen::MatrixXcd DdeForms::characteristic_matrix(cd lambda) const {
  const auto n = static_cast<Eigen::Index>(sys_.n);
  Eigen::MatrixXcd D = lambda * Eigen::MatrixXcd::Identity(n, n);
  for (std::size_t j = 0; j < A_.size(); ++j) D -= A_[j].cast<cd>() * std::exp(-lambda * sys_.delays[j]);
  return D;
}

Eigen::MatrixXcd DdeForms::characteristic_derivative(cd lambda) const {
  const auto n = static_cast<Eigen::Index>(sys_.n);
  Eigen::MatrixXcd D = Eigen::MatrixXcd::Identity(n, n);
  for (std::size_t j = 0; j < A_.size(); ++j)
    D += sys_.delays[j] * A_[j].cast<cd>() * std::exp(-lambda * sys_.delays[j]);
  return D;
}

DelayedVector DdeForms::exponential(cd lambda, const Eigen::VectorXcd& v) const {
  DelayedVector r;
  for (double tau : sys_.delays) r.push_back(v * std::exp(-lambda * tau));
  return r;
}

Eigen::VectorXd DdeForms::derivative(const std::vector<Eigen::VectorXd>* a, const std::vector<Eigen::VectorXd>* b,
                                     const std::vector<Eigen::VectorXd>* c, int mask) const {
  const std::size_t J = sys_.delays.size();
  std::vector<std::vector<Dual3>> x(J, std::vector<Dual3>(sys_.n));
  for (std::size_t j = 0; j < J; ++j)
    for (std::size_t s = 0; s < sys_.n; ++s) {
      const auto k = static_cast<Eigen::Index>(s);
      x[j][s] = Dual3::variable(sys_.equilibrium[s], a ? (*a)[j][k] : 0.0, b ? (*b)[j][k] : 0.0, c ? (*c)[j][k] : 0.0);
    }
  std::vector<Dual3> out(sys_.n);
  sys_.rhs(x, out);
  Eigen::VectorXd r(static_cast<Eigen::Index>(sys_.n));
  for (std::size_t s = 0; s < sys_.n; ++s) r[static_cast<Eigen::Index>(s)] = out[s][mask];
  return r;
}

Eigen::VectorXcd DdeForms::B(const DelayedVector& a, const DelayedVector& b) const {
  // Bilinear in complex arguments: expand into real and imaginary parts.
  Eigen::VectorXcd r = Eigen::VectorXcd::Zero(static_cast<Eigen::Index>(sys_.n));
  for (int ia = 0; ia < 2; ++ia)
    for (int ib = 0; ib < 2; ++ib) {
      const auto pa = part(a, ia), pb = part(b, ib);
      const cd f = std::pow(kI, ia + ib);
      r += f * derivative(&pa, &pb, nullptr, 3).cast<cd>();
    }
  return r;
}

Eigen::VectorXcd DdeForms::C(const DelayedVector& a, const DelayedVector& b, const DelayedVector& c) const {
  Eigen::VectorXcd r = Eigen::VectorXcd::Zero(static_cast<Eigen::Index>(sys_.n));
  for (int ia = 0; ia < 2; ++ia)
    for (int ib = 0; ib < 2; ++ib)
      for (int ic = 0; ic < 2; ++ic) {
        const auto pa = part(a, ia), pb = part(b, ib), pc = part(c, ic);
        const cd f = std::pow(kI, ia + ib + ic);
        r += f * derivative(&pa, &pb, &pc, 7).cast<cd>();
      }
  return r;
}

HopfNormalForm hopf_normal_form(const DdeForms& forms, double omega, std::size_t normalize,
                                const std::vector<std::size_t>& continuum) {
  HopfNormalForm h;
  h.omega = omega;
  const cd iw(0.0, omega);
  const Eigen::MatrixXcd D = forms.characteristic_matrix(iw);
  h.q = null_vector(D);
  if (std::abs(h.q[static_cast<Eigen::Index>(normalize)]) < 1e-300)
    throw std::domain_error("hopf_normal_form: the critical eigenvector vanishes at the normalised component");
  h.q /= h.q[static_cast<Eigen::Index>(normalize)];
  double scale = omega;  // the size of the terms of Delta(i w) q
  for (const auto& A : forms.jacobians()) scale += A.norm();
  h.null_residual = (D * h.q).norm() / (scale * h.q.norm());
  h.p = null_vector(D.adjoint());
  const cd s = h.p.dot(forms.characteristic_derivative(iw) * h.q);  // p* Delta' q
  h.p /= std::conj(s);

  const DelayedVector phi = forms.exponential(iw, h.q), phibar = forms.exponential(-iw, h.q.conjugate());
  h.h20 = forms.characteristic_matrix(2.0 * iw).partialPivLu().solve(forms.B(phi, phi));
  // h11 on the complement of the continuum.
  const Eigen::VectorXcd b11 = forms.B(phi, phibar);
  const Eigen::MatrixXcd D0 = forms.characteristic_matrix(0.0);
  std::vector<Eigen::Index> keep;
  for (std::size_t st = 0; st < forms.system().n; ++st)
    if (std::find(continuum.begin(), continuum.end(), st) == continuum.end())
      keep.push_back(static_cast<Eigen::Index>(st));
  const auto k = static_cast<Eigen::Index>(keep.size());
  Eigen::MatrixXcd D0r(k, k);
  Eigen::VectorXcd br(k);
  for (Eigen::Index r = 0; r < k; ++r) {
    br[r] = b11[keep[static_cast<std::size_t>(r)]];
    for (Eigen::Index c = 0; c < k; ++c)
      D0r(r, c) = D0(keep[static_cast<std::size_t>(r)], keep[static_cast<std::size_t>(c)]);
  }
  const Eigen::VectorXcd hr = D0r.fullPivLu().solve(br);
  h.h11 = Eigen::VectorXcd::Zero(static_cast<Eigen::Index>(forms.system().n));
  for (Eigen::Index r = 0; r < k; ++r) h.h11[keep[static_cast<std::size_t>(r)]] = hr[r];

  const DelayedVector h20d = forms.exponential(2.0 * iw, h.h20);
  const DelayedVector h11d(forms.system().delays.size(), h.h11);
  const Eigen::VectorXcd bracket = forms.C(phi, phi, phibar) + forms.B(phibar, h20d) + 2.0 * forms.B(phi, h11d);
  h.c1 = 0.5 * h.p.dot(bracket);
  return h;
}

}  // namespace ccfm
