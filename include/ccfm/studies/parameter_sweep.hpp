#pragma once
// Parameter studies: the product grid of any scenario keys (any path --set
// accepts), and per point the linear analysis and optionally a simulation.
// A point whose values the model refuses is an `invalid` row with the message,
// not an abort. Points run on a PointExecutor (threads, or MPI ranks from the
// CLI); the results are those of a serial run, in grid order.
#include <atomic>
#include <optional>
#include <string>
#include <vector>

#include "ccfm/core/parallel.hpp"
#include "ccfm/sim/resources.hpp"
#include "ccfm/studies/study_case.hpp"

namespace ccfm {

/// One axis: a key and the values it takes, as the texts --set would be given.
struct SweepAxis {
  std::string key;
  std::vector<std::string> values;
  bool log = false;  // geometric spacing (FROM:TO:COUNT only)
};

/// "KEY=FROM:TO:COUNT" (COUNT evenly spaced numbers, or geometric with `log`,
/// which needs 0 < FROM) or "KEY=V1,V2,..." (taken as given). InputError naming
/// --vary otherwise.
SweepAxis parse_sweep_axis(const std::string& spec, bool log = false);

/// Points in the grid (the product of the axes' sizes); InputError beyond 1e7.
std::size_t sweep_size(const std::vector<SweepAxis>& axes);
/// Point j's value on each axis: row-major, the last axis varying fastest.
std::vector<std::string> sweep_point_values(const std::vector<SweepAxis>& axes, std::size_t j);

struct SweepOptions {
  bool simulate = false;  // also simulate each point's [simulation] and summarise it
  /// Set from another thread to stop: the points not yet run are left "interrupted".
  const std::atomic<bool>* cancel = nullptr;
};

struct SweepResult {
  /// "ok" (analysis only), the simulation's stop cause ("completed", "collision",
  /// ...) with --simulate, or "invalid" (the model refused the point's values).
  std::string status;
  std::string message;  // the error (invalid) or the simulation's stop message
  // The linear analysis at the worst equilibrium the run moves the platoon
  // through (operating_range.hpp; the nominal one, U and b, when the run does not
  // leave it), absent when invalid.
  std::optional<std::string> regime;   // the worst follower's, in words
  std::optional<double> beta_tau_max;  // max kappa beta* tau over followers
  std::optional<bool> locally_stable, non_oscillatory, string_stable;
  std::optional<double> convergence_rate;            // the platoon's, 1/s
  std::optional<std::size_t> critical_vehicle;       // the first to lose stability
  std::optional<double> peak_gain;                   // max over followers of sup |H|, none if one is unstable
  std::optional<double> worst_speed, worst_spacing;  // m/s, m (the critical vehicle's spacing there)
  std::optional<bool> needs_simulation;              // the verdicts cannot decide what the run does
  // With simulate: the summary of one vehicle, the one the run stopped at (a
  // collision's) or else the linearly critical one, and the platoon's minimum.
  std::optional<std::size_t> summary_vehicle;
  std::optional<double> settling_time;               // s; none if it never settled
  std::optional<double> peak_relative_speed;         // m/s
  std::optional<double> min_headway, final_headway;  // m
  std::optional<double> platoon_min_headway;         // m, over every follower
};

/// A result as text and back, exactly (shortest round-trip numbers): how a
/// point computed in another process reaches the one that writes the files.
std::string sweep_result_text(const SweepResult& r);
SweepResult sweep_result_from_text(const std::string& text);

/// InputError when an axis's key has no place in the scenario at any point of
/// the grid (unknown, with the nearest known key; a vehicle index beyond the
/// platoon): such a study would only give invalid rows.
void check_sweep_keys(const StudyCase& base, const std::vector<SweepAxis>& axes);

/// What the study will cost (time, memory) on `workers` threads, before it runs:
/// with `simulate`, every point's run by its [simulation] and delays.
StudyEstimate estimate_sweep(const StudyCase& base, const std::vector<SweepAxis>& axes, const SweepOptions& opt,
                             unsigned workers);

/// One point: the base with the point's assignments, analysed (and simulated).
SweepResult sweep_point(const StudyCase& base, const std::vector<SweepAxis>& axes, std::size_t j,
                        const SweepOptions& opt);

/// Every point, on `executor` (every result only where executor.reports()).
std::vector<SweepResult> run_sweep(const StudyCase& base, const std::vector<SweepAxis>& axes, const SweepOptions& opt,
                                   PointExecutor& executor, const Progress& progress = {});

}  // namespace ccfm
