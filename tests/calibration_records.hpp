#pragma once
// Records for the calibration tests: a platoon simulated with known parameters
// behind an exciting leader, sampled as a sensor would (unit and numeric tests).
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "ccfm/io/observed.hpp"
#include "ccfm/sim/output.hpp"
#include "sim_helpers.hpp"

namespace ccfm {
namespace {

// A platoon behind a leader whose speed oscillates (the excitation a fit needs),
// simulated accurately (rk4, 0.005 s) and sampled at 10 Hz.
struct Record {
  std::vector<ObservedPair> pairs;
};

inline std::string platoon_toml(const std::vector<std::array<double, 3>>& drivers, double m, double l, double duration,
                                const std::string& leader) {
  std::string s = "m = " + std::to_string(m) + "\nl = " + std::to_string(l) + "\n[leader]\n" + leader + "\n";
  for (const auto& d : drivers) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "[[vehicle]]\nalpha = %.17g\ntau = %.17g\nheadway = 30.0\nactuator_lag = %.17g\n",
                  d[0], d[1], d[2]);
    s += buf;
  }
  s += "[simulation]\nstep = 0.005\nduration = " + std::to_string(duration) + "\n";
  return s;
}

inline Record simulate_record(const std::string& toml, double sample = 0.1) {
  const Scenario s = test::make_scenario(toml);
  TrajectoryRecorder rec(sample);
  const SimulationResult r = simulate(s, rec);
  EXPECT_EQ(r.stop.cause, StopCause::Completed) << r.stop.message;
  return {observed_pairs(rec)};
}

// White noise on every sampled position and speed; a vehicle's noise is drawn
// once and shared by the two pairs it is in (leader of one, follower of the
// next), as a sensor's would be.
inline void add_noise(std::vector<ObservedPair>& pairs, double sd_x, double sd_u, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> nx(0.0, sd_x), nu(0.0, sd_u);
  // Leader and follower samples are one vehicle's in the next pair: each
  // vehicle's noise is drawn once, as a sensor's would be.
  std::vector<double> lx, lu;
  for (auto& p : pairs) {
    if (lx.empty())
      for (std::size_t k = 0; k < p.time.size(); ++k) lx.push_back(nx(rng)), lu.push_back(nu(rng));
    std::vector<double> fx, fu;
    for (std::size_t k = 0; k < p.time.size(); ++k) fx.push_back(nx(rng)), fu.push_back(nu(rng));
    for (std::size_t k = 0; k < p.time.size(); ++k) {
      p.leader_position[k] += lx[k];
      p.leader_speed[k] += lu[k];
      p.follower_position[k] += fx[k];
      p.follower_speed[k] += fu[k];
    }
    lx = fx, lu = fu;
  }
}

constexpr const char* kDipLeader = "profile = \"dip\"\nspeed = 15.0\ndepth = 4.0\ntime = 10.0\nduration = 6.0";
constexpr const char* kSineLeader = "profile = \"sine\"\nspeed = 15.0\namplitude = 2.0\nperiod = 17.0";

}  // namespace
}  // namespace ccfm
