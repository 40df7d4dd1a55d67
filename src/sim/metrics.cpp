#include "ccfm/sim/metrics.hpp"

#include "sim/metrics_lanes.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#ifdef __SSE2__
#include <emmintrin.h>
#endif
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__EMSCRIPTEN__)
#include <immintrin.h>
#endif

namespace ccfm {

MetricsObserver::Running::Running()
    : min_gap(std::numeric_limits<double>::infinity()),
      max_gap(-std::numeric_limits<double>::infinity()),
      vmin(std::numeric_limits<double>::infinity()),
      vmax(-std::numeric_limits<double>::infinity()) {}

void MetricsObserver::Running::add(double t, double v, double gap, double epsilon, double window_start) {
  if (std::abs(v) > epsilon) last_outside = t;
  peak = std::max(peak, std::abs(v));
  min_gap = std::min(min_gap, gap);
  max_gap = std::max(max_gap, gap);
  final_gap = gap;
  final_v = v;
  if (t >= window_start) {
    vmin = std::min(vmin, v);
    vmax = std::max(vmax, v);
  }
  ++rows;
}

void MetricsObserver::Running::merge(const Running& later) {
  if (later.rows == 0) return;
  if (later.last_outside >= 0) last_outside = later.last_outside;
  peak = std::max(peak, later.peak);
  min_gap = std::min(min_gap, later.min_gap);
  max_gap = std::max(max_gap, later.max_gap);
  final_gap = later.final_gap;
  final_v = later.final_v;
  vmin = std::min(vmin, later.vmin);
  vmax = std::max(vmax, later.vmax);
  rows += later.rows;
}

MetricsObserver::MetricsObserver(std::size_t n, double epsilon, double duration, double window)
    : epsilon_(epsilon), window_start_(std::max(0.0, duration - window)), duration_(duration), run_(n) {
  out_.vehicles.resize(n);
}

void MetricsObserver::record(double t, const double* x, const double* u) {
  for (std::size_t i = 1; i <= run_.size(); ++i)
    run_[i - 1].add(t, u[i - 1] - u[i], x[i - 1] - x[i], epsilon_, window_start_);
  out_.final_time = t;
}

void MetricsObserver::start(const StepData& s) { record(s.t1, s.x1, s.u1); }
void MetricsObserver::step(const StepData& s) { record(s.t1, s.x1, s.u1); }

void MetricsObserver::begin_block(const BlockInfo& b) {
  Open& o = open_[b.block % 2];
  o.t.assign(b.t, b.t + b.steps + 1);
  o.steps = b.steps;
  o.vehicles.assign(run_.size(), Running());
  // The block's first row in the final window: the same for every vehicle.
  o.window_row = b.steps + 1;
  for (std::size_t k = 1; k <= b.steps; ++k)
    if (b.t[k] >= window_start_) {
      o.window_row = k;
      break;
    }
}

namespace {
using detail::Extremes;
// Max and min are exact, so the order of the reduction does not change them
// (the rows of a committed block are finite): in SIMD lanes (extremes_avx2 or
// extremes_sse2), then the last rows one at a time. The last row outside the
// band is not tracked in the lanes (a compare, a mask, a max and a row counter
// per vector: a third of the pass's operations, and the pass is bound by
// them): the peak says whether there is one, and extremes() then looks for it
// from the block's end, where it mostly is.

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__EMSCRIPTEN__)
#define CCFM_EXTREMES_AVX2 1
// Rows k0.. four at a time in AVX2 lanes where the processor has them (the
// metrics were a third of a 1000-vehicle Euler run's time). Returns the first
// row left for extremes()' scalar rows.
__attribute__((target("avx2"))) std::size_t extremes_avx2(Extremes& e, const double* ul, const double* u,
                                                          const double* xl, const double* x, std::size_t k0,
                                                          std::size_t k1) {
  std::size_t k = k0;
  const __m256d sign = _mm256_set1_pd(-0.0);
  __m256d peak = _mm256_set1_pd(0.0), lo = _mm256_set1_pd(e.lo), hi = _mm256_set1_pd(e.hi);
  for (; k + 3 <= k1; k += 4) {
    const __m256d av = _mm256_andnot_pd(sign, _mm256_sub_pd(_mm256_loadu_pd(ul + k), _mm256_loadu_pd(u + k)));
    const __m256d g = _mm256_sub_pd(_mm256_loadu_pd(xl + k), _mm256_loadu_pd(x + k));
    peak = _mm256_max_pd(peak, av);
    lo = _mm256_min_pd(lo, g);
    hi = _mm256_max_pd(hi, g);
  }
  double p[4], l[4], h[4];
  _mm256_storeu_pd(p, peak);
  _mm256_storeu_pd(l, lo);
  _mm256_storeu_pd(h, hi);
  e.peak = std::max(std::max(p[0], p[1]), std::max(p[2], p[3]));
  e.lo = std::min(std::min(l[0], l[1]), std::min(l[2], l[3]));
  e.hi = std::max(std::max(h[0], h[1]), std::max(h[2], h[3]));
  return k;
}
#endif

#ifdef __SSE2__
// Rows k0.. two at a time in SSE2 lanes; returns the first row left.
std::size_t extremes_sse2(Extremes& e, const double* ul, const double* u, const double* xl, const double* x,
                          std::size_t k0, std::size_t k1) {
  std::size_t k = k0;
  const __m128d sign = _mm_set1_pd(-0.0);
  __m128d peak = _mm_set1_pd(0.0), lo = _mm_set1_pd(e.lo), hi = _mm_set1_pd(e.hi);
  for (; k + 1 <= k1; k += 2) {
    const __m128d av = _mm_andnot_pd(sign, _mm_sub_pd(_mm_loadu_pd(ul + k), _mm_loadu_pd(u + k)));
    const __m128d g = _mm_sub_pd(_mm_loadu_pd(xl + k), _mm_loadu_pd(x + k));
    peak = _mm_max_pd(peak, av);
    lo = _mm_min_pd(lo, g);
    hi = _mm_max_pd(hi, g);
  }
  double p[2], l[2], h[2];
  _mm_storeu_pd(p, peak);
  _mm_storeu_pd(l, lo);
  _mm_storeu_pd(h, hi);
  e.peak = std::max(p[0], p[1]);
  e.lo = std::min(l[0], l[1]);
  e.hi = std::max(h[0], h[1]);
  return k;
}
#endif

}  // namespace

Extremes detail::extremes(const double* ul, const double* u, const double* xl, const double* x, std::size_t k0,
                          std::size_t k1, double eps, Lanes lanes) {
  Extremes e;
  std::size_t k = k0;
#if defined(CCFM_EXTREMES_AVX2)
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (lanes == Lanes::Widest && avx2)
    k = extremes_avx2(e, ul, u, xl, x, k0, k1);
  else if (lanes != Lanes::Scalar)
    k = extremes_sse2(e, ul, u, xl, x, k0, k1);
#elif defined(__SSE2__)
  if (lanes != Lanes::Scalar) k = extremes_sse2(e, ul, u, xl, x, k0, k1);
#else
  (void)lanes;
#endif
  for (; k <= k1; ++k) {
    const double g = xl[k] - x[k];
    e.peak = std::max(e.peak, std::abs(ul[k] - u[k]));
    e.lo = std::min(e.lo, g);
    e.hi = std::max(e.hi, g);
  }
  // The same |ul - u| > eps test as a row-by-row pass; none passes it unless the peak does.
  if (e.peak > eps)
    for (k = k1 + 1; k-- > k0;)
      if (std::abs(ul[k] - u[k]) > eps) {
        e.last_outside = k;
        break;
      }
  return e;
}

// Running::add over a whole block (the same values, in vectorised passes).
void MetricsObserver::vehicle_block(const VehicleBlock& v) {
  Open& o = open_[v.block % 2];
  const std::size_t K = o.steps;
  if (v.vehicle == 0 || K == 0) return;
  Running& r = o.vehicles[v.vehicle - 1];
  const double *u = v.u, *ul = v.u_lead, *x = v.x, *xl = v.x_lead;
  const Extremes e = detail::extremes(ul, u, xl, x, 1, K, epsilon_);
  r.peak = e.peak;
  r.min_gap = e.lo;
  r.max_gap = e.hi;
  r.final_gap = xl[K] - x[K];
  r.final_v = ul[K] - u[K];
  if (e.last_outside > 0) r.last_outside = o.t[e.last_outside];
  if (o.window_row <= K) {
    // v's own min and max: the "gap" of the pair (ul, u). Its last row outside
    // the band is not wanted here: with an infinite band none is searched for.
    const Extremes w = detail::extremes(ul, u, ul, u, o.window_row, K, std::numeric_limits<double>::infinity());
    r.vmin = w.lo;
    r.vmax = w.hi;
  }
  r.rows = K;
}

void MetricsObserver::commit_block() {
  Open& o = open_[next_commit_++ % 2];
  for (std::size_t i = 0; i < run_.size(); ++i) run_[i].merge(o.vehicles[i]);
  if (o.steps > 0) out_.final_time = o.t[o.steps];
  o.steps = 0;
}

void MetricsObserver::discard_block() {
  for (Open& o : open_) o.steps = 0;
}

void MetricsObserver::finish(const StopEvent& e) {
  window_complete_ = e.cause == StopCause::Completed && out_.final_time >= duration_ * (1 - 1e-12);
  bool all = true;
  double te = 0.0;
  for (std::size_t i = 1; i <= out_.vehicles.size(); ++i) {
    VehicleMetrics& m = out_.vehicles[i - 1];
    const Running& r = run_[i - 1];
    m.index = i;
    m.peak_relative_speed = r.peak;
    m.min_headway = r.min_gap;
    m.max_headway = r.max_gap;
    m.final_headway = r.final_gap;
    m.final_relative_speed = r.final_v;
    const bool inside_at_end = std::abs(m.final_relative_speed) <= epsilon_;
    if (inside_at_end) {
      m.settling_time = r.last_outside >= 0 ? r.last_outside : 0.0;
      te = std::max(te, *m.settling_time);
    } else {
      all = false;
    }
    if (window_complete_) m.window_amplitude = 0.5 * (r.vmax - r.vmin);
  }
  if (all) out_.platoon_settling_time = te;
}

}  // namespace ccfm
