#pragma once
// The Lambert W function on the whole complex plane, every branch k:
// W_k(z) e^{W_k(z)} = z, with the branch cuts of Corless et al. (1996).
// Boost's lambert_w is real-valued only; the characteristic roots of the
// delayed loop lambda + g e^{-lambda tau} = 0 are W_k(-g tau)/tau on all k.
#include <complex>

namespace ccfm {

/// W_k(z). On a branch cut the value is the limit from the counter-clockwise side
/// (for real z < -1/e, W_0 has Im in (0, pi) and W_{-1} its conjugate).
std::complex<double> lambert_w(std::complex<double> z, int k = 0);

}  // namespace ccfm
