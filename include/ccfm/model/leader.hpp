#pragma once
// The lead vehicle's prescribed speed u0(t) (m/s) and position x0(t) (m),
// with x0(0) = 0. Before t = 0 the leader moves at its initial speed.
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace ccfm {

struct ConstantSpeed {
  double speed;
  bool operator==(const ConstantSpeed&) const = default;
};
/// u0 = speed (1 - exp(-rate t)): the paper's 10 (1 - e^{-10 t}).
struct ExponentialApproach {
  double speed, rate;
  bool operator==(const ExponentialApproach&) const = default;
};
/// u0 = initial_speed before `time`, `speed` from then on.
struct SpeedStep {
  double speed, initial_speed, time;
  bool operator==(const SpeedStep&) const = default;
};
/// A smooth (raised-cosine) dip of `depth` m/s lasting `duration` s from `time`:
/// u0 = speed - depth (1 - cos(2 pi (t - time) / duration)) / 2 inside it.
struct SpeedDip {
  double speed, depth, time, duration;
  bool operator==(const SpeedDip&) const = default;
};
/// u0 = speed + amplitude sin(2 pi t / period).
struct SineSpeed {
  double speed, amplitude, period;
  bool operator==(const SineSpeed&) const = default;
};
/// Piecewise-linear speed through (time, speed) points, constant beyond the ends.
/// `file` is where it was read from (empty if built in code), for provenance.
struct SpeedTable {
  std::vector<double> time, speed;
  std::string file;
  bool operator==(const SpeedTable&) const = default;
};

class LeaderProfile {
 public:
  using Kind = std::variant<ConstantSpeed, ExponentialApproach, SpeedStep, SpeedDip, SineSpeed, SpeedTable>;
  /// Validates the kind's parameters (ValidationError naming "leader.<key>").
  explicit LeaderProfile(Kind kind);

  double speed(double t) const;  // right-continuous where the speed jumps
  /// The left limit of u0 at t (differs from speed(t) only at a jump).
  double speed_before(double t) const;
  /// Times t > 0 at which u0 itself jumps (a subset of breakpoints()).
  std::vector<double> speed_jumps() const;
  double acceleration(double t) const;
  double position(double t) const;
  /// The equilibrium speed U the platoon settles to (the paper's x0-dot).
  double final_speed() const;
  double initial_speed() const { return speed(0.0); }
  /// [min, max] of u0(t) over t >= 0: every speed the profile visits.
  std::pair<double, double> speed_range() const;
  /// Times at which u0 or its derivative jumps (derivative discontinuities).
  std::vector<double> breakpoints() const;
  /// The lowest derivative of the leader's position that jumps at its breakpoints
  /// after t = 0: 1 (the speed: step), 2 (the acceleration: table), 3 (the jerk: dip).
  int breakpoint_order() const;
  std::string name() const;
  const Kind& kind() const noexcept { return kind_; }
  bool operator==(const LeaderProfile&) const = default;

 private:
  Kind kind_;
  std::vector<double> table_position_;  // x0 at each table time
};

}  // namespace ccfm
