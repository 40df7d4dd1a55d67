#pragma once
// Private to the calibrations (GHR's in calibration.cpp, the other laws' in
// law_calibration.cpp): what they share. A record's fit window and noise, the
// solves, and the 95% intervals of the fitted numbers.
#include <atomic>
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <ceres/ceres.h>
#include <Eigen/Dense>

#include "ccfm/studies/calibration.hpp"
#include "ccfm/studies/observed_pair.hpp"
#include "ccfm/studies/replay.hpp"

namespace ccfm::detail {

inline constexpr double kMinWindow = 10.0;      // s of residuals a fit needs
inline constexpr std::size_t kMinSamples = 50;  // and samples
inline constexpr double kMaxStep = 0.05;  // s: the replay's step at most (RK4; see docs/calibration.md for its error)
inline constexpr double kProfileSpacing = 0.1;  // s between the profile's tau values
// Batch means: blocks per follower, and Student's t quantile (97.5%) for their
// kBatches - 1 degrees of freedom.
inline constexpr std::size_t kBatches = 10;
inline constexpr std::size_t kLeaderNoiseDraws = 40;  // replays for the leader-noise term of the covariance
inline constexpr double kT95 = 2.2621571627982053;

// A pair made ready: its window and what the fit compares.
struct Prepared {
  const ObservedPair* pair = nullptr;
  double start = 0, step = 0;
  std::size_t first = 0, count = 0;  // the residual samples: [first, first + count)
  double mean_speed = 0, mean_spacing = 0, noise = 0;
  double alpha0 = 0;  // the alpha of a gain of 0.5 /s at the mean speed and spacing: the search's start
};

// Ends a solve at its next iteration once the run is cancelled (Ctrl-C in Python).
class CancelCallback : public ceres::IterationCallback {
 public:
  explicit CancelCallback(const std::atomic<bool>* cancel) : cancel_(cancel) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return cancel_ && cancel_->load(std::memory_order_relaxed) ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }

 private:
  const std::atomic<bool>* cancel_;
};

ceres::Solver::Options solver_options(bool tight, int threads);
/// Solves pb (tight: to the last digits, for the final fit; else a basin's
/// search); the final cost, or infinity when no usable solution was found.
double solve(ceres::Problem& pb, bool tight, const std::atomic<bool>* cancel, int threads = 1);
bool cancelled(const CalibrationOptions& o);
/// The sd of white noise in x, from its 4th differences.
double white_noise_sd(const std::vector<double>& x);
/// Makes p ready for a fit (its window, step, means and noise), or says why it cannot be fitted.
std::optional<std::string> prepare(const ObservedPair& p, const CalibrationOptions& o, Prepared& out);

/// One follower's rows of the residual vector.
struct ResidualGroup {
  std::size_t begin, count;
};
/// The sandwich covariance of the least-squares estimate with its middle by batch means.
Eigen::MatrixXd batch_means_covariance(const Eigen::MatrixXd& J, const Eigen::VectorXd& r,
                                       const std::vector<ResidualGroup>& groups);
/// The replayed positions of group g's follower at the estimate, on `prepared`'s record
/// (the original one, or one whose leader was re-noised).
using ReplayAt = std::function<std::vector<double>(std::size_t g, const Prepared& prepared)>;
/// The estimate's response to the noise in the observed leaders (ready[g] is group g's record).
Eigen::MatrixXd leader_noise_covariance(const Eigen::MatrixXd& J, const std::vector<const Prepared*>& ready,
                                        const std::vector<ResidualGroup>& groups, const ReplayAt& replay,
                                        unsigned threads);
/// The 95% interval of a number with its variance, kept inside [lo, hi].
Estimate estimate(double value, double variance, double lo, double hi);
/// Warns of an interval wider than +-50% or a value at its bound.
void check_estimate(std::vector<std::string>& warnings, const std::string& name, const Estimate& e, double lo,
                    double hi);
/// A replay's residuals against the record over the fit window.
struct ResidualSummary {
  double rmse_spacing_m = 0, rmse_speed_mps = 0;
  double residual_autocorrelation = 0;  // lag-1, of the spacing residuals
  double rms_spacing_m = 0;             // of the observed spacing itself
  std::vector<double> time, observed_spacing, fitted_spacing, observed_speed, fitted_speed;
};
ResidualSummary summarize(const Prepared& p, const Replay& r);
/// For a law's fit: the summary into its fields (and the normalised RMSE).
void describe_fit(LawCalibration& c, const Prepared& p, const Replay& r);
/// The strongest correlation among the numbers `names` (cov's rows `index`),
/// as "a ~ b: r = x", and a warning for each pair beyond |r| = 0.95.
std::string correlation_warnings(const Eigen::MatrixXd& cov, const std::vector<std::size_t>& index,
                                 const std::vector<std::string>& names, std::vector<std::string>& warnings);
/// The same over the numbers 0 .. names.size() - 1 of cov.
std::string correlation_warnings(const Eigen::MatrixXd& cov, const std::vector<std::string>& names,
                                 std::vector<std::string>& warnings);
/// calibrate --law: AIC and BIC of c from its spacing RMSE over `samples` residuals.
void information_criteria(LawCalibration& c, std::size_t samples);
/// `law`'s fit to one prepared follower; nullopt when the replay broke down at every tau (or on cancel).
std::optional<LawCalibration> fit_law(const Prepared& p, const OtherLaw& law, const CalibrationOptions& o);

/// Ceres' glog messages off (a failed trial point is an expected event of the search).
void quiet_ceres_logging();

}  // namespace ccfm::detail
