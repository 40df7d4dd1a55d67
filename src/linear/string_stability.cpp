#include "ccfm/linear/string_stability.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>

#include "linear/golden_section.hpp"

namespace ccfm {

namespace {
constexpr int kGrid = 4096;

// |H(jw)|^2 = g^2 / (w^2 - 2 w g sin(w tau) + g^2), with lag T
// g^2 / ((g cos(w tau) - T w^2)^2 + (w - g sin(w tau))^2): log|H| summed over loops.
double log_gain(const DelayLoop* loops, std::size_t n, double w) {
  double s = 0.0;
  for (std::size_t j = 0; j < n; ++j) {
    const double g = loops[j].gain, T = loops[j].lag;
    double d;
    if (T == 0.0) {
      d = w * w - 2.0 * w * g * std::sin(w * loops[j].tau) + g * g;
    } else {
      const double re = g * std::cos(w * loops[j].tau) - T * w * w, im = w - g * std::sin(w * loops[j].tau);
      d = re * re + im * im;
    }
    s += std::log(g) - 0.5 * std::log(d);
  }
  return s;
}

// Log-spaced frequencies covering every possible resonance: for w > 2 g_max
// each |H_j| <= g_j / (w - g_j) < 1, and a peak above 1 can sit arbitrarily
// close to w = 0 when g tau is just above 1/2.
std::vector<double> frequency_grid(double g_min, double g_max, int points = kGrid) {
  std::vector<double> w(static_cast<std::size_t>(points));
  const double lo = std::log(1e-6 * g_min), hi = std::log(2.0 * g_max);
  for (int k = 0; k < points; ++k) w[static_cast<std::size_t>(k)] = std::exp(lo + (hi - lo) * k / (points - 1));
  return w;
}

// One loop's |H| has a single peak on (0, 2g) (the denominator's only minimum),
// so a coarse grid brackets it as surely, however sharp (the smallest sample's
// neighbours enclose the minimum of a unimodal function); the golden section
// does the rest. 64 points: a sweep analyses many platoons, and this was most of it.
constexpr int kSingleLoopGrid = 64;

// frequency_grid(g, g, kSingleLoopGrid) / g, computed once.
const std::vector<double>& unit_single_loop_grid() {
  static const std::vector<double> u = [] {
    std::vector<double> w(kSingleLoopGrid);
    const double lo = std::log(1e-6), hi = std::log(2.0);
    for (int k = 0; k < kSingleLoopGrid; ++k)
      w[static_cast<std::size_t>(k)] = std::exp(lo + (hi - lo) * k / (kSingleLoopGrid - 1));
    return w;
  }();
  return u;
}

// Golden-section refinement of a maximum of log|H| bracketed by [a, b].
template <class F>
GainPeak refine(F f, double a, double b) {
  const auto [w, log_peak] = detail::golden_section_maximum(f, a, b);
  return {std::exp(log_peak), w};
}

GainPeak peak_of_product(const DelayLoop* loops, std::size_t n, const std::vector<double>& grid,
                         const std::vector<double>& values) {
  const auto best = std::max_element(values.begin(), values.end());
  if (*best <= 0.0) return {1.0, 0.0};  // the sup is the w -> 0 limit, |H| -> 1
  const auto k = static_cast<std::size_t>(best - values.begin());
  const double a = grid[k == 0 ? 0 : k - 1] * (k == 0 ? 0.5 : 1.0);
  const double b = grid[std::min(k + 1, grid.size() - 1)];
  GainPeak p = refine([&](double w) { return log_gain(loops, n, w); }, a, b);
  return p.gain < 1.0 ? GainPeak{1.0, 0.0} : p;
}

void require_stable(const DelayLoop& l) {
  if (!(classify(l) < Regime::HopfBoundary))
    throw std::domain_error("peak gain of |H(jw)|: the loop is not locally stable (g >= its critical gain)");
}
}  // namespace

std::complex<double> speed_transfer(const DelayLoop& loop, std::complex<double> s) {
  const std::complex<double> ge = loop.gain * std::exp(-s * loop.tau);
  return ge / (loop.lag * s * s + s + ge);
}

GainPeak peak_gain(const DelayLoop& loop) {
  require_stable(loop);
  if (classify(loop) <= Regime::OscillatoryStringStable) return {1.0, 0.0};
  // With a lag the denominator may have more than one minimum below 2 g: the full grid.
  std::vector<double> grid;
  if (loop.lag == 0.0) {
    grid = unit_single_loop_grid();
    for (double& w : grid) w *= loop.gain;
  } else {
    grid = frequency_grid(loop.gain, loop.gain, kGrid);
  }
  std::vector<double> values(grid.size());
  for (std::size_t k = 0; k < grid.size(); ++k) values[k] = log_gain(&loop, 1, grid[k]);
  return peak_of_product(&loop, 1, grid, values);
}

namespace {
// Consecutive identical loops (a `count` repeat) as one run: a sum over a
// platoon of N identical followers costs one term, not N.
struct Run {
  DelayLoop loop;
  double count;
};

double log_gain_runs(const std::vector<Run>& runs, double w) {
  double s = 0.0;
  for (const Run& r : runs) s += r.count * log_gain(&r.loop, 1, w);
  return s;
}

// Up to this many distinct runs the peak of each prefix is refined exactly
// (golden section on the whole product, O(runs) per evaluation); beyond, on a
// fine local grid kept up to date vehicle by vehicle (O(1) per vehicle).
constexpr std::size_t kExactRuns = 256;
constexpr int kLocal = 129;  // points over the two coarse cells around the coarse peak
}  // namespace

std::vector<GainPeak> leader_amplification(const std::vector<DelayLoop>& loops,
                                           const std::function<void(std::size_t, std::size_t)>& progress) {
  std::vector<GainPeak> out;
  if (loops.empty()) return out;
  double g_min = loops[0].gain, g_max = loops[0].gain;
  for (const auto& l : loops) {
    require_stable(l);
    g_min = std::min(g_min, l.gain);
    g_max = std::max(g_max, l.gain);
  }
  const auto grid = frequency_grid(g_min, g_max);
  const std::size_t G = grid.size();
  std::vector<double> cumulative(G, 0.0), term(G);
  std::vector<Run> runs;
  bool any_unstring = false;
  // The local grid: log-spaced over [grid[center - 1], grid[center + 1]], with the
  // prefix's log-gain summed at each point (rebuilt when the coarse peak moves).
  std::ptrdiff_t center = -1;
  std::vector<double> local_w(kLocal), local_sum(kLocal), local_term(kLocal);
  bool local_term_valid = false;  // local_term holds the current run's loop at local_w
  auto build_local = [&](std::size_t k) {
    center = static_cast<std::ptrdiff_t>(k);
    const double lo = std::log(grid[k == 0 ? 0 : k - 1]), hi = std::log(grid[std::min(k + 1, G - 1)]);
    for (int j = 0; j < kLocal; ++j) {
      local_w[j] = std::exp(lo + (hi - lo) * j / (kLocal - 1));
      local_sum[j] = log_gain_runs(runs, local_w[j]);
    }
  };
  auto local_peak = [&]() -> GainPeak {
    const auto best =
        static_cast<std::size_t>(std::max_element(local_sum.begin(), local_sum.end()) - local_sum.begin());
    if (best == 0 || best + 1 == static_cast<std::size_t>(kLocal)) return {std::exp(local_sum[best]), local_w[best]};
    // A parabola in log w through the best point and its neighbours.
    const double y0 = local_sum[best - 1], y1 = local_sum[best], y2 = local_sum[best + 1];
    const double den = y0 - 2 * y1 + y2;
    const double shift = den < 0 ? 0.5 * (y0 - y2) / den : 0.0;
    const double h = std::log(local_w[best + 1] / local_w[best]);
    return {std::exp(y1 - 0.25 * (y0 - y2) * shift), local_w[best] * std::exp(shift * h)};
  };
  for (std::size_t i = 0; i < loops.size(); ++i) {
    const DelayLoop& l = loops[i];
    const bool repeat = i > 0 && l.gain == loops[i - 1].gain && l.tau == loops[i - 1].tau && l.lag == loops[i - 1].lag;
    if (repeat) {
      runs.back().count += 1;
    } else {
      runs.push_back({l, 1.0});
      for (std::size_t k = 0; k < G; ++k) term[k] = log_gain(&l, 1, grid[k]);
    }
    for (std::size_t k = 0; k < G; ++k) cumulative[k] += term[k];
    any_unstring = any_unstring || classify(l) > Regime::OscillatoryStringStable;
    if (progress && (i + 1) % 4096 == 0) progress(i + 1, loops.size());
    // Products of string-stable loops never exceed 1: skip the search.
    if (!any_unstring) {
      out.push_back({1.0, 0.0});
      continue;
    }
    const auto best = std::max_element(cumulative.begin(), cumulative.end());
    if (*best <= 0.0) {
      out.push_back({1.0, 0.0});  // the sup is the w -> 0 limit, |H| -> 1
      center = -1;
      continue;
    }
    const auto k = static_cast<std::size_t>(best - cumulative.begin());
    if (runs.size() <= kExactRuns) {
      const double a = grid[k == 0 ? 0 : k - 1] * (k == 0 ? 0.5 : 1.0);
      const double b = grid[std::min(k + 1, G - 1)];
      const GainPeak p = refine([&](double w) { return log_gain_runs(runs, w); }, a, b);
      out.push_back(p.gain < 1.0 ? GainPeak{1.0, 0.0} : p);
      center = -1;
      continue;
    }
    if (center != static_cast<std::ptrdiff_t>(k)) {
      build_local(k);  // the sums already include vehicle i
      local_term_valid = false;
    } else {
      if (!local_term_valid || !repeat)
        for (int j = 0; j < kLocal; ++j) local_term[j] = log_gain(&l, 1, local_w[j]);
      local_term_valid = true;
      for (int j = 0; j < kLocal; ++j) local_sum[j] += local_term[j];
    }
    const GainPeak p = local_peak();
    out.push_back(p.gain < 1.0 ? GainPeak{1.0, 0.0} : p);
  }
  return out;
}

}  // namespace ccfm
