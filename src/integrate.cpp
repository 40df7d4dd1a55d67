#include "integrate.hpp"

#include <algorithm>
#include <cmath>

namespace ccfm::detail {

std::vector<double> discontinuities(const SimContext& c, double T) {
  std::vector<double> level{0.0};
  for (double b : c.leader.breakpoints())
    if (b > 0 && b <= T) level.push_back(b);
  std::vector<double> all = level;
  for (int depth = 1; depth < 5 && !level.empty() && all.size() < 20000; ++depth) {
    std::vector<double> next;
    for (double b : level)
      for (double tau : c.taus)
        if (b + tau <= T) next.push_back(b + tau);
    std::sort(next.begin(), next.end());
    next.erase(std::unique(next.begin(), next.end(), [](double p, double q) { return q - p < 1e-12; }), next.end());
    all.insert(all.end(), next.begin(), next.end());
    level = std::move(next);
  }
  std::sort(all.begin(), all.end());
  all.erase(std::unique(all.begin(), all.end(), [](double p, double q) { return q - p < 1e-12; }), all.end());
  return all;
}

FixedGrid::FixedGrid(double duration, double step, std::vector<double> cuts)
    : T_(duration),
      h_(step),
      steps_(static_cast<std::size_t>(std::ceil(duration / step - 1e-9))),
      cuts_(std::move(cuts)) {}

std::optional<double> FixedGrid::next_end(double t) {
  // Grid points are k h, computed from k (never accumulated), the last one the duration.
  grid_end_ = std::min(static_cast<double>(k_) * h_, T_);
  const double eps = 1e-12 * std::max(1.0, grid_end_);
  while (next_cut_ < cuts_.size() && cuts_[next_cut_] <= t + eps) ++next_cut_;
  return next_cut_ < cuts_.size() && cuts_[next_cut_] < grid_end_ - eps ? cuts_[next_cut_] : grid_end_;
}

bool FixedGrid::accept(double, double t1) {
  if (t1 == grid_end_) ++k_;
  return true;
}

ErrorControl::ErrorControl(double duration, double h0, double h_max, double tol, std::vector<double> breakpoints)
    : T_(duration), h_(h0), h_max_(h_max), tol_(tol), bps_(std::move(breakpoints)) {}

std::optional<double> ErrorControl::next_end(double t) {
  while (next_bp_ < bps_.size() && bps_[next_bp_] <= t + 1e-12) ++next_bp_;
  h_ = std::min({h_, h_max_, T_ - t});
  double t1 = t + h_;
  if (next_bp_ < bps_.size() && bps_[next_bp_] <= t1 + 1e-12 * std::max(1.0, t1)) t1 = bps_[next_bp_];  // step onto it
  if (T_ - t1 < 1e-12 * std::max(1.0, T_)) t1 = T_;
  h_ = t1 - t;
  if (!(h_ > 1e-14 * std::max(1.0, t))) return std::nullopt;
  return t1;
}

bool ErrorControl::accept(double err, double) {
  const double factor = err > 0 ? 0.9 * std::pow(err, -0.2) : 5.0;
  if (!(err <= 1.0)) {
    h_ *= std::clamp(std::isfinite(factor) ? factor : 0.2, 0.2, 1.0);
    return false;
  }
  h_ *= std::clamp(factor, 0.2, 5.0);  // for the step after this one
  return true;
}

}  // namespace ccfm::detail
