#pragma once
// What a run measured, per follower: settling into the epsilon band (paper
// Sec. 7), peaks, the residual oscillation over the final window, and headways.
#include <optional>
#include <vector>

#include "ccfm/sim/block_observer.hpp"
#include "ccfm/sim/simulate.hpp"

namespace ccfm {

struct VehicleMetrics {
  std::size_t index;                    // follower, 1-based
  std::optional<double> settling_time;  // s: last time |v_i| > epsilon; none if outside the band at the end
  double peak_relative_speed = 0.0;     // max |v_i|, m/s
  std::optional<double>
      window_amplitude;  // (max - min)/2 of v_i over the final window, m/s; none if the run stopped early
  double final_headway = 0.0, min_headway = 0.0, max_headway = 0.0;  // m
  double final_relative_speed = 0.0;                                 // m/s
};

struct RunMetrics {
  std::vector<VehicleMetrics> vehicles;
  std::optional<double> platoon_settling_time;  // T_e = max_i t_i^e (none if any vehicle never settles)
  double final_time = 0.0;
};

/// An Observer that accumulates RunMetrics at every accepted step (or, under
/// the block protocol, over each vehicle's rows of a block, merged on commit).
class MetricsObserver : public BlockObserver {
 public:
  /// epsilon in m/s; the window is [duration - window, duration].
  MetricsObserver(std::size_t followers, double epsilon, double duration, double window);
  void start(const StepData& s) override;
  void step(const StepData& s) override;
  void finish(const StopEvent& e) override;
  bool takes_two_open_blocks() const override { return true; }
  void begin_block(const BlockInfo& b) override;
  void vehicle_block(const VehicleBlock& v) override;
  void commit_block() override;
  void discard_block() override;
  const RunMetrics& result() const { return out_; }

 private:
  // One follower's running extremes; a block's rows go into a fresh one, merged on commit.
  struct Running {
    double peak = 0.0, min_gap, max_gap, final_gap = 0.0, final_v = 0.0;
    double last_outside = -1.0;  // s; < 0 while never outside the band
    double vmin, vmax;           // over the final window
    std::size_t rows = 0;
    Running();
    void add(double t, double v, double gap, double epsilon, double window_start);
    void merge(const Running& later);
  };
  void record(double t, const double* x, const double* u);
  double epsilon_, window_start_, duration_;
  // An open block (two at most, by the block number's parity): its times
  // (copied: the simulator moves on), its first row inside the final window,
  // and each follower's rows of it.
  struct Open {
    std::vector<double> t;
    std::size_t steps = 0, window_row = 0;
    std::vector<Running> vehicles;
  };
  std::vector<Running> run_;  // [i - 1]: follower i
  Open open_[2];
  std::size_t next_commit_ = 0;  // the oldest open block
  RunMetrics out_;
  bool window_complete_ = false;
};

}  // namespace ccfm
