#pragma once
// Robustness to uncertain drivers (the paper's open question of parameter
// variation): for a scenario whose numbers are intervals or distributions
// (uncertainty.hpp), what is guaranteed over their ranges, how likely each
// criterion is to fail, and which parameter's uncertainty drives that.
#include <atomic>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "ccfm/core/parallel.hpp"
#include "ccfm/sim/resources.hpp"
#include "ccfm/studies/study_case.hpp"

namespace ccfm {

/// A probability estimated from `failures` of `samples`, with its 95% Wilson score interval.
struct Probability {
  double estimate = 0, ci_low = 0, ci_high = 0;
  std::size_t failures = 0, samples = 0;
};
Probability wilson_interval(std::size_t failures, std::size_t samples);

/// The three linear criteria, in this order everywhere below.
enum class Criterion { LocallyStable, NonOscillatory, StringStable };
inline constexpr Criterion kCriteria[] = {Criterion::LocallyStable, Criterion::NonOscillatory, Criterion::StringStable};

struct WorstCase {
  bool locally_stable = true, non_oscillatory = true, string_stable = true;  // for every value in the ranges
  double beta_tau_max = 0;           // the largest kappa beta* tau over the ranges and followers
  std::size_t critical_vehicle = 0;  // the follower with the smallest stability margin
  /// The critical vehicle's worst-case values: alpha, tau, headway, actuator_lag, speed, m, l.
  std::map<std::string, double> parameters;
  /// Per criterion, the platoon's smallest factor on alpha left at the worst case
  /// (threshold gain / worst gain: > 1 holds, < 1 fails; infinite without a threshold).
  double margin[3] = {0, 0, 0};
  bool exact = true;  // false where the worst case is a grid search: over (tau, T) with a lag, over alpha at m = 0
                      // settled spacings, and always on the sampled route
  /// The sampled route (any law but GHR, and rings): the largest real part of
  /// a rightmost root found (1/s; > 0: unstable there), and whether the 2^P
  /// corners of the ranges were searched besides the draws (P <= 8). Its
  /// `parameters` are then the uncertain keys' values there, and beta_tau_max
  /// and `margin` (GHR's closed forms) are NaN.
  std::optional<double> rightmost_re;
  bool corners_searched = false;
};

/// A first-order Sobol index. The estimator's own value can leave [0, 1] (its
/// noise, large where the criterion rarely or nearly always fails); `index` is
/// it clipped to [0, 1], where indices lie, and `informative` says whether the
/// estimate tells anything: its standard error at most 0.1, and the estimator's
/// value within two standard errors of [0, 1].
struct SobolIndex {
  double index = 0, standard_error = 0;  // not "stderr": a macro in some C libraries (emscripten's)
  double estimate = 0;                   // the estimator's value, unclipped
  bool informative = false;
};

struct Quantiles {
  double p05 = 0, p50 = 0, p95 = 0;
};

struct RobustOptions {
  std::size_t samples = 10000;
  std::uint64_t seed = 1;
  bool simulate = false;
  unsigned threads = 0;
  /// Judge a GHR platoon on an open road by the sampled route too (its
  /// closed-form route's check); other laws and rings always take it.
  bool sampled = false;
  /// Where the simulated samples run (the CLI's MPI ranks); null: on `threads`
  /// threads here. The analysis is cheap and runs wholly in every process.
  PointExecutor* executor = nullptr;
  /// Set from another thread to stop: the samples' work ends early and the result is not to be used.
  const std::atomic<bool>* cancel = nullptr;
};

struct RobustResult {
  std::size_t samples = 0;
  std::uint64_t seed = 0;
  std::vector<std::string> parameters;  // the uncertain keys, in draw order
  /// Which route judged the draws: "closed_form" (GHR's regime thresholds) or
  /// "sampled" (the spectrum engine at each draw, as `analyze`).
  std::string route = "closed_form";
  /// String stability is a platoon's (a disturbance down an open road): on a
  /// ring it is not judged, and its probability and indices are not reported.
  bool string_judged = true;
  /// "Saltelli 2010" (the closed-form route's A/B matrices) or "given data
  /// (binned)" (the sampled route's, from the draws alone: a judgement there costs a spectrum).
  std::string sensitivity_estimator = "Saltelli 2010";
  WorstCase worst;
  Probability failure[3];  // the platoon fails the criterion (any follower)
  std::vector<std::array<Probability, 3>> per_vehicle;
  std::optional<Probability> collision;  // with simulate
  /// First-order Sobol indices of each criterion's failure indicator: [criterion][parameter].
  std::vector<std::vector<SobolIndex>> sensitivity;
  /// With simulate: settling_time, peak_relative_speed, ... over the runs that
  /// completed only (a run the model broke down in is not traffic; the figure
  /// draws the same runs), `quantile_runs` of them.
  std::map<std::string, Quantiles> quantiles;
  std::size_t quantile_runs = 0;
  /// With simulate: the first-order index of P(collision) per parameter, from
  /// the simulated samples alone (a given-data estimator: the Sobol estimator's
  /// A_B matrices would cost a simulation per parameter and sample).
  std::vector<SobolIndex> collision_sensitivity;
  // Per sample (the Monte Carlo draws, for samples.csv): drawn values, the platoon's three failures,
  // and with simulate the run's status and metrics (NaN where a metric does not apply).
  std::vector<std::vector<double>> drawn;
  std::vector<std::array<bool, 3>> fails;
  std::vector<std::string> status;
  std::vector<std::array<double, 4>> metrics;  // settling_time, peak_relative_speed, min_headway, amplification
};

/// What analyze_robust will cost (time, memory) before it runs: the samples'
/// verdicts and, with `simulate`, a run per sample at the nominal parameters
/// (the draws change a run's cost only through the delays' history).
StudyEstimate estimate_robust(const StudyCase& s, const RobustOptions& opt);

/// InputError if the scenario has no uncertain number (nothing to do).
/// A GHR platoon on an open road takes the closed-form route (the paper's
/// regime thresholds: exact worst case, Saltelli indices); any other law, and
/// any ring, the sampled route (robust_sampled.cpp), whose worst case is a
/// search (exact = false) and whose draws cost a spectrum each.
RobustResult analyze_robust(const StudyCase& s, const RobustOptions& opt, const Progress& progress = {});

std::string to_string(Criterion c);  // "locally_stable", ...

}  // namespace ccfm
