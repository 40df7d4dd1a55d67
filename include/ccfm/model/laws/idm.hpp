#pragma once
// The intelligent driver model (Treiber, Hennecke, Helbing, Phys. Rev. E 62 (2000) 1805):
//   a = a_max (1 - (v / v0)^delta - (s_star / s)^2),
//   s_star = s0 + v time_headway - v dv / (2 sqrt(a_max b_comf)),   every input at t - tau.
// A free-road term that brings v to the desired speed v0 and an interaction
// term that keeps the desired gap s_star, which grows when closing in (dv < 0).
// In steady flow (dv = 0): s*(v) = (s0 + v time_headway) / sqrt(1 - (v / v0)^delta),
// none at v >= v0.
#include <array>
#include <cmath>
#include <limits>
#include <span>

#include "ccfm/model/law.hpp"

namespace ccfm::laws {

struct Idm {
  static constexpr std::string_view kName = "idm";
  struct Params {
    double a_max;         // m/s^2, the maximum acceleration
    double b_comf;        // m/s^2, the comfortable deceleration
    double v0;            // m/s, the desired speed
    double time_headway;  // s
    double s0;            // m, the jam spacing (the car's length included)
    double delta;         // the free-road exponent
  };
  static std::span<const LawParameter<Params>> parameters() {
    constexpr double inf = std::numeric_limits<double>::infinity();
    static constexpr std::array<LawParameter<Params>, 6> table{{
        // Typical: Treiber and Kesting's (2013) motorway values.
        {"a_max", "m/s^2", 0.0, inf, true, true, std::nullopt, &Params::a_max, 1.0},
        {"b_comf", "m/s^2", 0.0, inf, true, true, std::nullopt, &Params::b_comf, 1.5},
        {"v0", "m/s", 0.0, inf, true, true, std::nullopt, &Params::v0, 33.0},
        {"time_headway", "s", 0.0, inf, false, true, std::nullopt, &Params::time_headway, 1.5},
        {"s0", "m", 0.0, inf, false, true, 2.0, &Params::s0},
        {"delta", "1", 0.0, inf, true, true, 4.0, &Params::delta},
    }};
    return table;
  }

  template <class T>
  T acceleration(const Params& p, const LawInputs<T>& x) const {
    using std::pow;
    const T s_star = T(p.s0) + p.time_headway * x.v - x.v * x.dv / (2 * std::sqrt(p.a_max * p.b_comf));
    const T r = s_star / x.s;
    return p.a_max * (T(1.0) - pow(x.v / T(p.v0), p.delta) - r * r);
  }
  EquilibriumSpacing equilibrium(const Params& p, double v) const {
    const double free = 1 - std::pow(v / p.v0, p.delta);
    if (!(free > 0) || !(v >= 0)) return EquilibriumSpacing::none();
    return EquilibriumSpacing::at((p.s0 + v * p.time_headway) / std::sqrt(free));
  }
  /// 2 sqrt(a_max b_comf) computed once; (v / v0)^delta by multiplications
  /// for delta = 1, 2, 4 (the literature's values; within 2 ulp of pow), by pow otherwise.
  struct Kernel {
    double a_max, s0, time_headway, v0, delta, two_sqrt_ab;
    int power;  // delta when it is 1, 2 or 4; else 0 (pow)
    Kernel(const Idm&, const Params& p)
        : a_max(p.a_max),
          s0(p.s0),
          time_headway(p.time_headway),
          v0(p.v0),
          delta(p.delta),
          two_sqrt_ab(2 * std::sqrt(p.a_max * p.b_comf)),
          power(p.delta == 1 || p.delta == 2 || p.delta == 4 ? static_cast<int>(p.delta) : 0) {}
    double operator()(const LawInputs<double>& x) const {
      const double s_star = s0 + time_headway * x.v - x.v * x.dv / two_sqrt_ab;
      const double r = s_star / x.s;
      const double q = x.v / v0, q2 = q * q;
      const double free = power == 4 ? q2 * q2 : power == 2 ? q2 : power == 1 ? q : std::pow(q, delta);
      return a_max * (1.0 - free - r * r);
    }
  };
};

static_assert(Law<Idm>);

}  // namespace ccfm::laws
