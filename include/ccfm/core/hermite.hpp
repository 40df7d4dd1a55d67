#pragma once
// Cubic Hermite interpolation on [t0, t0 + dt] from the values and slopes at
// both ends: the dense output of every stepper and of the history (4th-order
// accurate for a smooth solution). Written once here.
namespace ccfm {

/// y(t0 + theta dt) = w00 y0 + w10 y0' + w01 y1 + w11 y1' (the slope weights include dt).
struct HermiteWeights {
  double w00, w10, w01, w11;
  double operator()(double y0, double dy0, double y1, double dy1) const {
    return w00 * y0 + w10 * dy0 + w01 * y1 + w11 * dy1;
  }
};

inline HermiteWeights hermite_weights(double theta, double dt) {
  const double om = 1.0 - theta;
  return {(1 + 2 * theta) * om * om, theta * om * om * dt, theta * theta * (3 - 2 * theta),
          theta * theta * (theta - 1) * dt};
}

}  // namespace ccfm
