// Reading observed trajectories: the three formats, their detection, and
// every bad input located by file, line and column.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "ccfm/core/error.hpp"
#include "ccfm/io/observed.hpp"

namespace ccfm {
namespace {

std::string error_of(const std::string& text, ObservedFormat f = ObservedFormat::Auto) {
  try {
    parse_observed(text, "rec.csv", f);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Observed, CcfmTrajectoryGivesOnePairPerFollower) {
  std::string text = "time_s,vehicle,position_m,speed_mps,acceleration_mps2\n";
  for (int k = 0; k < 5; ++k)
    for (int v = 0; v < 3; ++v)
      text += std::to_string(0.1 * k) + "," + std::to_string(v) + "," + std::to_string(100.0 - 20 * v + k) + "," +
              std::to_string(10 + v) + ",0\n";
  const ObservedTrajectories r = parse_observed(text, "rec.csv");
  EXPECT_EQ(r.format, ObservedFormat::Ccfm);
  ASSERT_EQ(r.pairs.size(), 2u);
  const ObservedPair& p = r.pairs[1];
  EXPECT_EQ(p.follower, 2);
  EXPECT_EQ(p.leader, 1);
  ASSERT_EQ(p.time.size(), 5u);
  EXPECT_DOUBLE_EQ(p.leader_position[3], 80.0 + 3);
  EXPECT_DOUBLE_EQ(p.follower_position[3], 60.0 + 3);
  EXPECT_DOUBLE_EQ(p.follower_speed[0], 12.0);
  EXPECT_DOUBLE_EQ(p.leader_speed[0], 11.0);
}

TEST(Observed, NgsimPairsFollowPrecedingInFeetAndMilliseconds) {
  // Vehicle 2 follows 1 for frames 10-13, then 3 (a lane change) for 14-15;
  // vehicle 4's leader 9 is not in the file.
  std::string text = "Vehicle_ID,Frame_ID,Total_Frames,Global_Time,Local_X,Local_Y,v_Vel,v_Acc,Preceding\n";
  auto row = [&](int id, int frame, double y, double v, int pre) {
    text += std::to_string(id) + "," + std::to_string(frame) + ",9," + std::to_string(1113433135300 + 100 * frame) +
            ",1.0," + std::to_string(y) + "," + std::to_string(v) + ",0," + std::to_string(pre) + "\n";
  };
  for (int f = 10; f <= 15; ++f) row(1, f, 200 + 30 * (f - 10), 30, 0);
  for (int f = 10; f <= 15; ++f) row(3, f, 250 + 30 * (f - 10), 30, 0);
  for (int f = 10; f <= 15; ++f) row(2, f, 100 + 30 * (f - 10), 30, f <= 13 ? 1 : 3);
  for (int f = 10; f <= 12; ++f) row(4, f, 0, 30, 9);
  const ObservedTrajectories r = parse_observed(text, "ngsim.csv");
  EXPECT_EQ(r.format, ObservedFormat::Ngsim);
  ASSERT_EQ(r.pairs.size(), 2u);
  const ObservedPair& a = r.pairs[0];
  EXPECT_EQ(a.follower, 2);
  EXPECT_EQ(a.leader, 1);
  EXPECT_EQ(a.label, "vehicle 2 behind 1, frames 10-13");
  ASSERT_EQ(a.time.size(), 4u);
  EXPECT_NEAR(a.time[1] - a.time[0], 0.1, 1e-12);
  EXPECT_NEAR(a.leader_position[0] - a.follower_position[0], 100 * 0.3048, 1e-9);
  EXPECT_NEAR(a.follower_speed[0], 30 * 0.3048, 1e-12);
  EXPECT_EQ(r.pairs[1].leader, 3);
  EXPECT_EQ(r.pairs[1].time.size(), 2u);
}

TEST(Observed, PairsFormatAndAGapKeepTheLongestStretch) {
  std::string text = "time_s,leader_position_m,leader_speed_mps,follower_position_m,follower_speed_mps\n";
  for (int k = 0; k < 20; ++k) {
    if (k == 5) continue;  // a missing sample
    text += std::to_string(0.1 * k) + "," + std::to_string(30 + k) + ",10," + std::to_string(k) + ",10\n";
  }
  const ObservedTrajectories r = parse_observed(text, "p.csv");
  EXPECT_EQ(r.format, ObservedFormat::Pairs);
  ASSERT_EQ(r.pairs.size(), 1u);
  EXPECT_EQ(r.pairs[0].time.size(), 14u);  // samples 6..19
  EXPECT_NEAR(r.pairs[0].time.front(), 0.6, 1e-12);
  ASSERT_EQ(r.pairs[0].notes.size(), 1u);
  EXPECT_NE(r.pairs[0].notes[0].find("gap"), std::string::npos);
}

TEST(Observed, BadInputIsLocated) {
  const std::string head = "time_s,vehicle,position_m,speed_mps\n";
  EXPECT_NE(error_of(head + "0,0,1,1\n0,1,abc,1\n").find("rec.csv:3:5: position_m = 'abc': not a number"),
            std::string::npos)
      << error_of(head + "0,0,1,1\n0,1,abc,1\n");
  EXPECT_NE(error_of(head + "0,0,nan,1\n").find("rec.csv:2:5: position_m = 'nan': not a finite number"),
            std::string::npos);
  EXPECT_NE(error_of(head + "0,0,1,1\n0.2,0,2,1\n0.1,0,3,1\n").find("rec.csv:4:1: time_s = 0.1 is not after"),
            std::string::npos)
      << error_of(head + "0,0,1,1\n0.2,0,2,1\n0.1,0,3,1\n");
  EXPECT_NE(error_of(head + "0,1.5,1,1\n").find("rec.csv:2:3: vehicle = 1.5: must be an integer"), std::string::npos);
  EXPECT_NE(error_of(head + "0,0,1\n").find("rec.csv:2: 3 cells, the header has 4"), std::string::npos);
  EXPECT_NE(error_of("a,b,c\n1,2,3\n").find("cannot tell the format"), std::string::npos);
  EXPECT_NE(error_of(head + "0,0,1,1\n", ObservedFormat::Pairs).find("rec.csv:1: the header has no column"),
            std::string::npos);
  EXPECT_NE(error_of(head).find("no data rows"), std::string::npos);
  EXPECT_NE(error_of("").find("empty"), std::string::npos);
  EXPECT_THROW(parse_trajectory_format("csv"), InputError);
  ObservedPair p;
  p.label = "vehicle 1";
  p.time = {0, 0.1, 0.1};
  p.leader_position = p.leader_speed = p.follower_position = p.follower_speed = {1, 1, 1};
  EXPECT_THROW(validate_pair(p), InputError);
  p.time = {0, 0.1, 0.2};
  p.follower_speed = {1, 1};
  EXPECT_THROW(validate_pair(p), InputError);
}

}  // namespace
}  // namespace ccfm
