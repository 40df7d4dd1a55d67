#pragma once
// Uncertain parameters: a scenario number given as an interval or a
// distribution instead of a value (`alpha = { min = 0.4, max = 0.9 }`,
// `tau = { distribution = "lognormal", median = 0.5, sigma = 0.2 }`). Every
// command but `robust` uses the nominal value; `robust` uses the rest.
#include <cstdint>
#include <string>
#include <vector>

namespace ccfm {

enum class UncertainKind { Interval, Uniform, Normal, LogNormal, TruncatedNormal };

/// One uncertain number. Parameters by kind: Interval/Uniform (min, max);
/// Normal (mean, sd); LogNormal (median, sigma of the log); TruncatedNormal
/// (mean, sd, min, max).
struct UncertainValue {
  UncertainKind kind = UncertainKind::Interval;
  double p1 = 0, p2 = 0, p3 = 0, p4 = 0;

  /// Throws ValidationError (field "") for min > max, sd <= 0, sigma <= 0,
  /// median <= 0, a truncation interval with no mass, or non-finite parameters.
  void validate() const;
  /// The value every other command uses: the interval's midpoint, the distribution's median.
  double nominal() const;
  /// The inverse CDF at u in (0, 1) (an interval is drawn uniformly).
  double quantile(double u) const;
  /// The range the guaranteed analysis covers: the support when it is bounded,
  /// else the 0.1% and 99.9% quantiles (`bounded()` says which).
  double lower() const;
  double upper() const;
  bool bounded() const { return kind != UncertainKind::Normal && kind != UncertainKind::LogNormal; }
  /// "interval [0.4, 0.9]", "lognormal(median 0.5, sigma 0.2)", ...
  std::string describe() const;
};

/// Which number of the scenario is uncertain: a follower's (1-based index) or
/// a platoon-wide one (vehicle = 0: the leader's speed, m, l, a ring's length).
/// Under a law other than GHR a follower's law parameter is a `LawKey`, named
/// by its table's key and carrying the table's allowed range.
struct UncertainParameter {
  enum class Field { Alpha, Tau, Headway, ActuatorLag, LeaderSpeed, M, L, RoadLength, LawKey };
  Field field;
  std::size_t vehicle = 0;
  UncertainValue value;
  /// For a LawKey: the law's key and its allowed range (the table's).
  std::string name;
  double lo = 0, hi = 0;
  bool lo_open = false, hi_open = false;
  /// The dotted key, as --set names it: "vehicle.3.alpha", "leader.speed", "m", "road.length".
  std::string key() const;
};

/// Throws ValidationError unless x is a value the model accepts for the field
/// (the checks of Vehicle, Platoon and the leader's speed, one place for both
/// the parser's range check and the sampler's). A LawKey is checked against
/// its own range, by the overload that takes the parameter.
void require_valid(UncertainParameter::Field f, double x);
void require_valid(const UncertainParameter& p, double x);

/// [uncertainty]: how many Monte Carlo samples and from which seed.
struct UncertaintySettings {
  std::size_t samples = 10000;
  std::uint64_t seed = 1;
  // One range for the file's keys and the command line's flags: a variance needs
  // two samples; seeds are TOML integers (signed 64-bit), so non-negative ones.
  static constexpr std::int64_t kMinSamples = 2, kMaxSamples = 100000000;
  static constexpr std::int64_t kMaxSeed = INT64_MAX;
};

/// The standard normal CDF and its inverse (to ~1e-15 relative).
double normal_cdf(double x);
double normal_quantile(double p);

/// A counter-based uniform draw in (0, 1): a function of (seed, sample,
/// parameter) only, so that results do not depend on the order or the thread
/// that draws (SplitMix64 finalisers over the three).
double uniform_draw(std::uint64_t seed, std::uint64_t sample, std::uint64_t parameter);

}  // namespace ccfm
