#pragma once
// The full velocity difference model (Jiang, Wu, Zhu, Phys. Rev. E 64 (2001) 017101):
//   a = alpha (V(s) - v) + lambda dv,   every input at t - tau,
// Bando's optimal velocity V (ovm.hpp) with a response to the relative speed,
// which OVM lacks and which removes its unrealistically high decelerations.
// The equilibria are OVM's (dv = 0 there).
#include <array>
#include <limits>
#include <span>

#include "ccfm/model/law.hpp"
#include "ccfm/model/laws/ovm.hpp"

namespace ccfm::laws {

struct Fvdm {
  static constexpr std::string_view kName = "fvdm";
  struct Params {
    double alpha;   // 1/s
    double v_max;   // m/s
    double s_c;     // m
    double w;       // m
    double lambda;  // 1/s, the gain on the relative speed
  };
  static std::span<const LawParameter<Params>> parameters() {
    constexpr double inf = std::numeric_limits<double>::infinity();
    static constexpr std::array<LawParameter<Params>, 5> table{{
        // Typical: a sensitivity of 1/s, a top speed of 33 m/s, and a transition
        // width of 10 m (Bando's dimensionless w = 1 is too sharp for a road in metres).
        {"alpha", "1/s", 0.0, inf, true, true, std::nullopt, &Params::alpha, 1.0},
        {"v_max", "m/s", 0.0, inf, true, true, std::nullopt, &Params::v_max, 33.0},
        {"s_c", "m", 0.0, inf, false, true, std::nullopt, &Params::s_c, 25.0},
        {"w", "m", 0.0, inf, true, true, 1.0, &Params::w, 10.0},
        {"lambda", "1/s", 0.0, inf, false, true, std::nullopt, &Params::lambda, 0.4},
    }};
    return table;
  }

  template <class T>
  T acceleration(const Params& p, const LawInputs<T>& x) const {
    return p.alpha * (bando_velocity(p.v_max, p.s_c, p.w, x.s) - x.v) + p.lambda * x.dv;
  }
  EquilibriumSpacing equilibrium(const Params& p, double v) const { return bando_spacing(p.v_max, p.s_c, p.w, v); }
  struct Kernel {
    double alpha, lambda;
    BandoVelocity V;
    Kernel(const Fvdm&, const Params& p) : alpha(p.alpha), lambda(p.lambda), V(p.v_max, p.s_c, p.w) {}
    double operator()(const LawInputs<double>& x) const { return alpha * (V(x.s) - x.v) + lambda * x.dv; }
  };
};

static_assert(Law<Fvdm>);

}  // namespace ccfm::laws
