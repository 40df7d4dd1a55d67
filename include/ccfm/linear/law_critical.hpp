#pragma once
// Where a follower's loop (law_linearisation.hpp) loses stability, for any
// law, as the gain kappa or the delay tau grows: the value at which a root of
//   D(lambda) = (1 + T lambda) lambda^2 - c f_vnow lambda - c e^{-lambda tau} ((f_v - f_dv) lambda - f_s)
// first reaches the imaginary axis (c scales the partials as kappa does).
// - The gain: at lambda = j w, c = P(jw) / Q(jw) with P = (1 + T jw)(jw)^2 and
//   Q = f_vnow jw + e^{-jw tau} ((f_v - f_dv) jw - f_s) must be real and
//   positive: the zeros of Im(P conj Q) with Re(P conj Q) > 0, found on a grid
//   in w (0.3% apart, and at most 0.05 / tau) and refined by bisection, up to
//   the w beyond which no crossing can have a smaller c.
// - The delay: e^{-jw tau} = N / M with N = P(jw) - f_vnow jw and
//   M = (f_v - f_dv) jw - f_s needs |N| = |M|, a polynomial in x = w^2,
//   T^2 x^3 + (1 + 2 T f_vnow) x^2 + (f_vnow^2 - (f_v - f_dv)^2) x - f_s^2 = 0,
//   solved exactly; each root gives tau = (-arg(N / M) mod 2 pi) / w.
// docs/laws.md derives both; for GHR they are the closed forms
// pi / (2 beta* tau) and pi / (2 kappa beta*) (tested).
#include <optional>

#include "ccfm/linear/law_linearisation.hpp"

namespace ccfm {

/// A loss of stability: the parameter's value there and the crossing root's frequency (rad/s).
struct Crossing {
  double value;
  double omega;
};

/// The scale c of the loop's partials at which it first loses stability
/// (kappa_cr = kappa c); nullopt when the loop is unstable for every c below
/// its first crossing, or no c up to 1e12 puts a root on the axis.
std::optional<Crossing> critical_gain_scale(const FollowerLoop& loop);

/// The delay tau_cr (s) at which the loop, stable without delay, first loses
/// stability; nullopt when it is unstable without delay or stable at every
/// delay (no w with |N| = |M|).
std::optional<Crossing> critical_loop_delay(const FollowerLoop& loop);

}  // namespace ccfm
