#include "ccfm/numerics/lambert_w.hpp"

#include <cmath>
#include <limits>
#include <numbers>

namespace ccfm {

namespace {
using cd = std::complex<double>;
constexpr double kE = std::numbers::e;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Series about the branch point z = -1/e in p = +-sqrt(2 (e z + 1)).
cd branch_point_series(cd p) { return -1.0 + p * (1.0 + p * (-1.0 / 3.0 + p * (11.0 / 72.0 + p * (-43.0 / 540.0)))); }

cd initial_guess(cd z, int k) {
  const cd p = std::sqrt(2.0 * (kE * z + 1.0));
  const bool near_branch = std::abs(z + 1.0 / kE) < 0.3;
  // The branches 0, -1 (for Im z >= 0) and 1 (for Im z < 0) touch the branch point.
  if (near_branch && k == 0) return branch_point_series(p);
  if (near_branch && ((k == -1 && z.imag() >= 0) || (k == 1 && z.imag() < 0))) return branch_point_series(-p);
  // Pade approximant about 0 for W_0, in the region where it is accurate
  // (the same regions as SciPy's lambertw).
  if (k == 0 && z.real() > -1.0 && z.real() < 1.5 && std::abs(z.imag()) < 1.0 &&
      -2.5 * std::abs(z.imag()) - 0.2 < z.real()) {
    const cd num = 1.0 + z * (12.34042553191489361902 + z * 12.85106382978723404255);
    const cd den = 1.0 + z * (14.34042553191489361702 + z * 32.53191489361702127660);
    return z * num / den;
  }
  // Asymptotic expansion for large |log z + 2 pi i k|.
  const cd L1 = std::log(z) + cd(0.0, kTwoPi * k);
  const cd L2 = std::log(L1);
  return L1 - L2 + L2 / L1;
}
}  // namespace

std::complex<double> lambert_w(std::complex<double> z, int k) {
  if (z == cd(0.0, 0.0)) {
    return k == 0 ? cd(0.0, 0.0) : cd(-std::numeric_limits<double>::infinity(), 0.0);
  }
  if (!std::isfinite(z.real()) || !std::isfinite(z.imag()))
    return cd(std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN());
  if (z == cd(-1.0 / kE, 0.0) && (k == 0 || k == -1)) return cd(-1.0, 0.0);

  cd w = initial_guess(z, k);
  // Halley's iteration on f(w) = w e^w - z; converges cubically from the guesses above.
  for (int it = 0; it < 64; ++it) {
    const cd ew = std::exp(w);
    const cd f = w * ew - z;
    const cd wp1 = w + 1.0;
    if (std::abs(wp1) < 1e-300) break;
    const cd dw = f / (ew * wp1 - (w + 2.0) * f / (2.0 * wp1));
    w -= dw;
    if (std::abs(dw) <= 4.0 * std::numeric_limits<double>::epsilon() * (1.0 + std::abs(w))) break;
  }
  // A real argument on the cut (-inf, -1/e) of W_0: keep the counter-clockwise side.
  if (z.imag() == 0.0 && z.real() < -1.0 / kE) {
    if (k == 0) w = cd(w.real(), std::abs(w.imag()));
    if (k == -1) w = cd(w.real(), -std::abs(w.imag()));
  }
  return w;
}

}  // namespace ccfm
