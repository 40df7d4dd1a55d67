#pragma once
// The optimal velocity model (Bando, Hasebe, Nakayama, Shibata, Sugiyama 1995):
//   a = alpha (V(s) - v),   V(s) = (v_max / 2) (tanh((s - s_c) / w) + tanh(s_c / w)),
// every input at t - tau. A follower relaxes at rate alpha to the speed its
// spacing calls for; V rises from V(0) = 0 to V(inf) = (v_max / 2)(1 + tanh(s_c / w)),
// steepest at s = s_c. Bando's dimensionless form is v_max = 2, s_c = 2, w = 1.
#include <array>
#include <cmath>
#include <limits>
#include <span>

#include "ccfm/core/vector_math.hpp"
#include "ccfm/model/law.hpp"

namespace ccfm::laws {

/// Bando's optimal velocity V(s) = (v_max / 2) (tanh((s - s_c) / w) + tanh(s_c / w)), m/s.
template <class T>
T bando_velocity(double v_max, double s_c, double w, const T& s) {
  using std::tanh;
  return (v_max / 2) * (tanh((s - T(s_c)) / T(w)) + std::tanh(s_c / w));
}
/// The spacing with V(s) = v: s_c + w atanh(2 v / v_max - tanh(s_c / w)); none
/// once v reaches V(inf) = (v_max / 2)(1 + tanh(s_c / w)), the fastest V allows.
inline EquilibriumSpacing bando_spacing(double v_max, double s_c, double w, double v) {
  const double z = 2 * v / v_max - std::tanh(s_c / w);
  if (!(z > -1 && z < 1)) return EquilibriumSpacing::none();
  return EquilibriumSpacing::at(s_c + w * std::atanh(z));
}

/// Bando's V(s) on doubles for the simulator's loops: tanh(s_c / w) computed
/// once, the other tanh one that vectorises (within 4e-16 of std::tanh, so V
/// within 4e-16 v_max of bando_velocity's).
struct BandoVelocity {
  double half_v_max, s_c, inv_w, tanh_c;
  BandoVelocity(double v_max, double s_c_, double w)
      : half_v_max(v_max / 2), s_c(s_c_), inv_w(1 / w), tanh_c(std::tanh(s_c_ / w)) {}
  double operator()(double s) const { return half_v_max * (tanh_vectorisable((s - s_c) * inv_w) + tanh_c); }
};

struct Ovm {
  static constexpr std::string_view kName = "ovm";
  struct Params {
    double alpha;  // 1/s, the sensitivity
    double v_max;  // m/s
    double s_c;    // m, where V is steepest
    double w;      // m, the width of V's rise
  };
  static std::span<const LawParameter<Params>> parameters() {
    constexpr double inf = std::numeric_limits<double>::infinity();
    static constexpr std::array<LawParameter<Params>, 4> table{{
        // Typical: a sensitivity of 1/s, a top speed of 33 m/s, and a transition
        // width of 10 m (Bando's dimensionless w = 1 is too sharp for a road in metres).
        {"alpha", "1/s", 0.0, inf, true, true, std::nullopt, &Params::alpha, 1.0},
        {"v_max", "m/s", 0.0, inf, true, true, std::nullopt, &Params::v_max, 33.0},
        {"s_c", "m", 0.0, inf, false, true, std::nullopt, &Params::s_c, 25.0},
        {"w", "m", 0.0, inf, true, true, 1.0, &Params::w, 10.0},
    }};
    return table;
  }

  template <class T>
  T acceleration(const Params& p, const LawInputs<T>& x) const {
    return p.alpha * (bando_velocity(p.v_max, p.s_c, p.w, x.s) - x.v);
  }
  EquilibriumSpacing equilibrium(const Params& p, double v) const { return bando_spacing(p.v_max, p.s_c, p.w, v); }
  struct Kernel {
    double alpha;
    BandoVelocity V;
    Kernel(const Ovm&, const Params& p) : alpha(p.alpha), V(p.v_max, p.s_c, p.w) {}
    double operator()(const LawInputs<double>& x) const { return alpha * (V(x.s) - x.v); }
  };
};

static_assert(Law<Ovm>);

}  // namespace ccfm::laws
