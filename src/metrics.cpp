#include "ccfm/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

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
    : epsilon_(epsilon), window_start_(std::max(0.0, duration - window)), duration_(duration), run_(n), block_(n) {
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
  info_ = b;
  for (Running& r : block_) r = Running();
}

void MetricsObserver::vehicle_block(const VehicleBlock& v) {
  if (v.vehicle == 0) return;
  Running& r = block_[v.vehicle - 1];
  for (std::size_t k = 1; k <= info_.steps; ++k)
    r.add(info_.t[k], v.u_lead[k] - v.u[k], v.x_lead[k] - v.x[k], epsilon_, window_start_);
}

void MetricsObserver::commit_block() {
  for (std::size_t i = 0; i < run_.size(); ++i) run_[i].merge(block_[i]);
  if (info_.steps > 0) out_.final_time = info_.t[info_.steps];
}

void MetricsObserver::discard_block() { info_.steps = 0; }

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
