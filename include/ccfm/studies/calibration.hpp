#pragma once
// The model's parameters from observed trajectories: each follower replayed
// behind its observed leader (replay.hpp), and the driver's numbers chosen to
// minimise the spacing error, within bounds (Ceres Solver's bounded
// Levenberg-Marquardt, after a profile search over tau): GHR's alpha and tau
// (and a lag, a shared m and l), or with `laws` any built-in law's keys and
// tau, the laws then compared by AIC and BIC.
#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "ccfm/core/parallel.hpp"
#include "ccfm/sim/resources.hpp"
#include "ccfm/studies/observed_pair.hpp"

namespace ccfm {

struct CalibrationOptions {
  double m = 2.0, l = 1.0;  // fixed, or the starting values of a shared fit
  bool fit_lag = false, fit_m = false, fit_l = false;
  double tau_min = 0.1, tau_max = 3.0;  // s: the bounds of tau (and of its profile search)
  double lag_max = 5.0;                 // s: the upper bound of the actuator lag
  unsigned threads = 0;                 // 0: every core
  /// The laws to fit and compare (`--law`): "ghr" and the registry's other
  /// laws but "custom". Empty: GHR alone, no comparison (what calibrate did
  /// before there were laws).
  std::vector<std::string> laws;
  /// Set from another thread to stop: every solve aborts at its next iteration
  /// and calibrate returns at once (its result then is not to be used).
  const std::atomic<bool>* cancel = nullptr;
  /// Sets fit_lag, fit_m, fit_l from the names to fit (`--fit`): alpha and tau
  /// must be among them, the others are actuator_lag, m, l; InputError otherwise.
  void set_fit(const std::vector<std::string>& names);
  /// Sets `laws` (`--law`): InputError for an unknown law, "custom" (its
  /// expression is a scenario's), a law named twice, or another law than GHR
  /// with fit_lag, fit_m or fit_l set (those are GHR's; call set_fit first).
  void set_laws(const std::vector<std::string>& names);
  /// Throws ValidationError naming the field unless 0 < tau_min < tau_max <= 30,
  /// 0 < lag_max <= 100 and m, l are valid model exponents.
  void validate() const;
};

/// A fitted number with its 95% interval.
struct Estimate {
  double value = 0, ci_low = 0, ci_high = 0;
};

/// One law's fit to one follower (`calibrate --law`).
struct LawCalibration {
  std::string law;
  std::vector<std::string> keys;  // the fitted numbers: the law's keys (GHR: alpha[, actuator_lag]), then "tau"
  std::vector<Estimate> values;   // with their 95% intervals, in the order of `keys`
  std::vector<std::pair<std::string, double>> fixed;  // keys held at their defaults (IDM's exponent delta)
  double rmse_spacing_m = 0, rmse_speed_mps = 0;
  double nrmse_spacing = 0;  // the spacing RMSE over the root mean square of the observed spacing
  double residual_autocorrelation = 0;
  std::string correlation_note;  // the strongest correlation among the fitted numbers
  /// n log(RSS / n) + 2 k and + k log n: n residuals, k fitted numbers (the two
  /// nuisance offsets of the initial state included). The residuals are
  /// correlated in time, so their evidence is overstated; they rank laws on one record.
  double aic = 0, bic = 0;
  std::size_t fitted_numbers = 0;
  // The fitted law's verdicts at the observed mean speed, linearised at its own
  // equilibrium spacing there (GHR: at the observed mean spacing).
  bool locally_stable = false, non_oscillatory = false, string_stable = false;
  double equilibrium_spacing_m = 0;
  std::string regime_basis;
  std::vector<std::string> warnings;
  std::vector<double> fitted_spacing, fitted_speed;  // at the follower's window samples
};

struct FollowerCalibration {
  std::string label;
  std::int64_t follower = 0, leader = 0;
  Estimate alpha, tau;
  std::optional<Estimate> actuator_lag;
  double rmse_spacing_m = 0, rmse_speed_mps = 0;
  double fit_start_s = 0, fit_end_s = 0;          // the window the residuals cover
  std::size_t samples = 0;                        // residuals (samples in the window)
  double mean_speed_mps = 0, mean_spacing_m = 0;  // the follower's, over the window
  double measurement_noise_m = 0;                 // position noise estimated from the record's 4th differences
  double residual_autocorrelation = 0;            // lag-1, of the spacing residuals
  std::string correlation_note;                   // the strongest correlation among the fitted numbers
  // The fitted driver's regime at the observed mean speed and spacing (as equilibrium).
  bool locally_stable = false, non_oscillatory = false, string_stable = false;
  double beta_tau = 0;
  std::vector<std::string> warnings;
  /// With `CalibrationOptions::laws`: each law's fit, and the one of least BIC.
  /// The fields above are GHR's when it was among them; the report shows the best law's.
  std::vector<LawCalibration> laws;
  std::string best_law;
  // The window's samples, for figures: observed and replayed spacing and speed.
  std::vector<double> time, observed_spacing, fitted_spacing, observed_speed, fitted_speed;
};

struct CalibrationResult {
  double m = 2.0, l = 1.0;
  std::optional<Estimate> m_fit, l_fit;  // when fitted (shared by every follower)
  std::vector<FollowerCalibration> vehicles;
  std::vector<SkippedPair> skipped;   // too short, or the replay broke down at every candidate
  std::vector<std::string> warnings;  // about the shared numbers
};

/// The interval method, for reports.
inline constexpr const char* kCalibrationCiMethod = "jacobian_batch_means_plus_leader_noise";

/// Fits every pair (in parallel when m and l are fixed). Pairs that are too
/// short (under tau_max + 10 s, or fewer than 50 samples after tau_max) are skipped
/// with the reason. `progress(done, total)` counts pairs.
CalibrationResult calibrate(const std::vector<ObservedPair>& pairs, const CalibrationOptions& options,
                            const Progress& progress = {});

/// What calibrate will cost (time, memory) before it starts: each pair's
/// profile over tau (a solve every 0.1 s of [tau_min, tau_max], each replaying
/// the record about a dozen times), the shared fit of m or l, and the Jacobian
/// of the intervals (every row by every fitted number). Measured: 60000 rows of
/// one pair, alpha and tau, 29 s on one core.
StudyEstimate estimate_calibration(const std::vector<ObservedPair>& pairs, const CalibrationOptions& options);

}  // namespace ccfm
