#pragma once
// The physical ranges ccfm accepts, named once. They are wide enough for any
// platoon on a road or a test track, and narrow enough that every derived
// number (beta* = alpha U^m / b^l, kappa_cr, the rightmost root, a simulated
// state) stays a finite double for every accepted input: with the bounds below
// beta* lies in [1e-68, 1e42] 1/s and kappa beta* tau in [1e-80, 1e51].
// docs/ranges.md lists them for users.
#include <limits>

namespace ccfm {
/// The open end of an unbounded range (the library's one name for it: a
/// unity build sees every file's definitions at once).
inline constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace ccfm

namespace ccfm::ranges {

inline constexpr double kAlphaMin = 1e-6, kAlphaMax = 1e6;           // model units
inline constexpr double kTauMinPositive = 1e-6, kTauMax = 1e3;       // s (tau = 0 is allowed)
inline constexpr double kLagMinPositive = 1e-6, kLagMax = 1e2;       // s (actuator_lag = 0 is allowed)
inline constexpr double kHeadwayMin = 1e-3, kHeadwayMax = 1e5;       // m
inline constexpr double kMMin = -2.0, kMMax = 2.0;                   // speed exponent
inline constexpr double kLMin = 0.0, kLMax = 10.0;                   // headway exponent
inline constexpr double kKappaMin = 1e-6, kKappaMax = 1e6;           // kappa: beta* tau down to 1e-74 stays >= 1e-80
inline constexpr double kSpeedMin = 1e-6, kSpeedMax = 1e3;           // the leader's final speed U, m/s
inline constexpr double kAccelerationMax = 1e3;                      // m/s^2: a perturbed initial acceleration
inline constexpr double kTimeMax = 1e9;                              // s: durations, event times, periods
inline constexpr double kPeriodMin = 1e-3;                           // s: leader periods and dip durations
inline constexpr double kRateMax = 1e6;                              // 1/s: the exponential approach rate
inline constexpr double kToleranceMin = 1e-14, kToleranceMax = 1.0;  // adaptive local error per unit time

}  // namespace ccfm::ranges
