#pragma once
// Many independent platoons simulated in one call: the members of a Monte
// Carlo study, a sweep or a calibration. Each member is its own SimulationCase
// (its parameters, its length, its leader and settings may all differ); each
// runs exactly as simulate() would run it alone (the wavefront engine where it
// applies), with the members spread over threads. A member whose settings are
// invalid gets its error text and is skipped: one bad sample does not stop a
// study.
#include <atomic>
#include <string>
#include <vector>

#include "ccfm/sim/metrics.hpp"
#include "ccfm/sim/resources.hpp"
#include "ccfm/sim/simulate.hpp"

namespace ccfm {

struct EnsembleOptions {
  unsigned threads = 0;       // 0: every core
  double sample_every = 0.0;  // s; > 0: also record each member's trajectory at this interval
  const std::atomic<bool>* cancel = nullptr;
};

struct EnsembleRun {
  std::string error;  // non-empty: the member was not run (the validation message)
  SimulationResult result;
  RunMetrics metrics;  // with the member's own epsilon and window
  // With sample_every > 0: row-major, time.size() x (followers + 1), as TrajectoryRecorder.
  std::vector<double> time, position, speed, acceleration;
};

/// What simulate_ensemble will cost (time, memory: with sample_every, every
/// member's trajectory is kept) before it runs; invalid members cost nothing.
StudyEstimate estimate_ensemble(const std::vector<SimulationCase>& members, const EnsembleOptions& options = {});

/// Runs every member; the result at index j is member j's, whatever the threads.
std::vector<EnsembleRun> simulate_ensemble(const std::vector<SimulationCase>& members,
                                           const EnsembleOptions& options = {});

}  // namespace ccfm
