#pragma once
// The paper's design guideline (Sec. 7, contribution 7) turned around: for a
// given reaction delay, speed, headway and exponents, which sensitivities alpha
// keep a follower non-oscillatory, string stable, locally stable, and which
// converges fastest. Without lag all thresholds are on g tau = kappa alpha U^m
// tau / b^l; with an actuator lag T they are the lagged loop's gains
// (delay_loop.hpp), and the fastest alpha is where the real roots merge.
#include <optional>

namespace ccfm {

struct DesignQuery {
  double tau;      // s, > 0
  double speed;    // U, m/s, > 0
  double headway;  // b, m, > 0
  double m, l;
  double kappa = 1.0;
  double lag = 0.0;  // actuator lag T, s
};

struct SensitivityRanges {
  double non_oscillatory_max;  // alpha in (0, this]: g tau <= 1/e
  double string_stable_max;    // alpha in (0, this]: g tau <= 1/2
  double stable_max;           // alpha in (0, this): g tau < pi/2
  double fastest_alpha;        // g tau = 1/e: the largest rate, 1/tau (with lag: the merge gain)
  double fastest_rate;         // 1/s
};

/// Validates the query (ValidationError naming tau, speed, headway, m, l, kappa, actuator_lag).
SensitivityRanges design_sensitivity(const DesignQuery& q);

}  // namespace ccfm
