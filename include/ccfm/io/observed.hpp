#pragma once
// Observed trajectories (a test-track run, NGSIM, ccfm's own output) read from
// CSV files into the leader-follower pairs a calibration fits
// (studies/observed_pair.hpp).
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "ccfm/studies/observed_pair.hpp"

namespace ccfm {

enum class ObservedFormat { Auto, Ccfm, Ngsim, Pairs };
/// "ccfm", "ngsim", "pairs" (InputError naming --format otherwise); "auto" is Auto.
ObservedFormat parse_trajectory_format(std::string_view name);
std::string to_string(ObservedFormat f);

struct ObservedTrajectories {
  ObservedFormat format = ObservedFormat::Auto;  // the one read (detected or given)
  std::vector<ObservedPair> pairs;
  std::vector<SkippedPair> skipped;
};

/// Reads a CSV file in the given format, or the one its header names (Auto).
/// Formats (header names, case-sensitive; other columns are ignored):
/// - Ccfm: `time_s, vehicle, position_m, speed_mps` (ccfm's trajectory.csv):
///   vehicle i follows vehicle i - 1, vehicle 0 leads.
/// - Ngsim: `Vehicle_ID, Frame_ID, Global_Time` (ms), `Local_Y` (ft), `v_Vel`
///   (ft/s), `Preceding`: a pair is a run of consecutive frames in which a
///   vehicle's Preceding is the same vehicle, present in those frames.
/// - Pairs: `time_s, leader_position_m, leader_speed_mps, follower_position_m,
///   follower_speed_mps`: one follower (vehicle 1 behind vehicle 0).
/// A bad cell, a non-finite value or times that do not increase for one vehicle
/// are InputErrors naming file, line and column. A sampling gap (a step over
/// 1.5 times the median) splits a record: the longest stretch is kept, noted.
ObservedTrajectories read_observed(const std::filesystem::path& path, ObservedFormat format = ObservedFormat::Auto);
/// The same from text already in memory; `source` names it in messages.
ObservedTrajectories parse_observed(std::string_view text, const std::string& source,
                                    ObservedFormat format = ObservedFormat::Auto);

}  // namespace ccfm
