#pragma once
// The wavefront kernels' (kernels.cpp) building blocks: a law's commands over a
// chunk of steps in one loop that vectorises, and the breakdown check's fast test.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

namespace ccfm::detail::wavefront {

// The commands of n consecutive steps that read only rows before them all:
// out[j SO] = f(us[j], ul[j SL], xs[j], xl[j SL]) (the stage accelerations of
// rk4 interleave, and follower 1's leader interleaves its two lookups). One
// loop that vectorises; g++ also builds AVX-512 and AVX2 copies, the machine's
// best chosen when the program loads. This file is built without contraction
// into FMA (CMakeLists.txt), so every copy gives the same bits as the others
// and as the row-by-row loops.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define CCFM_VECTOR_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define CCFM_VECTOR_CLONES
#endif
template <std::size_t SO, std::size_t SL, class F>
CCFM_VECTOR_CLONES void evaluate_vector(const F& f, std::size_t n, double* __restrict out, const double* __restrict us,
                                        const double* __restrict ul, const double* __restrict xs,
                                        const double* __restrict xl) {
  // A law's kernel (a tanh, a pow) in blocks of 8 (one AVX-512 vector), the
  // last one overlapping the one before, which writes the same values again:
  // the compiler's scalar remainder would cost as much as the rest of a chunk
  // of 30 steps (tau = 0.3 s at 0.01 s). GHR's few operations keep the plain
  // loop, which measured faster for them.
  constexpr std::size_t B = 8;
  if constexpr (requires { requires F::kBlocks; }) {
    if (n >= B) {
      for (std::size_t j = 0; j < n; j += B) {
        const std::size_t j0 = std::min(j, n - B);
        for (std::size_t k = j0; k < j0 + B; ++k) out[k * SO] = f(us[k], ul[k * SL], xs[k], xl[k * SL]);
      }
      return;
    }
  }
  for (std::size_t k = 0; k < n; ++k) out[k * SO] = f(us[k], ul[k * SL], xs[k], xl[k * SL]);
}
// A law whose kernel evaluates many points itself (an interpreted custom law) takes the chunk whole.
template <class F>
constexpr bool kEvaluatesMany = requires {
  requires F::kMany;
};
template <std::size_t SO, std::size_t SL, class F>
void evaluate(const F& f, std::size_t n, double* out, const double* us, const double* ul, const double* xs,
              const double* xl) {
  if constexpr (kEvaluatesMany<F>)
    f.template many<SO, SL>(n, out, us, ul, xs, xl);
  else
    evaluate_vector<SO, SL>(f, n, out, us, ul, xs, xl);
}

// The row-by-row check's fast test on one row (every gap positive, every value
// finite, no negative speed where u^m is undefined); comparisons with NaN are
// false, so a NaN anywhere fails it.
inline bool row_healthy(double gap, double x, double u, double a, double u_floor) {
  constexpr double kMax = std::numeric_limits<double>::max();
  return gap > 0 && std::abs(x) <= kMax && u >= u_floor && u <= kMax && std::abs(a) <= kMax;
}

// The same test over many rows, cheap enough for the kernels' inner loops (a
// few independent chains beside the recurrence): a non-finite value makes
// (x + u + a) * 0 a NaN. It may flag a healthy block (a sum overflowing),
// never miss a bad one; a flagged block is then searched row by row.
struct Health {
  double nonfinite = 0.0, min_gap = std::numeric_limits<double>::infinity(),
         min_u = std::numeric_limits<double>::infinity();
  void add(double gap, double x, double u, double a) {
    nonfinite += (x + u + a) * 0.0;
    min_gap = std::min(min_gap, gap);
    min_u = std::min(min_u, u);
  }
  bool ok(double u_floor) const { return nonfinite == 0.0 && min_gap > 0 && min_u >= u_floor; }
};

}  // namespace ccfm::detail::wavefront
