#pragma once
// What a simulation will cost before it starts: vehicle-steps (time), stored
// history (memory) and output rows (disk), so that a run the machine cannot
// finish is refused with the keys to change, instead of dying of bad_alloc or
// filling the disk hours later.
#include <cstdint>
#include <string>

#include "ccfm/simulate.hpp"

namespace ccfm {

struct ResourceEstimate {
  double steps = 0;             // time steps (adaptive: at the initial step, a guide)
  double vehicle_steps = 0;     // steps x followers
  double seconds = 0;           // wall time on one core at the rates measured by bench/ (a guide, within ~3x)
  double history_bytes = 0;     // peak stored history
  double sample_rows = 0;       // (time, vehicle) rows of the sampled trajectory
  double trajectory_bytes = 0;  // trajectory.csv about 90 bytes a row; trajectory.nc at most 40 (uncompressed)
  double recorded_bytes = 0;    // the sampled trajectory kept in memory (Python): 32 bytes a row
};

ResourceEstimate estimate_resources(const SimulationCase& s);

struct MachineLimits {
  double memory_bytes;    // what the run may hold in memory
  double disk_bytes;      // free space where the output goes (infinity if unknown or unused)
  double seconds = 3600;  // an hour of estimated wall time
};

/// Half of MemAvailable (from /proc/meminfo; 4 GiB if it cannot be read).
double available_memory_bytes();
/// Free bytes on the file system holding `dir` (infinity if it cannot be told).
double free_disk_bytes(const std::string& dir);

/// Throws InputError naming the keys to change (simulation.duration,
/// simulation.step, simulation.sample_every, the number of followers) when the
/// estimate exceeds a limit. `recording` adds the in-memory trajectory to the
/// memory; `writing_trajectory` checks the disk for the scenario's trajectory format.
void check_resources(const SimulationCase& s, const ResourceEstimate& e, const MachineLimits& limits, bool recording,
                     bool writing_trajectory);

}  // namespace ccfm
