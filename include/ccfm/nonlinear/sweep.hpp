#pragma once
// Bifurcation diagrams by simulation: the platoon at each kappa from a small
// stated perturbation of the critical vehicle, with the boundary analysis's
// predictions beside each point. Runs on a thread pool; the results are those
// of a serial run, in the same order.
#include <atomic>
#include <functional>
#include <optional>
#include <vector>

#include "ccfm/core/parallel.hpp"
#include "ccfm/nonlinear/boundary.hpp"
#include "ccfm/sim/resources.hpp"
#include "ccfm/sim/simulate.hpp"

namespace ccfm {

struct BifurcationOptions {
  double perturbation = -1e-3;  // m/s added to the critical vehicle's speed over the history
  bool paper = false;           // the paper's procedure: Euler, Ts = 0.01, amplitude over the final window
  unsigned threads = 0;         // 0: every core
  /// Set from another thread to stop the runs early (the points are then not to be used).
  const std::atomic<bool>* cancel = nullptr;
};

struct BifurcationPoint {
  double kappa = 0;
  double peak_relative_speed = 0;               // max |v_k| over the run, m/s
  std::optional<double> window_amplitude;       // half peak-to-peak of v_k over the final window, m/s
  double final_headway = 0, headway_shift = 0;  // m; shift from the equilibrium headway b_k
  bool settled = false;                         // the final window's amplitude is below 1% of the peak
  double duration = 0;                          // s: the run's length (chosen per point unless the scenario set it)
  StopCause stop = StopCause::Completed;
  std::optional<double> predicted_amplitude;  // limit cycle: K sqrt(|kappa - kappa_cr|), on its side
  std::optional<double> predicted_peak;       // elliptic: peak slope (kappa - kappa_cr), kappa > kappa_cr
  std::optional<double> predicted_shift;      // elliptic: shift slope (kappa - kappa_cr), kappa > kappa_cr
  /// Every critical vehicle's (vehicle, max |v_i|) when several share kappa_cr
  /// (identical followers); the first is the perturbed one, reported above.
  std::vector<std::pair<std::size_t, double>> critical_peaks;
};

/// Throws ValidationError for a perturbation that is zero (nothing would move),
/// not finite, or that would stop the critical vehicle (below -U) or exceed 1000 m/s.
void validate_bifurcation_options(const BifurcationOptions& opt, double U);

/// `from:to:count` -> count evenly spaced values (ValidationError naming --kappa otherwise).
std::vector<double> parse_range(const std::string& text, const std::string& field);

/// The steady speed the runs hold: the leader's final speed, or a ring's uniform flow's.
double flow_speed(const SimulationCase& s);

/// The case as each run uses it: constant leader at U, the platoon at rest
/// relative to it, the critical vehicle perturbed; kappa set per point (and,
/// with m = 0, the initial headway adjusted to stay on the level set of b).
/// On a ring: its uniform flow, car 1 perturbed (every car is alike to the
/// critical mode), and the points are car 1's, whose predecessor is car N.
SimulationCase bifurcation_case(const SimulationCase& s, std::size_t critical_vehicle, double perturbation, bool paper);

/// The run length at one kappa when the scenario does not set it: 25 e-folds of
/// the predicted growth or decay, 10 / (alpha' |kappa - kappa_cr|), at least 60 s
/// and twenty periods, at most 2e4 s. Past kappa_cr (elliptic) the oscillation grows
/// by ln(A_peak / A_0) e-folds and decays at about the same rate: 25 covers both.
double bifurcation_duration(const BoundaryAnalysis& ba, double kappa);

std::vector<BifurcationPoint> bifurcation_sweep(const SimulationCase& s, const std::vector<double>& kappas,
                                                const BifurcationOptions& opt,
                                                const std::function<void(std::size_t, std::size_t)>& progress = {});
/// The same with the boundary analysis of `s` already made (the caller reports it
/// too), its runs on `executor` when given (the CLI's MPI ranks; every point
/// only where executor->reports()), else on opt.threads threads.
std::vector<BifurcationPoint> bifurcation_sweep(const SimulationCase& s, const BoundaryAnalysis& ba,
                                                const std::vector<double>& kappas, const BifurcationOptions& opt,
                                                const std::function<void(std::size_t, std::size_t)>& progress = {},
                                                PointExecutor* executor = nullptr);

/// What bifurcation_sweep's runs will cost (time, memory) before they start.
StudyEstimate estimate_bifurcation(const SimulationCase& s, const BoundaryAnalysis& ba,
                                   const std::vector<double>& kappas, const BifurcationOptions& opt);

/// A point as text and back, exactly (how a point run by another process reaches the writer).
std::string bifurcation_point_text(const BifurcationPoint& p);
BifurcationPoint bifurcation_point_from_text(const std::string& text);

}  // namespace ccfm
