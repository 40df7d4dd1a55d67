#pragma once
// Private to the linear layer: golden-section search for the maximum of a
// function bracketed by [a, b], to a relative width of 1e-14 in the argument
// (the peaks of |H(jw)| for GHR's closed forms and for any law's loop).
#include <cmath>
#include <utility>

namespace ccfm::detail {

/// The argument of the maximum and the value there: {x, f(x)}.
template <class F>
std::pair<double, double> golden_section_maximum(F f, double a, double b) {
  const double r = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - r * (b - a), d = a + r * (b - a);
  double fc = f(c), fd = f(d);
  for (int it = 0; it < 200 && (b - a) > 1e-14 * b; ++it) {
    if (fc > fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - r * (b - a);
      fc = f(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + r * (b - a);
      fd = f(d);
    }
  }
  const double x = 0.5 * (a + b);
  return {x, f(x)};
}

}  // namespace ccfm::detail
