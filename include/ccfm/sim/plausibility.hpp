#pragma once
// A run that keeps going but leaves what traffic does: a follower's speed below
// zero (a car reversing: the law allows it for integer m, where u^m is defined)
// or an acceleration outside [-9, +5] m/s^2 (beyond a car's emergency braking,
// about 1 g on dry asphalt, or a sports car's full throttle). Neither stops the
// run; both are flagged with the first time and vehicle of each.
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "ccfm/sim/block_observer.hpp"
#include "ccfm/sim/simulate.hpp"

namespace ccfm {

inline constexpr double kPlausibleBraking = -9.0;      // m/s^2
inline constexpr double kPlausibleAcceleration = 5.0;  // m/s^2

enum class FlagKind { NegativeSpeed, HardBraking, HardAcceleration };
std::string to_string(FlagKind k);  // "negative_speed", "braking_beyond_9", "acceleration_beyond_5"

struct PlausibilityFlag {
  FlagKind kind;
  double time;          // s, the first time it happened
  std::size_t vehicle;  // follower, 1-based (the first one at that time)
  double value;         // the speed (m/s) or acceleration (m/s^2) there
  std::string message;  // "t = 12.3 s, vehicle 4: speed -0.52 m/s: the car reverses, which traffic does not"
};

class PlausibilityObserver : public BlockObserver {
 public:
  explicit PlausibilityObserver(std::size_t followers) : followers_(followers) {}
  void start(const StepData& s) override { step(s); }
  void step(const StepData& s) override;
  bool takes_two_open_blocks() const override { return true; }
  void begin_block(const BlockInfo& b) override;
  void vehicle_block(const VehicleBlock& v) override;
  void commit_block() override;
  void discard_block() override;
  /// At most one flag per kind, in the order of FlagKind.
  std::vector<PlausibilityFlag> result() const;

 private:
  struct First {
    std::size_t row = 0, vehicle = 0;  // row 0: none yet
    double time = 0, value = 0;
    // The earliest row is kept; vehicles come in order, so at a tie the first of them.
    void keep(std::size_t r, std::size_t v, double t, double x) {
      if (row == 0 || r < row) *this = {r, v, t, x};
    }
  };
  std::size_t followers_;
  std::optional<PlausibilityFlag> found_[3];
  struct Open {
    std::vector<double> t;
    std::size_t steps = 0;
    First first[3];
  };
  Open open_[2];
  std::size_t next_commit_ = 0;
};

}  // namespace ccfm
