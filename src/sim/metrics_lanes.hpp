#pragma once
// Private to the library and its tests: one vehicle's extremes over rows k0..k1
// of a block (MetricsObserver's inner pass), in the widest SIMD lanes the
// processor has, or, for the tests that compare them, in chosen ones.
#include <cstddef>
#include <limits>

namespace ccfm::detail {

// Max |ul - u|, min and max of xl - x (given (ul, u) twice: of ul - u), and the
// last row with |ul - u| > eps (0: none).
struct Extremes {
  double peak = 0.0, lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
  std::size_t last_outside = 0;
};

enum class Lanes { Widest, Sse2, Scalar };  // Widest: AVX2 where the processor has it, else SSE2

Extremes extremes(const double* ul, const double* u, const double* xl, const double* x, std::size_t k0, std::size_t k1,
                  double eps, Lanes lanes = Lanes::Widest);

}  // namespace ccfm::detail
