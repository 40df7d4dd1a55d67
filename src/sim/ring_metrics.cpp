#include "ccfm/sim/ring_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ccfm {

RingMetricsObserver::RingMetricsObserver(std::size_t cars, double length, double duration, double window, double sample)
    : n_(cars), L_(length), sample_(sample), stopped_(cars + 1, false) {
  out_.window_start = std::max(0.0, duration - window);
  next_ = out_.window_start;
  constexpr double inf = std::numeric_limits<double>::infinity();
  vmin_ = smin_ = inf;
  vmax_ = smax_ = -inf;
  for (std::size_t i = 1; i <= cars; ++i) out_.cars.push_back({i, inf, -inf, 0});
}

void RingMetricsObserver::step(const StepData& d) {
  while (next_ <= d.t1 + 1e-12 * std::max(1.0, d.t1)) {
    const double t = std::min(next_, d.t1);
    double slowest_u = std::numeric_limits<double>::infinity(), slowest_x = 0.0;
    double ahead = d.at(0, t).x;  // column 0 is car N's image: car 1's spacing too
    for (std::size_t i = 1; i <= n_; ++i) {
      const StepData::Point p = d.at(i, t);
      const double s = ahead - p.x;
      ahead = p.x;
      RingCarMetrics& c = out_.cars[i - 1];
      c.min_speed = std::min(c.min_speed, p.u);
      c.max_speed = std::max(c.max_speed, p.u);
      const bool stop = p.u < RingMetrics::kStopSpeed;
      if (stop && !stopped_[i]) ++c.stops;
      stopped_[i] = stop;
      vmin_ = std::min(vmin_, p.u);
      vmax_ = std::max(vmax_, p.u);
      smin_ = std::min(smin_, s);
      smax_ = std::max(smax_, s);
      if (p.u < slowest_u) slowest_u = p.u, slowest_x = p.x;
    }
    // The slowest car's place round the ring, unwrapped against the previous sample's.
    double X = std::fmod(slowest_x, L_);
    if (!X_.empty()) {
      double dX = std::remainder(X - std::fmod(X_.back(), L_), L_);
      X = X_.back() + dX;
    }
    t_.push_back(t);
    X_.push_back(X);
    ++out_.samples;
    next_ += sample_;
  }
}

const RingMetrics& RingMetricsObserver::result() {
  if (done_ || out_.samples == 0) return out_;
  done_ = true;
  out_.speed_amplitude = (vmax_ - vmin_) / 2;
  out_.spacing_amplitude = (smax_ - smin_) / 2;
  out_.jam = vmax_ - vmin_ > RingMetrics::kJamSpread;
  if (out_.jam && t_.size() >= 2) {
    double mt = 0, mx = 0;
    for (std::size_t k = 0; k < t_.size(); ++k) mt += t_[k], mx += X_[k];
    mt /= static_cast<double>(t_.size());
    mx /= static_cast<double>(t_.size());
    double sxy = 0, sxx = 0;
    for (std::size_t k = 0; k < t_.size(); ++k) sxy += (t_[k] - mt) * (X_[k] - mx), sxx += (t_[k] - mt) * (t_[k] - mt);
    if (sxx > 0) out_.wave_speed = sxy / sxx;
  }
  return out_;
}

}  // namespace ccfm
