#pragma once
// The linear constant-time-headway law of adaptive cruise control:
//   a = k1 (s - s0 - time_headway v) + k2 dv,   every input at t - tau.
// Its spacing policy s*(v) = s0 + time_headway v is the equilibrium at every
// speed; k1 pulls the spacing to it and k2 damps the relative speed.
#include <array>
#include <limits>
#include <span>

#include "ccfm/model/law.hpp"

namespace ccfm::laws {

struct Acc {
  static constexpr std::string_view kName = "acc";
  struct Params {
    double k1;            // 1/s^2
    double k2;            // 1/s
    double s0;            // m, the standstill spacing (the car's length included)
    double time_headway;  // s
  };
  static std::span<const LawParameter<Params>> parameters() {
    constexpr double inf = std::numeric_limits<double>::infinity();
    static constexpr std::array<LawParameter<Params>, 4> table{{
        // Typical: SUMO's ACC gains after Milanes and Shladover (2014), a common time headway.
        {"k1", "1/s^2", 0.0, inf, true, true, std::nullopt, &Params::k1, 0.23},
        {"k2", "1/s", 0.0, inf, false, true, std::nullopt, &Params::k2, 0.07},
        {"s0", "m", 0.0, inf, false, true, 2.0, &Params::s0},
        {"time_headway", "s", 0.0, inf, false, true, std::nullopt, &Params::time_headway, 1.5},
    }};
    return table;
  }

  template <class T>
  T acceleration(const Params& p, const LawInputs<T>& x) const {
    return p.k1 * (x.s - T(p.s0) - p.time_headway * x.v) + p.k2 * x.dv;
  }
  EquilibriumSpacing equilibrium(const Params& p, double v) const {
    return EquilibriumSpacing::at(p.s0 + p.time_headway * v);
  }
};

static_assert(Law<Acc>);

}  // namespace ccfm::laws
