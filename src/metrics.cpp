#include "ccfm/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ccfm {

MetricsObserver::MetricsObserver(std::size_t n, double epsilon, double duration, double window)
    : epsilon_(epsilon),
      window_start_(std::max(0.0, duration - window)),
      duration_(duration),
      last_outside_(n + 1, 0.0),
      vmin_(n + 1, std::numeric_limits<double>::infinity()),
      vmax_(n + 1, -std::numeric_limits<double>::infinity()),
      ever_outside_(n + 1, false) {
  out_.vehicles.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    out_.vehicles[i].index = i + 1;
    out_.vehicles[i].min_headway = std::numeric_limits<double>::infinity();
    out_.vehicles[i].max_headway = -std::numeric_limits<double>::infinity();
  }
}

void MetricsObserver::record(double t, const double* x, const double* u) {
  const std::size_t n = out_.vehicles.size();
  for (std::size_t i = 1; i <= n; ++i) {
    VehicleMetrics& m = out_.vehicles[i - 1];
    const double v = u[i - 1] - u[i], gap = x[i - 1] - x[i];
    if (std::abs(v) > epsilon_) {
      last_outside_[i] = t;
      ever_outside_[i] = true;
    }
    m.peak_relative_speed = std::max(m.peak_relative_speed, std::abs(v));
    m.min_headway = std::min(m.min_headway, gap);
    m.max_headway = std::max(m.max_headway, gap);
    m.final_headway = gap;
    m.final_relative_speed = v;
    if (t >= window_start_) {
      vmin_[i] = std::min(vmin_[i], v);
      vmax_[i] = std::max(vmax_[i], v);
    }
  }
  out_.final_time = t;
}

void MetricsObserver::start(const StepData& s) { record(s.t1, s.x1, s.u1); }
void MetricsObserver::step(const StepData& s) { record(s.t1, s.x1, s.u1); }

void MetricsObserver::finish(const StopEvent& e) {
  window_complete_ = e.cause == StopCause::Completed && out_.final_time >= duration_ * (1 - 1e-12);
  bool all = true;
  double te = 0.0;
  for (std::size_t i = 1; i <= out_.vehicles.size(); ++i) {
    VehicleMetrics& m = out_.vehicles[i - 1];
    const bool inside_at_end = std::abs(m.final_relative_speed) <= epsilon_;
    if (inside_at_end) {
      m.settling_time = ever_outside_[i] ? last_outside_[i] : 0.0;
      te = std::max(te, *m.settling_time);
    } else {
      all = false;
    }
    if (window_complete_) m.window_amplitude = 0.5 * (vmax_[i] - vmin_[i]);
  }
  if (all) out_.platoon_settling_time = te;
}

}  // namespace ccfm
