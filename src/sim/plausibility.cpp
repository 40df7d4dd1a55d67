#include "ccfm/sim/plausibility.hpp"

#include <cstdio>

namespace ccfm {

std::string to_string(FlagKind k) {
  switch (k) {
    case FlagKind::NegativeSpeed: return "negative_speed";
    case FlagKind::HardBraking: return "braking_beyond_9";
    case FlagKind::HardAcceleration: return "acceleration_beyond_5";
  }
  return "?";
}

namespace {
PlausibilityFlag make_flag(FlagKind k, double t, std::size_t vehicle, double value) {
  // What each kind measures, its unit, and what it means, by FlagKind.
  static const char* const what[][3] = {
      {"speed", "m/s", "below zero: the car reverses, which traffic does not (the law allows it for integer m)"},
      {"acceleration", "m/s^2", "harder braking than a car can (about -9 m/s^2 on dry asphalt)"},
      {"acceleration", "m/s^2", "beyond what a car can (about +5 m/s^2)"},
  };
  const auto& w = what[static_cast<int>(k)];
  char buf[256];
  std::snprintf(buf, sizeof buf, "t = %.6g s, vehicle %zu: %s %.4g %s, %s; the run goes on", t, vehicle, w[0], value,
                w[1], w[2]);
  return {k, t, vehicle, value, buf};
}
}  // namespace

void PlausibilityObserver::step(const StepData& s) {
  for (std::size_t i = 1; i <= followers_; ++i) {
    const double u = s.u1[i], a = s.a1[i];
    if (u < 0 && !found_[0]) found_[0] = make_flag(FlagKind::NegativeSpeed, s.t1, i, u);
    if (a < kPlausibleBraking && !found_[1]) found_[1] = make_flag(FlagKind::HardBraking, s.t1, i, a);
    if (a > kPlausibleAcceleration && !found_[2]) found_[2] = make_flag(FlagKind::HardAcceleration, s.t1, i, a);
  }
}

void PlausibilityObserver::begin_block(const BlockInfo& b) {
  Open& o = open_[b.block % 2];
  o.t.assign(b.t, b.t + b.steps + 1);
  o.steps = b.steps;
  for (First& f : o.first) f = {};
}

void PlausibilityObserver::vehicle_block(const VehicleBlock& v) {
  Open& o = open_[v.block % 2];
  const std::size_t K = o.steps;
  if (v.vehicle == 0 || K == 0) return;
  const double *u = v.u, *a = v.a;
  // One branch-free pass over the block (it vectorises); the rows only when it finds something.
  bool any = false;
  for (std::size_t k = 1; k <= K; ++k) any |= (u[k] < 0) | (a[k] < kPlausibleBraking) | (a[k] > kPlausibleAcceleration);
  if (!any) return;
  for (std::size_t k = 1; k <= K; ++k) {
    if (u[k] < 0) o.first[0].keep(k, v.vehicle, o.t[k], u[k]);
    if (a[k] < kPlausibleBraking) o.first[1].keep(k, v.vehicle, o.t[k], a[k]);
    if (a[k] > kPlausibleAcceleration) o.first[2].keep(k, v.vehicle, o.t[k], a[k]);
  }
}

void PlausibilityObserver::commit_block() {
  Open& o = open_[next_commit_++ % 2];
  for (int c = 0; c < 3; ++c)
    if (!found_[c] && o.first[c].row)
      found_[c] = make_flag(static_cast<FlagKind>(c), o.first[c].time, o.first[c].vehicle, o.first[c].value);
  o.steps = 0;
}

void PlausibilityObserver::discard_block() {
  for (Open& o : open_) o.steps = 0;
}

std::vector<PlausibilityFlag> PlausibilityObserver::result() const {
  std::vector<PlausibilityFlag> out;
  for (const auto& f : found_)
    if (f) out.push_back(*f);
  return out;
}

}  // namespace ccfm
