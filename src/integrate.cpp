#include "integrate.hpp"

#include <algorithm>
#include <cmath>

namespace ccfm::detail {

namespace {
// Whether the platoon starts in an exact equilibrium that the leader leaves
// smoothly: every speed equal, no perturbation, and the leader's speed and
// acceleration continuous at t = 0. Then t = 0 is no discontinuity at all.
bool smooth_start(const SimContext& c) {
  for (double u : c.u_init)
    if (u != c.leader_history_speed) return false;
  for (double a : c.a_init)
    if (a != 0.0) return false;
  return c.leader.speed(0.0) == c.leader_history_speed && c.leader.acceleration(0.0) == 0.0;
}
}  // namespace

std::vector<double> discontinuities(const SimContext& c, double T) {
  // Level 0 with the order of the derivative of x that jumps there (1: speed, 2:
  // acceleration, 3: jerk); each delay raises it by one. Images are kept up to
  // four delays deep from a jump in the speed or the acceleration (as RK4 needs),
  // and up to 5 - order from a smoother one (a dip: two deep).
  struct Point {
    double t;
    int depth_left;
  };
  std::vector<Point> level;
  if (!smooth_start(c)) level.push_back({0.0, 4});
  const int q = c.leader.breakpoint_order();
  for (double b : c.leader.breakpoints())
    if (b > 0 && b <= T) level.push_back({b, q <= 2 ? 4 : 5 - q});
  std::vector<double> all;
  for (const Point& p : level) all.push_back(p.t);
  for (int depth = 1; depth < 5 && !level.empty() && all.size() < 20000; ++depth) {
    std::vector<Point> next;
    for (const Point& b : level)
      if (b.depth_left > 0)
        for (double tau : c.taus)
          if (b.t + tau <= T) next.push_back({b.t + tau, b.depth_left - 1});
    // Coincident images keep the deepest remaining reach.
    std::sort(next.begin(), next.end(),
              [](const Point& a, const Point& b) { return a.t != b.t ? a.t < b.t : a.depth_left > b.depth_left; });
    next.erase(std::unique(next.begin(), next.end(), [](const Point& a, const Point& b) { return b.t - a.t < 1e-12; }),
               next.end());
    for (const Point& p : next) all.push_back(p.t);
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
