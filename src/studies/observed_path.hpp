#pragma once
// Private to the library: an observed vehicle's path between its samples, for
// the replay's delayed lookups. Position is the cubic Hermite interpolant
// through the sampled positions and speeds; speed the one through the speeds
// and their centred finite-difference slopes (a record has no trustworthy
// acceleration). Both are C1, so a replay is smooth in tau.
#include <algorithm>
#include <cstddef>
#include <utility>
#include <vector>

#include "ccfm/core/hermite.hpp"

namespace ccfm::detail {

class ObservedPath {
 public:
  ObservedPath(const std::vector<double>& t, const std::vector<double>& x, const std::vector<double>& v)
      : t_(t), x_(x), v_(v), a_(t.size()) {
    const std::size_t n = t.size();
    for (std::size_t k = 0; k < n; ++k) {
      if (k == 0 || k + 1 == n) {
        const std::size_t a = k == 0 ? 0 : n - 2;
        a_[k] = (v[a + 1] - v[a]) / (t[a + 1] - t[a]);
        continue;
      }
      // The slope of the parabola through three (possibly unequally spaced) samples.
      const double h0 = t[k] - t[k - 1], h1 = t[k + 1] - t[k];
      a_[k] = (h0 * h0 * (v[k + 1] - v[k]) + h1 * h1 * (v[k] - v[k - 1])) / (h0 * h1 * (h0 + h1));
    }
  }

  /// The speed's slope at sample k (the finite-difference estimate).
  double slope(std::size_t k) const { return a_[k]; }

  /// (position, speed) at time q within the record; `hint` is the interval of
  /// the previous lookup (lookups that move forward cost a step or two).
  std::pair<double, double> at(double q, std::size_t& hint) const {
    const std::size_t n = t_.size();
    std::size_t k = std::min(hint, n - 2);
    if (q < t_[k] || q > t_[k + 1]) {
      if (q > t_[k + 1] && k + 2 < n && q <= t_[k + 2])
        ++k;
      else
        k = static_cast<std::size_t>(std::clamp<std::ptrdiff_t>(
            std::upper_bound(t_.begin(), t_.end(), q) - t_.begin() - 1, 0, static_cast<std::ptrdiff_t>(n) - 2));
    }
    hint = k;
    const double dt = t_[k + 1] - t_[k];
    const double theta = std::clamp((q - t_[k]) / dt, 0.0, 1.0);
    const HermiteWeights w = hermite_weights(theta, dt);
    return {w(x_[k], v_[k], x_[k + 1], v_[k + 1]), w(v_[k], a_[k], v_[k + 1], a_[k + 1])};
  }

  /// The speed's slope at q (linear between the samples' slopes).
  double slope_of_speed(double q) const {
    const auto it = std::upper_bound(t_.begin(), t_.end(), q);
    const std::size_t k = static_cast<std::size_t>(
        std::clamp<std::ptrdiff_t>(it - t_.begin() - 1, 0, static_cast<std::ptrdiff_t>(t_.size()) - 2));
    const double theta = std::clamp((q - t_[k]) / (t_[k + 1] - t_[k]), 0.0, 1.0);
    return (1 - theta) * a_[k] + theta * a_[k + 1];
  }

 private:
  const std::vector<double>& t_;
  const std::vector<double>& x_;
  const std::vector<double>& v_;
  std::vector<double> a_;
};

/// An observed speed made consistent with the observed positions: the drift of
/// the speed's integral from the positions, averaged over +-`half_window` s, is
/// differentiated and added back. Noise in a speed record would otherwise
/// integrate into a position error that grows like a random walk in whatever
/// follows it (the model has no spacing feedback to undo it); with noise-free
/// samples the drift is the interpolant's O(dt^5) error per step and the
/// correction nothing.
inline std::vector<double> pinned_speed(const std::vector<double>& t, const std::vector<double>& x,
                                        const std::vector<double>& v, double half_window) {
  const std::size_t n = t.size();
  if (n < 3) return v;
  const ObservedPath path(t, x, v);
  std::vector<double> drift(n, 0.0);
  double integral = x[0];
  for (std::size_t k = 1; k < n; ++k) {
    const double dt = t[k] - t[k - 1];
    // The exact integral of the cubic Hermite speed over the interval.
    integral += dt * 0.5 * (v[k - 1] + v[k]) + dt * dt / 12.0 * (path.slope(k - 1) - path.slope(k));
    drift[k] = x[k] - integral;
  }
  std::vector<double> prefix(n + 1, 0.0), smooth(n);
  for (std::size_t k = 0; k < n; ++k) prefix[k + 1] = prefix[k] + drift[k];
  std::size_t lo = 0, hi = 0;
  for (std::size_t k = 0; k < n; ++k) {
    while (t[lo] < t[k] - half_window) ++lo;
    while (hi + 1 < n && t[hi + 1] <= t[k] + half_window) ++hi;
    smooth[k] = (prefix[hi + 1] - prefix[lo]) / static_cast<double>(hi + 1 - lo);
  }
  std::vector<double> out(v);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t a = k == 0 ? 0 : k - 1, b = k + 1 == n ? k : k + 1;
    out[k] += (smooth[b] - smooth[a]) / (t[b] - t[a]);
  }
  return out;
}

}  // namespace ccfm::detail
