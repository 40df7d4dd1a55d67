#include "ccfm/model/leader.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "ccfm/core/error.hpp"
#include "ccfm/core/ranges.hpp"

namespace ccfm {

namespace {
constexpr double kTwoPi = 2.0 * std::numbers::pi;

template <class... Ts>
struct overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
overloaded(Ts...) -> overloaded<Ts...>;

using namespace ranges;
void check_speed(const char* key, double x) {
  require_range(std::string("leader.") + key, x, kSpeedMin, false, kSpeedMax, false);
}
void time_range(const char* key, double x) {
  require_range(std::string("leader.") + key, x, 0, false, kTimeMax, false);
}
void period_range(const char* key, double x) {
  require_range(std::string("leader.") + key, x, kPeriodMin, false, kTimeMax, false);
}

// Index of the table segment containing t (t inside [time[0], time.back()]).
std::size_t segment(const SpeedTable& tab, double t) {
  auto it = std::upper_bound(tab.time.begin(), tab.time.end(), t);
  std::size_t j = static_cast<std::size_t>(it - tab.time.begin());
  return std::clamp<std::size_t>(j, 1, tab.time.size() - 1) - 1;
}

// Integral of the raised-cosine deficit over [time, time + s], s in [0, duration].
// Before and after the dip (most calls) the same numbers without a sine each:
// at s = 0 the formula gives 0, and at its end its argument is 2 pi to the last bit.
double dip_deficit(const SpeedDip& d, double s) {
  if (s == 0) return 0.0;
  static const double sin_two_pi = std::sin(kTwoPi);
  const double arg = kTwoPi * s / d.duration;
  return d.depth * (s / 2.0 - d.duration / (2.0 * kTwoPi) * (arg == kTwoPi ? sin_two_pi : std::sin(arg)));
}
}  // namespace

LeaderProfile::LeaderProfile(Kind kind) : kind_(std::move(kind)) {
  std::visit(overloaded{
                 [](const ConstantSpeed& k) { check_speed("speed", k.speed); },
                 [](const ExponentialApproach& k) {
                   check_speed("speed", k.speed);
                   require_range("leader.rate", k.rate, 0, true, kRateMax, false);
                 },
                 [](const SpeedStep& k) {
                   check_speed("speed", k.speed);
                   require_range("leader.initial_speed", k.initial_speed, 0, false, kSpeedMax, false);
                   time_range("time", k.time);
                 },
                 [](const SpeedDip& k) {
                   check_speed("speed", k.speed);
                   require_range("leader.depth", k.depth, 0, true, k.speed, false);
                   time_range("time", k.time);
                   period_range("duration", k.duration);
                 },
                 [](const SineSpeed& k) {
                   check_speed("speed", k.speed);
                   require_range("leader.amplitude", k.amplitude, 0, false, k.speed, false);
                   period_range("period", k.period);
                 },
                 [this](const SpeedTable& k) {
                   if (k.time.size() < 2 || k.time.size() != k.speed.size())
                     throw ValidationError("leader.file", std::to_string(k.time.size()) + " rows",
                                           "a speed table needs at least two (time, speed) rows");
                   for (std::size_t j = 0; j < k.time.size(); ++j) {
                     const std::string row = "leader.file row " + std::to_string(j + 1);
                     require_range(row + " time", k.time[j], -kTimeMax, false, kTimeMax, false);
                     require_range(row + " speed", k.speed[j], 0, false, kSpeedMax, false);
                     if (j > 0 && !(k.time[j] > k.time[j - 1]))
                       throw ValidationError(row + " time", format_number(k.time[j]), "times must increase strictly");
                   }
                   if (k.time.front() > 0.0)
                     throw ValidationError("leader.file row 1 time", format_number(k.time.front()),
                                           "the table must start at or before t = 0");
                   if (!(k.speed.back() >= kSpeedMin))
                     throw ValidationError("leader.file last speed", format_number(k.speed.back()),
                                           "the final speed must be >= " + format_number(kSpeedMin) + " m/s");
                   // x0(t) anchored so that x0(0) = 0.
                   table_position_.assign(k.time.size(), 0.0);
                   for (std::size_t j = 1; j < k.time.size(); ++j)
                     table_position_[j] =
                         table_position_[j - 1] + 0.5 * (k.speed[j] + k.speed[j - 1]) * (k.time[j] - k.time[j - 1]);
                 },
             },
             kind_);
  if (std::holds_alternative<SpeedTable>(kind_)) {  // anchor the table's positions at x0(0) = 0
    const double x_at_0 = position(0.0);
    for (double& x : table_position_) x -= x_at_0;
  }
}

double LeaderProfile::speed(double t) const {
  return std::visit(overloaded{
                        [](const ConstantSpeed& k) { return k.speed; },
                        [t](const ExponentialApproach& k) { return t <= 0 ? 0.0 : k.speed * -std::expm1(-k.rate * t); },
                        [t](const SpeedStep& k) { return t < k.time ? k.initial_speed : k.speed; },
                        [t](const SpeedDip& k) {
                          const double s = t - k.time;
                          if (s <= 0 || s >= k.duration) return k.speed;
                          return k.speed - k.depth * 0.5 * (1.0 - std::cos(kTwoPi * s / k.duration));
                        },
                        [t](const SineSpeed& k) {
                          return t <= 0 ? k.speed : k.speed + k.amplitude * std::sin(kTwoPi * t / k.period);
                        },
                        [t](const SpeedTable& k) {
                          if (t <= k.time.front()) return k.speed.front();
                          if (t >= k.time.back()) return k.speed.back();
                          const std::size_t j = segment(k, t);
                          const double w = (t - k.time[j]) / (k.time[j + 1] - k.time[j]);
                          return k.speed[j] + w * (k.speed[j + 1] - k.speed[j]);
                        },
                    },
                    kind_);
}

double LeaderProfile::acceleration(double t) const {
  return std::visit(
      overloaded{
          [](const ConstantSpeed&) { return 0.0; },
          [t](const ExponentialApproach& k) { return t < 0 ? 0.0 : k.speed * k.rate * std::exp(-k.rate * t); },
          [](const SpeedStep&) { return 0.0; },  // a jump in speed: no finite acceleration
          [t](const SpeedDip& k) {
            const double s = t - k.time;
            if (s <= 0 || s >= k.duration) return 0.0;
            return -k.depth * 0.5 * kTwoPi / k.duration * std::sin(kTwoPi * s / k.duration);
          },
          [t](const SineSpeed& k) {
            return t < 0 ? 0.0 : k.amplitude * kTwoPi / k.period * std::cos(kTwoPi * t / k.period);
          },
          [t](const SpeedTable& k) {
            if (t < k.time.front() || t >= k.time.back()) return 0.0;
            const std::size_t j = segment(k, t);
            return (k.speed[j + 1] - k.speed[j]) / (k.time[j + 1] - k.time[j]);
          },
      },
      kind_);
}

double LeaderProfile::position(double t) const {
  return std::visit(
      overloaded{
          [t](const ConstantSpeed& k) { return k.speed * t; },
          [t](const ExponentialApproach& k) { return t <= 0 ? 0.0 : k.speed * (t + std::expm1(-k.rate * t) / k.rate); },
          [t](const SpeedStep& k) {
            // x0(0) = 0; the speed is initial_speed before `time`.
            if (t < k.time) return k.initial_speed * t;
            return k.initial_speed * k.time + k.speed * (t - k.time);
          },
          [t](const SpeedDip& k) {
            const double s = std::clamp(t - k.time, 0.0, k.duration);
            const double s0 = std::clamp(-k.time, 0.0, k.duration);  // deficit already before 0
            return k.speed * t - (dip_deficit(k, s) - dip_deficit(k, s0));
          },
          [t](const SineSpeed& k) {
            if (t <= 0) return k.speed * t;
            return k.speed * t + k.amplitude * k.period / kTwoPi * (1.0 - std::cos(kTwoPi * t / k.period));
          },
          [this, t](const SpeedTable& k) {
            if (t <= k.time.front()) return table_position_.front() + k.speed.front() * (t - k.time.front());
            if (t >= k.time.back()) return table_position_.back() + k.speed.back() * (t - k.time.back());
            const std::size_t j = segment(k, t);
            const double h = t - k.time[j];
            const double slope = (k.speed[j + 1] - k.speed[j]) / (k.time[j + 1] - k.time[j]);
            return table_position_[j] + k.speed[j] * h + 0.5 * slope * h * h;
          },
      },
      kind_);
}

double LeaderProfile::final_speed() const {
  return std::visit(overloaded{
                        [](const SpeedTable& k) { return k.speed.back(); },
                        [](const auto& k) { return k.speed; },
                    },
                    kind_);
}

std::pair<double, double> LeaderProfile::speed_range() const {
  return std::visit(overloaded{
                        [](const ConstantSpeed& k) {
                          return std::pair{k.speed, k.speed};
                        },
                        [](const ExponentialApproach& k) {
                          return std::pair{0.0, k.speed};
                        },
                        [](const SpeedStep& k) {
                          return std::pair{std::min(k.initial_speed, k.speed), std::max(k.initial_speed, k.speed)};
                        },
                        [](const SpeedDip& k) {
                          return std::pair{k.speed - k.depth, k.speed};
                        },
                        [](const SineSpeed& k) {
                          return std::pair{k.speed - k.amplitude, k.speed + k.amplitude};
                        },
                        [](const SpeedTable& k) {
                          const auto [lo, hi] = std::minmax_element(k.speed.begin(), k.speed.end());
                          return std::pair{*lo, *hi};
                        },
                    },
                    kind_);
}

double LeaderProfile::speed_before(double t) const {
  if (const auto* k = std::get_if<SpeedStep>(&kind_)) return t <= k->time ? k->initial_speed : k->speed;
  return speed(t);  // every other profile is continuous for t > 0
}

std::vector<double> LeaderProfile::speed_jumps() const {
  if (const auto* k = std::get_if<SpeedStep>(&kind_); k && k->time > 0 && k->speed != k->initial_speed)
    return {k->time};
  return {};
}

std::vector<double> LeaderProfile::breakpoints() const {
  return std::visit(overloaded{
                        [](const ConstantSpeed&) { return std::vector<double>{}; },
                        [](const ExponentialApproach&) { return std::vector<double>{0.0}; },
                        [](const SpeedStep& k) { return std::vector<double>{k.time}; },
                        [](const SpeedDip& k) {
                          return std::vector<double>{k.time, k.time + k.duration};
                        },
                        [](const SineSpeed&) { return std::vector<double>{0.0}; },
                        [](const SpeedTable& k) { return k.time; },
                    },
                    kind_);
}

int LeaderProfile::breakpoint_order() const {
  return std::visit(overloaded{
                        [](const SpeedStep&) { return 1; },
                        [](const SpeedTable&) { return 2; },
                        // U - d (1 - cos)/2 starts and ends with zero acceleration: the jerk jumps.
                        [](const SpeedDip&) { return 3; },
                        [](const auto&) { return 1; },
                    },
                    kind_);
}

std::string LeaderProfile::name() const {
  static const char* names[] = {"constant", "exponential", "step", "dip", "sine", "table"};
  return names[kind_.index()];
}

}  // namespace ccfm
