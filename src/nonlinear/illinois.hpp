#pragma once
// Private to the nonlinear layer: a root of a function bracketed by [a, b] by
// the Illinois variant of regula falsi (superlinear on a smooth function, never
// leaving the bracket), for the orbits' Hopf points in a parameter and their
// special points along a branch.
#include <cmath>
#include <optional>

namespace ccfm::detail {

/// f(a) and f(b) of opposite signs. The last point evaluated once the bracket is
/// narrower than `width` (or f is zero there), after at most `iterations`; the end
/// of the smaller |f| when none needed evaluating; nullopt when f gives a
/// non-finite value (the caller's way to say a point could not be computed).
template <class F>
std::optional<double> illinois_root(const F& f, double a, double b, double fa, double fb, double width,
                                    int iterations) {
  double x = std::abs(fa) < std::abs(fb) ? a : b;
  int side = 0;
  for (int it = 0; it < iterations && std::abs(b - a) > width; ++it) {
    x = (fa * b - fb * a) / (fa - fb);
    const double fx = f(x);
    if (!std::isfinite(fx)) return std::nullopt;
    if (fx == 0) break;
    // Halve the stale end's value when the same end moves twice.
    if ((fx < 0) == (fb < 0)) {
      b = x, fb = fx;
      if (side == -1) fa /= 2;
      side = -1;
    } else {
      a = x, fa = fx;
      if (side == 1) fb /= 2;
      side = 1;
    }
  }
  return x;
}

}  // namespace ccfm::detail
