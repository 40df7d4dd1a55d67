#pragma once
// What a car-following law is to ccfm. A follower commands an acceleration from
// what it sees at t - tau: the spacing s = x_{i-1} - x_i (m, the car's length
// included), its own speed v (m/s) and the relative speed dv = v_{i-1} - v
// (m/s); `v_now` is its speed at t, for laws with an undelayed damping term.
// Written once, generic in the number type: the simulator evaluates it on
// doubles, the linearisation and the normal form on dual numbers, so that every
// derivative an analysis needs is exact.
#include <concepts>
#include <limits>
#include <optional>
#include <span>
#include <string_view>

#include "ccfm/core/dual.hpp"

namespace ccfm {

/// A law's inputs, with the meaning above.
template <class T>
struct LawInputs {
  T s, v, dv, v_now;
};

/// One per-vehicle parameter of a law, as readers, writers, `--set`, uncertain
/// parameters, calibration bounds and reports see it.
template <class Params>
struct LawParameter {
  std::string_view key;                 // the TOML key in [[vehicle]]
  std::string_view unit;                // SI, as printed in messages and docs
  double lo, hi;                        // the allowed range
  bool lo_open, hi_open;                // whether lo and hi themselves are excluded
  std::optional<double> default_value;  // none: the key is required
  double Params::*member;
  /// Where a calibration starts when the key has no default, or a better start
  /// than its default (NaN: the default). A value from the law's literature.
  double typical = std::numeric_limits<double>::quiet_NaN();
  bool admits(double x) const { return x == x && (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi); }
};

/// The spacing a follower holds in steady flow at speed v. Laws with a spacing
/// policy have one spacing per speed (or none: v above the law's top speed);
/// GHR's equilibria are a continuum, every spacing being one.
struct EquilibriumSpacing {
  enum class Kind { Spacing, Continuum, None };
  Kind kind = Kind::None;
  double spacing = 0.0;  // m, for Kind::Spacing
  static EquilibriumSpacing at(double s) { return {Kind::Spacing, s}; }
  static EquilibriumSpacing continuum() { return {Kind::Continuum, 0.0}; }
  static EquilibriumSpacing none() { return {Kind::None, 0.0}; }
};

/// A law: a name, its per-vehicle parameter struct `Params` with a table of
/// them (the built-in laws' is static; a `custom` law's is its own), the
/// acceleration on doubles and on Dual3, and its equilibria.
template <class L>
concept Law = requires(const L& law, const typename L::Params& p, const LawInputs<double>& xd,
                       const LawInputs<Dual3>& xD, double v) {
  { L::kName } -> std::convertible_to<std::string_view>;
  // The law object's, not the type's: a user-written law declares its own.
  { law.parameters() } -> std::convertible_to<std::span<const LawParameter<typename L::Params>>>;
  { law.acceleration(p, xd) } -> std::same_as<double>;
  { law.acceleration(p, xD) } -> std::same_as<Dual3>;
  { law.equilibrium(p, v) } -> std::same_as<EquilibriumSpacing>;
};

/// A law's acceleration on doubles for one follower, as the simulator's loops
/// call it. A law may define `Kernel`, built once per follower as
/// `Kernel(law, params)`, to compute there what depends on the parameters
/// alone (Bando's tanh(s_c / w), IDM's 2 sqrt(a_max b_comf)) and to use
/// functions a loop can vectorise; it must agree with `acceleration` to a few
/// ulp (tests/model/law_kernel_test.cpp checks every built-in law). Without
/// one, the kernel holds the law and the parameters and calls `acceleration`.
template <Law L>
struct GenericKernel {
  const L* law;
  typename L::Params params;
  GenericKernel(const L& l, const typename L::Params& p) : law(&l), params(p) {}
  double operator()(const LawInputs<double>& x) const { return law->acceleration(params, x); }
};
template <Law L>
struct KernelOf {
  using type = GenericKernel<L>;
};
template <Law L>
requires requires { typename L::Kernel; }
struct KernelOf<L> {
  using type = typename L::Kernel;
};
template <Law L>
using LawKernel = typename KernelOf<L>::type;

}  // namespace ccfm
