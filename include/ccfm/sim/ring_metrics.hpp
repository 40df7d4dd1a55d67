#pragma once
// What matters on a ring road (docs/ring.md), measured over the final window
// [duration - window, duration] from samples every `sample` s: each car's
// slowest and fastest speed and its stops, and for the ring whether a jam
// stands, how big it is and the speed at which it travels.
#include <cstddef>
#include <optional>
#include <vector>

#include "ccfm/sim/simulate.hpp"

namespace ccfm {

struct RingCarMetrics {
  std::size_t index = 0;
  double min_speed = 0.0, max_speed = 0.0;  // m/s over the window
  std::size_t stops = 0;                    // times its speed fell below kStopSpeed within the window
};

struct RingMetrics {
  static constexpr double kStopSpeed = 0.5;  // m/s: below it a car counts as stopped
  static constexpr double kJamSpread = 1.0;  // m/s: a spread of speeds over the window above it is a jam
  std::vector<RingCarMetrics> cars;
  double window_start = 0.0;       // s
  bool jam = false;                // max - min speed over cars and window > kJamSpread
  double speed_amplitude = 0.0;    // m/s, (max - min) / 2 over cars and window
  double spacing_amplitude = 0.0;  // m, the same of the spacings
  /// m/s in the road frame (negative: backwards): the slope of a least-squares
  /// line through the slowest car's position round the ring (unwrapped) over
  /// the window; only with a jam.
  std::optional<double> wave_speed;
  std::size_t samples = 0;  // taken in the window
};

class RingMetricsObserver : public Observer {
 public:
  RingMetricsObserver(std::size_t cars, double length, double duration, double window, double sample = 0.1);
  void step(const StepData& s) override;
  const RingMetrics& result();

 private:
  std::size_t n_;
  double L_, sample_, next_;
  RingMetrics out_;
  std::vector<bool> stopped_;
  double vmin_, vmax_, smin_, smax_;
  std::vector<double> t_, X_;  // the slowest car's time and unwrapped position
  bool done_ = false;
};

}  // namespace ccfm
