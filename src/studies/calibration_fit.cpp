// What every calibration shares, whatever the law: the record's window and
// noise, Ceres' solves, and the intervals (the sandwich covariance by batch
// means plus the leader's noise), from calibration_fit.hpp.
#include "studies/calibration_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <random>

#include <glog/logging.h>

#include "ccfm/core/error.hpp"
#include "ccfm/core/parallel.hpp"

namespace ccfm::detail {

ceres::Solver::Options solver_options(bool tight, int threads) {
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::DENSE_QR;
  o.logging_type = ceres::SILENT;
  o.minimizer_progress_to_stdout = false;
  o.num_threads = std::max(1, threads);
  o.max_num_iterations = tight ? 200 : 40;
  o.function_tolerance = tight ? 1e-16 : 1e-9;
  o.gradient_tolerance = tight ? 1e-18 : 1e-12;
  o.parameter_tolerance = tight ? 1e-13 : 1e-8;
  return o;
}

double solve(ceres::Problem& pb, bool tight, const std::atomic<bool>* cancel, int threads) {
  ceres::Solver::Summary summary;
  ceres::Solver::Options options = solver_options(tight, threads);
  CancelCallback stop(cancel);
  if (cancel) options.callbacks.push_back(&stop);
  ceres::Solve(options, &pb, &summary);
  return summary.IsSolutionUsable() ? summary.final_cost : std::numeric_limits<double>::infinity();
}

bool cancelled(const CalibrationOptions& o) { return o.cancel && o.cancel->load(std::memory_order_relaxed); }

double white_noise_sd(const std::vector<double>& x) {
  // White noise of sd s gives 4th differences of variance 70 s^2; a smooth path
  // sampled at 10 Hz gives almost none (x'''' dt^4).
  if (x.size() < 6) return 0.0;
  double sum = 0;
  for (std::size_t k = 4; k < x.size(); ++k) {
    const double d4 = x[k] - 4 * x[k - 1] + 6 * x[k - 2] - 4 * x[k - 3] + x[k - 4];
    sum += d4 * d4;
  }
  return std::sqrt(sum / static_cast<double>(x.size() - 4) / 70.0);
}

std::optional<std::string> prepare(const ObservedPair& p, const CalibrationOptions& o, Prepared& out) {
  validate_pair(p);
  const auto& t = p.time;
  const double span = t.back() - t.front();
  if (t.size() < kMinSamples || span < o.tau_max + kMinWindow)
    return "too short: " + format_brief(span) + " s in " + std::to_string(t.size()) +
           " samples; a fit needs tau_max + " + format_brief(kMinWindow) +
           " s = " + format_brief(o.tau_max + kMinWindow) + " s and " + std::to_string(kMinSamples) + " samples";
  out.pair = &p;
  // A margin past tau_max, for the difference quotients at the bound.
  out.start = t.front() + o.tau_max * (1 + 1e-3) + kMaxStep;
  out.first = static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), out.start) - t.begin());
  out.count = t.size() - out.first;
  if (out.count < kMinSamples)
    return "too short: " + std::to_string(out.count) + " samples after the first tau_max = " + format_brief(o.tau_max) +
           " s (the history); a fit needs " + std::to_string(kMinSamples);
  std::vector<double> dt(t.size() - 1);
  for (std::size_t k = 0; k + 1 < t.size(); ++k) dt[k] = t[k + 1] - t[k];
  std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
  const double median = dt[dt.size() / 2];
  out.step = median / std::ceil(median / kMaxStep - 1e-9);
  double su = 0, ss = 0;
  for (std::size_t k = out.first; k < t.size(); ++k) {
    su += p.follower_speed[k];
    ss += p.leader_position[k] - p.follower_position[k];
  }
  out.mean_speed = su / static_cast<double>(out.count);
  out.mean_spacing = ss / static_cast<double>(out.count);
  if (!(out.mean_spacing > 0))
    return "the mean spacing " + format_brief(out.mean_spacing) + " m is not positive (is the leader behind?)";
  if (!(out.mean_speed > 0.1))
    return "the follower's mean speed " + format_brief(out.mean_speed) + " m/s: it hardly moves, nothing to fit";
  out.noise = white_noise_sd(p.follower_position);
  out.alpha0 = 0.5 * std::pow(out.mean_spacing, o.l) / std::pow(out.mean_speed, o.m);
  return std::nullopt;
}

// The sandwich covariance B (sum over followers of their scores' covariance)
// B, B = (J'J)^-1, the scores' covariance by batch means: each follower's
// window cut into kBatches contiguous blocks, whose score sums are (nearly)
// independent when a block outlasts the residuals' correlation, which a
// kernel estimate (Newey-West) missed here: the replay's response to the noise
// in the observed leader decays over tens of seconds.
Eigen::MatrixXd batch_means_covariance(const Eigen::MatrixXd& J, const Eigen::VectorXd& r,
                                       const std::vector<ResidualGroup>& groups) {
  const auto p = J.cols();
  Eigen::MatrixXd omega = Eigen::MatrixXd::Zero(p, p);
  for (const auto& [b, n] : groups) {
    for (std::size_t k = 0; k < kBatches; ++k) {
      const std::size_t lo = b + n * k / kBatches, hi = b + n * (k + 1) / kBatches;
      const auto rows = static_cast<Eigen::Index>(hi - lo);
      const Eigen::VectorXd S = J.middleRows(static_cast<Eigen::Index>(lo), rows).transpose() *
                                r.segment(static_cast<Eigen::Index>(lo), rows);
      omega += S * S.transpose();
    }
  }
  omega *= static_cast<double>(kBatches) / static_cast<double>(kBatches - 1);
  const Eigen::MatrixXd bread = (J.transpose() * J).completeOrthogonalDecomposition().pseudoInverse();
  return bread * omega * bread;
}

// What the residuals cannot show: the estimate's response to the noise in the
// observed leader, which the fit partly absorbs (the residuals are orthogonal to
// J). Each draw perturbs every leader record by white noise of the record's own
// level (positions and speeds, from their 4th differences), replays at the
// estimate, and maps the change through the least-squares step
// (J'J)^-1 J' dx; the draws' covariance is added to the sandwich's.
Eigen::MatrixXd leader_noise_covariance(const Eigen::MatrixXd& J, const std::vector<const Prepared*>& ready,
                                        const std::vector<ResidualGroup>& groups, const ReplayAt& replay,
                                        unsigned threads) {
  const auto p = J.cols();
  const Eigen::MatrixXd step = (J.transpose() * J).completeOrthogonalDecomposition().pseudoInverse() * J.transpose();
  std::vector<std::vector<double>> base(ready.size());
  for (std::size_t g = 0; g < ready.size(); ++g) base[g] = replay(g, *ready[g]);
  std::vector<Eigen::VectorXd> draws(kLeaderNoiseDraws);
  parallel_for(kLeaderNoiseDraws, threads, [&](std::size_t b) {
    Eigen::VectorXd dx = Eigen::VectorXd::Zero(J.rows());
    for (std::size_t g = 0; g < ready.size(); ++g) {
      const Prepared& prep = *ready[g];
      const ObservedPair& q = *prep.pair;
      std::mt19937_64 rng(0x9E3779B97F4A7C15ull * (b + 1) + g);  // fixed: the same intervals every run
      std::normal_distribution<double> unit(0.0, 1.0);
      const double sx = white_noise_sd(q.leader_position), su = white_noise_sd(q.leader_speed);
      ObservedPair noisy = q;
      for (std::size_t k = 0; k < q.time.size(); ++k) {
        noisy.leader_position[k] += sx * unit(rng);
        noisy.leader_speed[k] += su * unit(rng);
      }
      Prepared moved = prep;
      moved.pair = &noisy;
      const std::vector<double>& a = base[g];
      const std::vector<double> c = replay(g, moved);
      for (std::size_t k = 0; k < prep.count; ++k)
        if (std::isfinite(a[k]) && std::isfinite(c[k]))
          dx[static_cast<Eigen::Index>(groups[g].begin + k)] = c[k] - a[k];
    }
    draws[b] = step * dx;
  });
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(p, p);
  for (const auto& d : draws) cov += d * d.transpose();
  return cov / static_cast<double>(kLeaderNoiseDraws);
}

// The 95% interval on a scale where the number's bounds lie at infinity, the
// logit of u = (x - lo) / (hi - lo), mapped back: it never leaves [lo, hi], and
// where the standard error is small against the distance to the bounds it is the
// symmetric one to first order (the logit is nearly linear over a few standard
// errors), so its coverage is that of the covariance. Over a range as wide as
// alpha's (1e-4 to 1e4 times the start) it is in effect a log-scale interval.
// At a bound itself the logit's slope is infinite: the symmetric interval, clipped.
Estimate estimate(double value, double variance, double lo, double hi) {
  const double sd = std::sqrt(std::max(0.0, variance)), half = kT95 * sd;
  const double w = hi - lo, u = (value - lo) / w;
  if (sd == 0 || !(u > 1e-9 && u < 1 - 1e-9)) return {value, std::max(lo, value - half), std::min(hi, value + half)};
  const double phi = std::log(u / (1 - u)), s_phi = sd / (w * u * (1 - u));
  auto back = [&](double z) { return lo + w / (1 + std::exp(-z)); };
  return {value, back(phi - kT95 * s_phi), back(phi + kT95 * s_phi)};
}

void check_estimate(std::vector<std::string>& warnings, const std::string& name, const Estimate& e, double lo,
                    double hi) {
  const double half = 0.5 * (e.ci_high - e.ci_low);
  if (!(half <= 0.5 * std::abs(e.value)))
    warnings.push_back(name + " is poorly identified: its 95% interval [" + format_brief(e.ci_low) + ", " +
                       format_brief(e.ci_high) + "] is wider than +-50% of the value");
  const double tol = 1e-6 * (hi - lo);
  if (e.value <= lo + tol || e.value >= hi - tol)
    warnings.push_back(name + " = " + format_brief(e.value) + " is at its bound [" + format_brief(lo) + ", " +
                       format_brief(hi) + "]: the best fit may lie outside it");
}
// Ceres reports through glog, to stderr: a failed trial point (a replay that
// collides) is an expected event of the search here, not an error to print.
void quiet_ceres_logging() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (!google::IsGoogleLoggingInitialized()) google::InitGoogleLogging("ccfm");
    FLAGS_minloglevel = google::GLOG_FATAL;
  });
}

ResidualSummary summarize(const Prepared& p, const Replay& r) {
  const ObservedPair& q = *p.pair;
  ResidualSummary out;
  double ss = 0, su = 0, lag1 = 0, so = 0;
  std::vector<double> res(r.position.size());
  for (std::size_t k = 0; k < r.position.size(); ++k) {
    const std::size_t i = p.first + k;
    res[k] = r.position[k] - q.follower_position[i];
    ss += res[k] * res[k];
    su += (r.speed[k] - q.follower_speed[i]) * (r.speed[k] - q.follower_speed[i]);
    if (k > 0) lag1 += res[k] * res[k - 1];
    out.time.push_back(q.time[i]);
    out.observed_spacing.push_back(q.leader_position[i] - q.follower_position[i]);
    out.fitted_spacing.push_back(q.leader_position[i] - r.position[k]);
    out.observed_speed.push_back(q.follower_speed[i]);
    out.fitted_speed.push_back(r.speed[k]);
    so += out.observed_spacing.back() * out.observed_spacing.back();
  }
  const double count = static_cast<double>(std::max<std::size_t>(1, res.size()));
  out.rmse_spacing_m = std::sqrt(ss / count);
  out.rmse_speed_mps = std::sqrt(su / count);
  out.residual_autocorrelation = ss > 0 ? lag1 / ss : 0.0;
  out.rms_spacing_m = std::sqrt(so / count);
  return out;
}

void describe_fit(LawCalibration& c, const Prepared& p, const Replay& r) {
  ResidualSummary s = summarize(p, r);
  c.rmse_spacing_m = s.rmse_spacing_m;
  c.rmse_speed_mps = s.rmse_speed_mps;
  c.residual_autocorrelation = s.residual_autocorrelation;
  c.nrmse_spacing = s.rms_spacing_m > 0 ? s.rmse_spacing_m / s.rms_spacing_m : 0.0;
  c.fitted_spacing = std::move(s.fitted_spacing);
  c.fitted_speed = std::move(s.fitted_speed);
}

std::string correlation_warnings(const Eigen::MatrixXd& cov, const std::vector<std::size_t>& index,
                                 const std::vector<std::string>& names, std::vector<std::string>& warnings) {
  auto var = [&](std::size_t c) { return cov(static_cast<Eigen::Index>(c), static_cast<Eigen::Index>(c)); };
  double strongest = 0;
  std::string note;
  for (std::size_t a = 0; a < index.size(); ++a)
    for (std::size_t b = a + 1; b < index.size(); ++b) {
      const double rho = cov(static_cast<Eigen::Index>(index[a]), static_cast<Eigen::Index>(index[b])) /
                         std::sqrt(var(index[a]) * var(index[b]));
      if (!std::isfinite(rho)) continue;
      if (std::abs(rho) > std::abs(strongest)) {
        strongest = rho;
        note = names[a] + " ~ " + names[b] + ": r = " + format_brief(std::round(rho * 1000) / 1000);
      }
      if (std::abs(rho) > 0.95)
        warnings.push_back(names[a] + " and " + names[b] + " are strongly correlated (r = " +
                           format_brief(std::round(rho * 1000) / 1000) + "): the record barely tells them apart");
    }
  return note;
}

std::string correlation_warnings(const Eigen::MatrixXd& cov, const std::vector<std::string>& names,
                                 std::vector<std::string>& warnings) {
  std::vector<std::size_t> index(names.size());
  for (std::size_t k = 0; k < index.size(); ++k) index[k] = k;
  return correlation_warnings(cov, index, names, warnings);
}

}  // namespace ccfm::detail
