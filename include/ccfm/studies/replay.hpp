#pragma once
// One follower replayed behind its observed leader: the leader's observed
// trajectory is the input, the follower's own observed past its initial
// history, and the model (with the driver's numbers) says what the follower
// does from then on. What a calibration compares with the observation.
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "ccfm/model/laws/registry.hpp"
#include "ccfm/studies/observed_pair.hpp"

namespace ccfm {

/// A driver's numbers: alpha (model units), tau (s), actuator lag T (s, 0: none).
struct DriverParameters {
  double alpha, tau, actuator_lag = 0.0;
};

struct ReplaySettings {
  double m = 2.0, l = 1.0;
  double start = 0.0;  // s: the replay starts here; before it the follower is as observed
  double step = 0.02;  // s: the RK4 step (must not exceed tau)
  double dx0 = 0.0;    // m: added to the observed position at `start`
  double du0 = 0.0;    // m/s: added to the observed speed at `start`
};

/// The follower's simulated position and speed at the pair's sample times from
/// the first one >= start (index `first`). The observed leader is a cubic
/// Hermite interpolant in position (through positions and speeds) and in speed
/// (through speeds and finite-difference accelerations); so is the follower's
/// observed past. The replay is classical RK4 on a fixed grid from `start`,
/// the delayed values from the Hermite interpolant of its own rows (4th order).
/// A breakdown (spacing <= 0, a negative speed under a non-integer m, a
/// non-finite value) ends it: `ok` false, `failure` says when and why, and the
/// samples up to then are kept.
struct Replay {
  std::size_t first = 0;
  std::vector<double> position, speed;  // m, m/s, one per sample from `first`
  bool ok = true;
  std::string failure;
};

/// Throws InputError if tau < step, start is outside the record, or start - tau
/// is before its first sample.
Replay replay_follower(const ObservedPair& pair, const DriverParameters& driver, const ReplaySettings& settings);

/// The same replay under another law of the registry (its followers' own
/// parameters unused): `values` are the follower's parameters in the order of
/// the law's table (`parameters()`), every input delayed by `tau` but v_now,
/// which each RK4 stage takes from its own stage speed. No actuator lag (m and
/// l of `settings` unused). A breakdown ends it as above: a spacing <= 0 or a
/// non-finite acceleration. Throws InputError as above, and for a `values` of
/// the wrong length.
Replay replay_follower(const ObservedPair& pair, const OtherLaw& law, std::span<const double> values, double tau,
                       const ReplaySettings& settings);

}  // namespace ccfm
