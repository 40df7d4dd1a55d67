#pragma once
// What a simulation will cost before it starts: vehicle-steps (time), stored
// history (memory) and output rows (disk), so that a run the machine cannot
// finish is refused with the keys to change, instead of dying of bad_alloc or
// filling the disk hours later.
#include <cstdint>
#include <string>

#include "ccfm/sim/simulate.hpp"

namespace ccfm {

struct ResourceEstimate {
  double steps = 0;             // time steps (adaptive: at the initial step, a guide)
  double vehicle_steps = 0;     // steps x followers
  double seconds = 0;           // wall time on one core at the rates measured by bench/ (a guide, within ~3x)
  double history_bytes = 0;     // peak stored history
  double sample_rows = 0;       // (time, vehicle) rows of the sampled trajectory
  double trajectory_bytes = 0;  // trajectory.csv about 90 bytes a row; trajectory.nc at most 40 (uncompressed)
  double recorded_bytes = 0;    // the sampled trajectory kept in memory (Python): 24 bytes a row and the times
};

ResourceEstimate estimate_resources(const SimulationCase& s);

/// Sample times k * every in [0, duration], one more for the end of a run
/// that stops between them: what a TrajectoryRecorder reserves.
std::size_t recorded_rows(double duration, double every);

struct MachineLimits {
  double memory_bytes;    // what the run may hold in memory
  double disk_bytes;      // free space where the output goes (infinity if unknown or unused)
  double seconds = 3600;  // an hour of estimated wall time
};

/// A study's cost before it starts: many simulations (a sweep's points, robust's
/// samples, a bifurcation diagram's runs, an ensemble's members) or one large
/// analysis. The study's total, not one point's: time summed over its runs and
/// shared among the workers, memory at its peak (the runs held at once and the
/// results kept), disk for what it writes.
struct StudyEstimate {
  unsigned workers = 1;
  double runs = 0;            // simulations
  double vehicle_steps = 0;   // summed over the runs
  double cpu_seconds = 0;     // summed over the runs and the analysis, on one core
  double serial_seconds = 0;  // on one thread whatever the workers (reading, the report)
  double kept_bytes = 0;      // held until the study ends (results, recorded trajectories)
  double run_bytes = 0;       // the largest memory one run holds while it runs
  double disk_bytes = 0;      // written

  explicit StudyEstimate(unsigned workers_ = 1) : workers(workers_ ? workers_ : 1) {}
  /// Adds `count` runs like `e`; `recording` keeps each run's sampled trajectory
  /// until the study ends (an ensemble's).
  void add_simulations(const ResourceEstimate& e, double count, bool recording);
  /// Wall time (a guide, within ~3x) and peak memory.
  double seconds() const { return cpu_seconds / workers + serial_seconds; }
  double memory_bytes() const;
};

/// The analysis of a platoon and its report (analyze, hopf, and every study's
/// reading of the scenario): per follower about 40 us and 9 KB (measured at
/// 10^5 followers: `ccfm analyze --json` 3.4 s, 0.85 GB).
StudyEstimate estimate_platoon_report(std::size_t followers);

/// The workers a study runs on: `threads`, or every core for 0.
unsigned study_workers(unsigned threads);

/// Throws InputError when the study exceeds a limit: `what` names it ("the sweep's 400 points"),
/// the message gives the figures and the limit, `shrink` what to change, and `force` how to run
/// it anyway (e.g. "pass --force", "pass force=True").
void check_study(const std::string& what, const StudyEstimate& e, const MachineLimits& limits,
                 const std::string& shrink, const std::string& force);
/// The same against this machine's memory (half of MemAvailable), for studies
/// whose files are small: their disk is not checked.
void check_study(const std::string& what, const StudyEstimate& e, const std::string& shrink, const std::string& force);

/// Half of MemAvailable (from /proc/meminfo; 4 GiB if it cannot be read).
double available_memory_bytes();
/// Free bytes on the file system holding `dir`, or that would hold it if it is
/// not made yet (infinity if it cannot be told).
double free_disk_bytes(const std::string& dir);

/// Throws InputError naming the keys to change (simulation.duration,
/// simulation.step, simulation.sample_every, the number of followers) when the
/// estimate exceeds a limit. `recording` adds the in-memory trajectory to the
/// memory; `writing_trajectory` checks the disk for the scenario's trajectory format.
void check_resources(const SimulationCase& s, const ResourceEstimate& e, const MachineLimits& limits, bool recording,
                     bool writing_trajectory);

}  // namespace ccfm
