#pragma once
// The classical (Gazis-Herman-Rothery) law, the paper's model:
//   a = kappa alpha v^m dv / s^l,   every input at t - tau.
// Its parameters are the global exponents m, l and gain kappa (the law object)
// and each follower's sensitivity alpha (its Params). It has no spacing policy:
// with dv = 0 every spacing is an equilibrium, so its equilibria are a
// continuum and the linearised loop has a neutral root at 0 (headways drift).
#include <array>
#include <cmath>
#include <span>

#include "ccfm/core/ranges.hpp"
#include "ccfm/model/law.hpp"
#include "ccfm/model/laws/ghr_kernel.hpp"

namespace ccfm::laws {

/// beta* = alpha v^m / s^l, the equilibrium coefficient of a follower at speed v
/// and spacing s (1/s): the one place it is written.
inline double ghr_beta_star(double alpha, double m, double l, double v, double s) {
  return alpha * std::pow(v, m) / std::pow(s, l);
}

struct Ghr {
  static constexpr std::string_view kName = "ghr";
  struct Params {
    double alpha;  // m^(l-m) s^(m-1), the sensitivity (Vehicle::alpha; the same range)
  };
  static std::span<const LawParameter<Params>> parameters() {
    static constexpr std::array<LawParameter<Params>, 1> table{{
        {"alpha", "m^(l-m) s^(m-1)", ranges::kAlphaMin, ranges::kAlphaMax, false, false, std::nullopt, &Params::alpha},
    }};
    return table;
  }

  Power m, l;
  double kappa;
  Ghr(double m_exponent, double l_exponent, double kappa_gain) : m(m_exponent), l(l_exponent), kappa(kappa_gain) {}

  /// kappa alpha v^m / s^l: the loop gain g of a follower at speed v and spacing s (1/s).
  double gain(const Params& p, double v, double s) const { return kappa * beta_star(p.alpha, v, s); }
  double beta_star(double alpha, double v, double s) const {
    return ghr_beta_star(alpha, m.exponent(), l.exponent(), v, s);
  }

  /// Evaluated as ((kappa alpha) v^m) dv / s^l, the association of the kernels
  /// (ccfm_acceleration), so that both give the same bits.
  template <class T>
  T acceleration(const Params& p, const LawInputs<T>& x) const {
    return (kappa * p.alpha) * m(x.v) * x.dv / l(x.s);
  }
  EquilibriumSpacing equilibrium(const Params&, double) const { return EquilibriumSpacing::continuum(); }
};

static_assert(Law<Ghr>);

}  // namespace ccfm::laws
