#include "ccfm/string_stability.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ccfm {

namespace {
constexpr int kGrid = 4096;

// |H(jw)|^2 = g^2 / (w^2 - 2 w g sin(w tau) + g^2): log|H| summed over loops.
double log_gain(const DelayLoop* loops, std::size_t n, double w) {
  double s = 0.0;
  for (std::size_t j = 0; j < n; ++j) {
    const double g = loops[j].gain;
    const double d = w * w - 2.0 * w * g * std::sin(w * loops[j].tau) + g * g;
    s += std::log(g) - 0.5 * std::log(d);
  }
  return s;
}

// Log-spaced frequencies covering every possible resonance: for w > 2 g_max
// each |H_j| <= g_j / (w - g_j) < 1, and a peak above 1 can sit arbitrarily
// close to w = 0 when g tau is just above 1/2.
std::vector<double> frequency_grid(double g_min, double g_max) {
  std::vector<double> w(kGrid);
  const double lo = std::log(1e-6 * g_min), hi = std::log(2.0 * g_max);
  for (int k = 0; k < kGrid; ++k) w[k] = std::exp(lo + (hi - lo) * k / (kGrid - 1));
  return w;
}

// Golden-section refinement of a maximum bracketed by [a, b].
template <class F>
GainPeak refine(F f, double a, double b) {
  const double r = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - r * (b - a), d = a + r * (b - a);
  double fc = f(c), fd = f(d);
  for (int it = 0; it < 200 && (b - a) > 1e-14 * b; ++it) {
    if (fc > fd) { b = d; d = c; fd = fc; c = b - r * (b - a); fc = f(c); }
    else { a = c; c = d; fc = fd; d = a + r * (b - a); fd = f(d); }
  }
  const double w = 0.5 * (a + b);
  return {std::exp(f(w)), w};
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
  if (!(classify(l.gain_tau()) < Regime::HopfBoundary))
    throw std::domain_error("peak gain of |H(jw)|: the loop is not locally stable (g tau >= pi/2)");
}
}  // namespace

std::complex<double> speed_transfer(const DelayLoop& loop, std::complex<double> s) {
  const std::complex<double> ge = loop.gain * std::exp(-s * loop.tau);
  return ge / (s + ge);
}

GainPeak peak_gain(const DelayLoop& loop) {
  require_stable(loop);
  if (classify(loop.gain_tau()) <= Regime::OscillatoryStringStable) return {1.0, 0.0};
  const auto grid = frequency_grid(loop.gain, loop.gain);
  std::vector<double> values(grid.size());
  for (std::size_t k = 0; k < grid.size(); ++k) values[k] = log_gain(&loop, 1, grid[k]);
  return peak_of_product(&loop, 1, grid, values);
}

std::vector<GainPeak> leader_amplification(const std::vector<DelayLoop>& loops) {
  std::vector<GainPeak> out;
  if (loops.empty()) return out;
  double g_min = loops[0].gain, g_max = loops[0].gain;
  for (const auto& l : loops) {
    require_stable(l);
    g_min = std::min(g_min, l.gain);
    g_max = std::max(g_max, l.gain);
  }
  const auto grid = frequency_grid(g_min, g_max);
  std::vector<double> cumulative(grid.size(), 0.0);
  bool any_unstring = false;
  for (std::size_t i = 0; i < loops.size(); ++i) {
    for (std::size_t k = 0; k < grid.size(); ++k) cumulative[k] += log_gain(&loops[i], 1, grid[k]);
    any_unstring = any_unstring || classify(loops[i].gain_tau()) > Regime::OscillatoryStringStable;
    // Products of string-stable loops never exceed 1: skip the search.
    out.push_back(any_unstring ? peak_of_product(loops.data(), i + 1, grid, cumulative) : GainPeak{1.0, 0.0});
  }
  return out;
}

}  // namespace ccfm
