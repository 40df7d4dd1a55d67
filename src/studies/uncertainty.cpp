#include "ccfm/studies/uncertainty.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "ccfm/core/error.hpp"
#include "ccfm/core/ranges.hpp"
#include "ccfm/model/platoon.hpp"

namespace ccfm {

namespace {
constexpr double kLowQuantile = 0.001, kHighQuantile = 0.999;

std::uint64_t mix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}
}  // namespace

double normal_cdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

double normal_quantile(double p) {
  if (!(p > 0 && p < 1))
    return p == 0 ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
  // Acklam's rational approximation (relative error 1.15e-9), then one Halley
  // step on erfc, which brings it to rounding.
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  double x;
  if (p < 0.02425) {
    const double q = std::sqrt(-2 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else if (p > 1 - 0.02425) {
    const double q = std::sqrt(-2 * std::log1p(-p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  }
  const double e = normal_cdf(x) - p;
  const double u = e * std::sqrt(2 * std::numbers::pi) * std::exp(0.5 * x * x);
  return x - u / (1 + 0.5 * x * u);
}

double uniform_draw(std::uint64_t seed, std::uint64_t sample, std::uint64_t parameter) {
  const std::uint64_t h = mix(mix(mix(seed) ^ sample) ^ (parameter * 0xd1b54a32d192ed03ull));
  return (static_cast<double>(h >> 11) + 0.5) * 0x1.0p-53;  // in (0, 1), never 0 or 1
}

void UncertainValue::validate() const {
  auto finite = [&](double x, const char* name) {
    if (!std::isfinite(x)) throw ValidationError(name, format_number(x), "must be finite");
  };
  switch (kind) {
    case UncertainKind::Interval:
    case UncertainKind::Uniform:
      finite(p1, "min");
      finite(p2, "max");
      if (p1 > p2) throw ValidationError("min", format_number(p1), "must be <= max = " + format_number(p2));
      break;
    case UncertainKind::Normal:
      finite(p1, "mean");
      finite(p2, "sd");
      if (!(p2 > 0)) throw ValidationError("sd", format_number(p2), "must be > 0");
      break;
    case UncertainKind::LogNormal:
      finite(p1, "median");
      finite(p2, "sigma");
      if (!(p1 > 0)) throw ValidationError("median", format_number(p1), "must be > 0");
      if (!(p2 > 0)) throw ValidationError("sigma", format_number(p2), "must be > 0 (the sd of the log)");
      break;
    case UncertainKind::TruncatedNormal:
      finite(p1, "mean");
      finite(p2, "sd");
      finite(p3, "min");
      finite(p4, "max");
      if (!(p2 > 0)) throw ValidationError("sd", format_number(p2), "must be > 0");
      if (p3 >= p4) throw ValidationError("min", format_number(p3), "must be < max = " + format_number(p4));
      if (!(normal_cdf((p4 - p1) / p2) - normal_cdf((p3 - p1) / p2) > 1e-12))
        throw ValidationError("min", format_number(p3),
                              "and max = " + format_number(p4) + " hold no mass of normal(" + format_number(p1) + ", " +
                                  format_number(p2) + ")");
      break;
  }
}

double UncertainValue::quantile(double u) const {
  switch (kind) {
    case UncertainKind::Interval:
    case UncertainKind::Uniform: return p1 + (p2 - p1) * u;
    case UncertainKind::Normal: return p1 + p2 * normal_quantile(u);
    case UncertainKind::LogNormal: return p1 * std::exp(p2 * normal_quantile(u));
    case UncertainKind::TruncatedNormal: {
      const double a = normal_cdf((p3 - p1) / p2), b = normal_cdf((p4 - p1) / p2);
      return std::clamp(p1 + p2 * normal_quantile(a + (b - a) * u), p3, p4);
    }
  }
  return p1;
}

double UncertainValue::nominal() const {
  return kind == UncertainKind::Interval || kind == UncertainKind::Uniform ? 0.5 * (p1 + p2) : quantile(0.5);
}

double UncertainValue::lower() const {
  if (kind == UncertainKind::TruncatedNormal) return p3;
  return bounded() ? p1 : quantile(kLowQuantile);
}

double UncertainValue::upper() const {
  if (kind == UncertainKind::TruncatedNormal) return p4;
  return bounded() ? p2 : quantile(kHighQuantile);
}

std::string UncertainValue::describe() const {
  const auto f = [](double x) { return format_number(x); };
  switch (kind) {
    case UncertainKind::Interval: return "interval [" + f(p1) + ", " + f(p2) + "]";
    case UncertainKind::Uniform: return "uniform(" + f(p1) + ", " + f(p2) + ")";
    case UncertainKind::Normal: return "normal(mean " + f(p1) + ", sd " + f(p2) + ")";
    case UncertainKind::LogNormal: return "lognormal(median " + f(p1) + ", sigma " + f(p2) + ")";
    case UncertainKind::TruncatedNormal:
      return "truncated_normal(mean " + f(p1) + ", sd " + f(p2) + ", [" + f(p3) + ", " + f(p4) + "])";
  }
  return "?";
}

void require_valid(UncertainParameter::Field f, double x) {
  using Field = UncertainParameter::Field;
  switch (f) {
    case Field::Alpha: Vehicle(x, 0.0, 1.0); break;
    case Field::Tau: Vehicle(1.0, x, 1.0); break;
    case Field::Headway: Vehicle(1.0, 0.0, x); break;
    case Field::ActuatorLag: Vehicle(1.0, 0.0, 1.0, x); break;
    case Field::M: Platoon(x, 1.0, 1.0, {Vehicle(1.0, 0.0, 1.0)}); break;
    case Field::L: Platoon(2.0, x, 1.0, {Vehicle(1.0, 0.0, 1.0)}); break;
    case Field::LeaderSpeed: require_range("speed", x, ranges::kSpeedMin, false, ranges::kSpeedMax, false); break;
    case Field::RoadLength:
      if (!(x > 0 && std::isfinite(x))) throw ValidationError("length", format_number(x), "must be > 0 and finite");
      break;
    case Field::LawKey: break;  // its range is the parameter's: the overload below
  }
}

void require_valid(const UncertainParameter& p, double x) {
  if (p.field != UncertainParameter::Field::LawKey) return require_valid(p.field, x);
  require_range(p.name, x, p.lo, p.lo_open, p.hi, p.hi_open);
}

std::string UncertainParameter::key() const {
  switch (field) {
    case Field::Alpha: return "vehicle." + std::to_string(vehicle) + ".alpha";
    case Field::Tau: return "vehicle." + std::to_string(vehicle) + ".tau";
    case Field::Headway: return "vehicle." + std::to_string(vehicle) + ".headway";
    case Field::ActuatorLag: return "vehicle." + std::to_string(vehicle) + ".actuator_lag";
    case Field::LeaderSpeed: return "leader.speed";
    case Field::M: return "m";
    case Field::L: return "l";
    case Field::RoadLength: return "road.length";
    case Field::LawKey: return "vehicle." + std::to_string(vehicle) + "." + name;
  }
  return "?";
}

}  // namespace ccfm
