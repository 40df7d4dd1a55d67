#include "sim/integrate.hpp"

#include <algorithm>
#include <cmath>

namespace ccfm::detail {

std::vector<double> discontinuities(const SimContext& c, double T) {
  // A point: x_v has a jump in its `order`-th derivative at t (1: the speed
  // jumps, 2: the acceleration, 3: the jerk). The coupling is one-way and
  // delayed: follower v reads x_{v-1} and x_v only at t - tau_v, so a jump of
  // order q in vehicle v at t reappears, one order smoother, in v at t + tau_v
  // and in v + 1 at t + tau_{v+1}, and nowhere else. (An actuator lag smooths
  // by one order more; it is not counted: a lagged vehicle gets the cuts of an
  // unlagged one.) Points are kept up to order 5: stepping across a jump in
  // x^(5) costs RK4 a local error O(h^5) (it needs none cut above order 4; the
  // fifth is a margin), and beyond it nothing is cut.
  constexpr int kMaxOrder = 5;
  struct Point {
    std::size_t vehicle;
    double t;
  };
  std::vector<std::vector<Point>> by_order(kMaxOrder + 1);
  auto add = [&](std::size_t v, double t, int order) {
    if (order <= kMaxOrder && t <= T) by_order[static_cast<std::size_t>(order)].push_back({v, t});
  };
  // The leader: its own breakpoints, and t = 0 where it leaves its steady past
  // with a jump in speed or acceleration.
  // (On a ring there is no leader: column 0 is car n's image.)
  const int q = c.leader.breakpoint_order();
  if (!c.ring) {
    for (double b : c.leader.breakpoints())
      if (b >= 0) add(0, b, q);
    if (c.leader.speed(0.0) != c.leader_history_speed)
      add(0, 0.0, 1);
    else if (c.leader.acceleration(0.0) != 0.0)
      add(0, 0.0, 2);
  }
  // A follower's acceleration jumps at t = 0 when its past (constant speeds)
  // had it moving relative to its leader, or when it starts accelerating.
  for (std::size_t v = 1; v <= c.n; ++v)
    if (c.u_init[v] != c.u_init[v - 1] || c.a_init[v] != 0.0) add(v, 0.0, 2);

  std::vector<double> all;
  for (int order = 1; order <= kMaxOrder; ++order) {
    std::vector<Point>& level = by_order[static_cast<std::size_t>(order)];
    std::sort(level.begin(), level.end(), [](const Point& a, const Point& b) {
      return a.vehicle != b.vehicle ? a.vehicle < b.vehicle : a.t < b.t;
    });
    level.erase(std::unique(level.begin(), level.end(),
                            [](const Point& a, const Point& b) { return a.vehicle == b.vehicle && b.t - a.t < 1e-12; }),
                level.end());
    for (const Point& p : level) all.push_back(p.t);
    // A safety cap: past 20000 cut times the deeper (smoother) images are not cut.
    if (all.size() >= 20000) break;
    for (const Point& p : level) {
      if (p.vehicle >= 1 && c.tau[p.vehicle] > 0) add(p.vehicle, p.t + c.tau[p.vehicle], order + 1);
      // On a ring car 1 follows car n.
      const std::size_t next = p.vehicle < c.n ? p.vehicle + 1 : c.ring ? 1 : 0;
      if (next) add(next, p.t + c.tau[next], order + 1);
    }
  }
  std::sort(all.begin(), all.end());
  all.erase(std::unique(all.begin(), all.end(), [](double a, double b) { return b - a < 1e-12; }), all.end());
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
