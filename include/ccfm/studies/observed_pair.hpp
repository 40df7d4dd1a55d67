#pragma once
// The leader-follower pair a calibration fits: one follower's position and
// speed and its leader's, on the same times. Read from files at the edge
// (io/observed.hpp); made from a simulation here.
#include <cstdint>
#include <string>
#include <vector>

namespace ccfm {

/// One follower behind one leader over one gap-free stretch of samples.
struct ObservedPair {
  std::string label;          // "vehicle 3" (ccfm, pairs) or "vehicle 1234 behind 1230" (NGSIM)
  std::int64_t follower = 1;  // its vehicle number (ccfm, pairs) or NGSIM Vehicle_ID
  std::int64_t leader = 0;    // the leader's vehicle number or Vehicle_ID
  std::vector<double> time;   // s, strictly increasing
  std::vector<double> leader_position, leader_speed, follower_position, follower_speed;  // m, m/s
  std::vector<std::string> notes;  // what the reader did to the record (a gap cut off, ...)
};

/// A record that was not made into a pair, and why.
struct SkippedPair {
  std::string label, reason;
};

class TrajectoryRecorder;
/// A simulated platoon's sampled trajectory as the pairs a record of it would
/// give (vehicle i behind i - 1): synthetic data for a calibration.
std::vector<ObservedPair> observed_pairs(const TrajectoryRecorder& recording);

/// Checks a pair built in code (equal lengths, finite values, increasing
/// times): InputError naming the pair and the field otherwise.
void validate_pair(const ObservedPair& pair);

}  // namespace ccfm
