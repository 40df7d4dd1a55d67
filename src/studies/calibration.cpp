// Calibration: per follower, a profile search over tau (alpha, and the lag,
// fitted at each tau on a grid), then Ceres' bounded Levenberg-Marquardt over
// every number from the best grid point. The spacing residual is the replay's
// position error (the leader is the observed input, so the spacing error is
// the follower's position error). Intervals: the sandwich covariance of the
// least-squares estimate, its middle by batch means (the residuals are not
// white: the replay responds to the noise in the observed leader).
#include "ccfm/studies/calibration.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <random>
#include <thread>

#include <ceres/ceres.h>
#include <glog/logging.h>
#include <Eigen/Dense>

#include "ccfm/core/error.hpp"
#include "ccfm/linear/linear.hpp"
#include "ccfm/model/platoon.hpp"
#include "ccfm/studies/replay.hpp"

namespace ccfm {

namespace {
constexpr double kMinWindow = 10.0;      // s of residuals a fit needs
constexpr std::size_t kMinSamples = 50;  // and samples
constexpr double kMaxStep = 0.05;        // s: the replay's step at most (RK4; see docs/calibration.md for its error)
constexpr double kProfileSpacing = 0.1;  // s between the profile's tau values
// Batch means: blocks per follower, and Student's t quantile (97.5%) for their
// kBatches - 1 degrees of freedom.
constexpr std::size_t kBatches = 10;
constexpr std::size_t kLeaderNoiseDraws = 40;  // replays for the leader-noise term of the covariance
constexpr double kT95 = 2.2621571627982053;

// A pair made ready: its window and what the fit compares.
struct Prepared {
  const ObservedPair* pair = nullptr;
  double start = 0, step = 0;
  std::size_t first = 0, count = 0;  // the residual samples: [first, first + count)
  double mean_speed = 0, mean_spacing = 0, noise = 0;
  double alpha0 = 0;  // the alpha of a gain of 0.5 /s at the mean speed and spacing: the search's start
};

// The numbers of one follower's fit, laid out as Ceres' parameter blocks.
struct Numbers {
  std::array<double, 3> driver{};   // alpha, tau, T
  std::array<double, 2> offsets{};  // the initial state's position and speed offsets (nuisance)
  std::array<double, 2> shared{};   // m, l
};

// The replayed follower's positions at the window's samples (NaN from a
// breakdown on, or everywhere for numbers the replay cannot take).
std::vector<double> replayed_positions(const Prepared& p, const double* driver, const double* offsets,
                                       const double* shared, bool lagged) {
  std::vector<double> out(p.count, std::numeric_limits<double>::quiet_NaN());
  const DriverParameters d{driver[0], driver[1], lagged ? driver[2] : 0.0};
  if (!(d.tau >= p.step) || !(d.alpha > 0) || (lagged && !(d.actuator_lag >= p.step))) return out;
  const Replay r = replay_follower(*p.pair, d, {shared[0], shared[1], p.start, p.step, offsets[0], offsets[1]});
  std::copy_n(r.position.begin(), std::min(r.position.size(), p.count), out.begin());
  return out;
}
std::vector<double> replayed_positions(const Prepared& p, const Numbers& n, bool lagged) {
  return replayed_positions(p, n.driver.data(), n.offsets.data(), n.shared.data(), lagged);
}

struct SpacingResidual {
  const Prepared* p;
  bool lagged;
  bool operator()(double const* const* par, double* res) const {
    const std::vector<double> x = replayed_positions(*p, par[0], par[1], par[2], lagged);
    for (std::size_t k = 0; k < p->count; ++k) {
      if (std::isnan(x[k])) return false;  // a trial point the model breaks down at
      res[k] = x[k] - p->pair->follower_position[p->first + k];
    }
    return true;
  }
};

// Central differences for the fit itself; forward ones (half the replays) where
// only the profile's basin is sought.
template <ceres::NumericDiffMethodType Method>
ceres::CostFunction* make_spacing_cost(const Prepared& p, bool lagged) {
  auto* f = new ceres::DynamicNumericDiffCostFunction<SpacingResidual, Method>(new SpacingResidual{&p, lagged});
  f->AddParameterBlock(lagged ? 3 : 2);
  f->AddParameterBlock(2);
  f->AddParameterBlock(2);
  f->SetNumResiduals(static_cast<int>(p.count));
  return f;
}

ceres::CostFunction* spacing_cost(const Prepared& p, bool lagged, bool central) {
  return central ? make_spacing_cost<ceres::CENTRAL>(p, lagged) : make_spacing_cost<ceres::FORWARD>(p, lagged);
}

struct Bounds {
  double alpha_lo, alpha_hi, tau_lo, tau_hi, lag_lo, lag_hi;
};

Bounds bounds_for(const Prepared& p, const CalibrationOptions& o) {
  return {p.alpha0 * 1e-4, p.alpha0 * 1e4, std::max(o.tau_min, p.step), o.tau_max, p.step, o.lag_max};
}

// Adds one follower's residuals; which numbers are free is the caller's.
void add_follower(ceres::Problem& pb, const Prepared& p, Numbers& n, double* shared, const Bounds& b, bool lagged,
                  bool central = true) {
  pb.AddResidualBlock(spacing_cost(p, lagged, central), nullptr, n.driver.data(), n.offsets.data(), shared);
  pb.SetParameterLowerBound(n.driver.data(), 0, b.alpha_lo);
  pb.SetParameterUpperBound(n.driver.data(), 0, b.alpha_hi);
  pb.SetParameterLowerBound(n.driver.data(), 1, b.tau_lo);
  pb.SetParameterUpperBound(n.driver.data(), 1, b.tau_hi);
  if (lagged) {
    pb.SetParameterLowerBound(n.driver.data(), 2, b.lag_lo);
    pb.SetParameterUpperBound(n.driver.data(), 2, b.lag_hi);
  }
}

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

double solve(ceres::Problem& pb, bool tight, const std::atomic<bool>* cancel, int threads = 1) {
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

// The profile over tau, then the fit of every number of one follower from its best point.
Numbers fit_one(const Prepared& p, const CalibrationOptions& o) {
  const bool lagged = o.fit_lag;
  const double alpha0 = p.alpha0;
  const Bounds b = bounds_for(p, o);
  Numbers best;
  double best_cost = std::numeric_limits<double>::infinity();
  Numbers n;
  n.driver = {alpha0, b.tau_lo, lagged ? std::max(0.3, b.lag_lo) : 0.0};
  n.shared = {o.m, o.l};
  const int points = std::max(2, static_cast<int>(std::ceil((b.tau_hi - b.tau_lo) / kProfileSpacing)) + 1);
  for (int g = 0; g < points; ++g) {
    n.driver[1] = b.tau_lo + (b.tau_hi - b.tau_lo) * g / (points - 1);
    n.offsets = {0.0, 0.0};
    ceres::Problem::Options po;
    ceres::Problem pb(po);
    add_follower(pb, p, n, n.shared.data(), b, lagged, false);
    pb.SetManifold(n.driver.data(), new ceres::SubsetManifold(lagged ? 3 : 2, {1}));
    pb.SetParameterBlockConstant(n.offsets.data());
    pb.SetParameterBlockConstant(n.shared.data());
    if (cancelled(o)) return best;
    const double cost = solve(pb, false, o.cancel);
    if (cost < best_cost) best_cost = cost, best = n;
    if (!std::isfinite(cost)) n.driver[0] = alpha0;  // a failed point must not seed the next
  }
  if (!std::isfinite(best_cost)) return best;  // every tau broke the replay: the caller reports it
  ceres::Problem pb;
  add_follower(pb, p, best, best.shared.data(), b, lagged);
  pb.SetParameterBlockConstant(best.shared.data());
  solve(pb, true, o.cancel);
  return best;
}

// One follower's rows of the residual vector.
struct ResidualGroup {
  std::size_t begin, count;
};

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
Eigen::MatrixXd leader_noise_covariance(const Eigen::MatrixXd& J, const std::vector<Prepared>& ready,
                                        const std::vector<std::size_t>& kept, const std::vector<Numbers>& fits,
                                        const std::vector<ResidualGroup>& groups, bool lagged, unsigned threads) {
  const auto p = J.cols();
  const Eigen::MatrixXd step = (J.transpose() * J).completeOrthogonalDecomposition().pseudoInverse() * J.transpose();
  std::vector<std::vector<double>> base(kept.size());
  for (std::size_t g = 0; g < kept.size(); ++g) base[g] = replayed_positions(ready[kept[g]], fits[kept[g]], lagged);
  std::vector<Eigen::VectorXd> draws(kLeaderNoiseDraws);
  parallel_for(kLeaderNoiseDraws, threads, [&](std::size_t b) {
    Eigen::VectorXd dx = Eigen::VectorXd::Zero(J.rows());
    for (std::size_t g = 0; g < kept.size(); ++g) {
      const Prepared& prep = ready[kept[g]];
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
      const std::vector<double> c = replayed_positions(moved, fits[kept[g]], lagged);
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

struct Column {
  double* block;
  int index;
  std::string name;
  std::size_t follower;  // SIZE_MAX for the shared numbers
  bool nuisance;
};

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

// What a smooth misfit points to: an unfitted actuator lag, or, once one was
// fitted and did not remove it, something the law has no term for.
std::string misfit_hint(bool lag_fitted) {
  if (!lag_fitted)
    return "the model may be missing dynamics (an actuator lag? --fit alpha,tau,actuator_lag) or the leader is "
           "misidentified";
  return "a fitted actuator lag did not remove them: the car may follow another law (a spacing policy, as an "
         "ACC's constant time headway: this law has none), or the driver changed, or the leader is misidentified";
}

void describe(FollowerCalibration& f, const Prepared& p, const Numbers& n, const CalibrationOptions& o) {
  const ReplaySettings s{n.shared[0], n.shared[1], p.start, p.step, n.offsets[0], n.offsets[1]};
  const Replay r = replay_follower(*p.pair, {n.driver[0], n.driver[1], o.fit_lag ? n.driver[2] : 0.0}, s);
  const ObservedPair& q = *p.pair;
  double ss = 0, su = 0, lag1 = 0;
  std::vector<double> res(r.position.size());
  for (std::size_t k = 0; k < r.position.size(); ++k) {
    const std::size_t i = p.first + k;
    res[k] = r.position[k] - q.follower_position[i];
    ss += res[k] * res[k];
    su += (r.speed[k] - q.follower_speed[i]) * (r.speed[k] - q.follower_speed[i]);
    if (k > 0) lag1 += res[k] * res[k - 1];
    f.time.push_back(q.time[i]);
    f.observed_spacing.push_back(q.leader_position[i] - q.follower_position[i]);
    f.fitted_spacing.push_back(q.leader_position[i] - r.position[k]);
    f.observed_speed.push_back(q.follower_speed[i]);
    f.fitted_speed.push_back(r.speed[k]);
  }
  const double count = static_cast<double>(std::max<std::size_t>(1, res.size()));
  f.rmse_spacing_m = std::sqrt(ss / count);
  f.rmse_speed_mps = std::sqrt(su / count);
  f.residual_autocorrelation = ss > 0 ? lag1 / ss : 0.0;
  f.fit_start_s = q.time[p.first];
  f.fit_end_s = q.time.back();
  f.samples = p.count;
  f.mean_speed_mps = p.mean_speed;
  f.mean_spacing_m = p.mean_spacing;
  f.measurement_noise_m = p.noise;
  const Platoon one(n.shared[0], n.shared[1], 1.0,
                    {Vehicle(n.driver[0], n.driver[1], p.mean_spacing, o.fit_lag ? n.driver[2] : 0.0)});
  const VehicleLinear v = analyze_linear(one, p.mean_speed, LinearOptions{false}).vehicles.front();
  f.locally_stable = v.locally_stable;
  f.non_oscillatory = v.non_oscillatory;
  f.string_stable = v.string_stable;
  f.beta_tau = v.beta_tau;
  // Residuals far above the record's own noise and smooth in time: the model misses something.
  if (f.rmse_spacing_m > std::max(3.0 * p.noise, 1e-3) && f.residual_autocorrelation > 0.5)
    f.warnings.push_back(
        "residuals are not noise-like: spacing RMSE " + format_brief(f.rmse_spacing_m) + " m against position noise ~" +
        format_brief(p.noise) + " m estimated from the record, lag-1 autocorrelation " +
        format_brief(std::round(f.residual_autocorrelation * 1000) / 1000) + ": " + misfit_hint(o.fit_lag));
  for (const auto& note : q.notes) f.warnings.push_back(note);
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
}  // namespace

namespace {
// Ceres reports through glog, to stderr: a failed trial point (a replay that
// collides) is an expected event of the search here, not an error to print.
void quiet_ceres_logging() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (!google::IsGoogleLoggingInitialized()) google::InitGoogleLogging("ccfm");
    FLAGS_minloglevel = google::GLOG_FATAL;
  });
}
}  // namespace

void CalibrationOptions::set_fit(const std::vector<std::string>& names) {
  bool alpha = false, tau = false;
  fit_lag = fit_m = fit_l = false;
  std::string given;
  for (const auto& f : names) {
    given += (given.empty() ? "" : ",") + f;
    if (f == "alpha")
      alpha = true;
    else if (f == "tau")
      tau = true;
    else if (f == "actuator_lag")
      fit_lag = true;
    else if (f == "m")
      fit_m = true;
    else if (f == "l")
      fit_l = true;
    else
      throw InputError("fit: unknown number \"" + echo(f) + "\" (allowed: alpha, tau, actuator_lag, m, l)");
  }
  if (!alpha || !tau) throw InputError("fit = \"" + echo(given) + "\": must include alpha and tau");
}

void CalibrationOptions::validate() const {
  require_range("tau_min", tau_min, 0.0, true, 30.0, false);
  require_range("tau_max", tau_max, tau_min, true, 30.0, false);
  require_range("lag_max", lag_max, 0.0, true, 100.0, false);
  require_range("m", m, -2.0, false, 2.0, false);
  require_range("l", l, 0.0, false, 5.0, false);
}

StudyEstimate estimate_calibration(const std::vector<ObservedPair>& pairs, const CalibrationOptions& o) {
  StudyEstimate e(study_workers(o.threads));
  const double points = std::max(2.0, std::ceil((o.tau_max - o.tau_min) / kProfileSpacing) + 1);
  const double free_numbers = 4.0 + (o.fit_lag ? 1.0 : 0.0);  // alpha, tau, [lag], two offsets a pair
  double rows = 0, cols = (o.fit_m ? 1.0 : 0.0) + (o.fit_l ? 1.0 : 0.0);
  for (const ObservedPair& p : pairs) {
    const double n = static_cast<double>(p.time.size());
    rows += n;
    cols += free_numbers;
    // 29 s for 60000 rows and 30 profile points: 1.6e-5 s a row and point; a lag doubles it.
    e.cpu_seconds += n * 1.6e-5 * points * (o.fit_lag ? 2.0 : 1.0);
    e.run_bytes = std::max(e.run_bytes, 64.0 * n);  // one replay's states and duals
  }
  e.runs = static_cast<double>(pairs.size());
  // The shared fit of m or l solves every pair together, on the workers.
  if (o.fit_m || o.fit_l) e.cpu_seconds += rows * 2e-4 * (o.fit_lag ? 2.0 : 1.0);
  // The Jacobian of the intervals, dense: every row by every free number.
  e.kept_bytes = rows * cols * 8.0 + rows * 48.0;
  return e;
}

CalibrationResult calibrate(const std::vector<ObservedPair>& pairs, const CalibrationOptions& o,
                            const Progress& progress) {
  o.validate();
  quiet_ceres_logging();
  CalibrationResult out;
  out.m = o.m;
  out.l = o.l;
  std::vector<Prepared> ready;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    Prepared p;
    if (auto why = prepare(pairs[i], o, p)) {
      out.skipped.push_back({pairs[i].label, *why});
      continue;
    }
    ready.push_back(p);
  }
  std::vector<Numbers> fits(ready.size());
  parallel_for(
      ready.size(), o.threads, [&](std::size_t j) { fits[j] = fit_one(ready[j], o); }, progress);
  if (cancelled(o)) return out;

  // Every follower's residuals together: for the shared m, l, and for the intervals.
  std::vector<std::size_t> kept;
  for (std::size_t j = 0; j < ready.size(); ++j) {
    const std::vector<double> x = replayed_positions(ready[j], fits[j], o.fit_lag);
    if (std::none_of(x.begin(), x.end(), [](double v) { return std::isnan(v); }))
      kept.push_back(j);
    else
      out.skipped.push_back(
          {ready[j].pair->label, "the replay broke down (collision or non-finite) at every tau tried"});
  }
  if (kept.empty()) return out;
  std::array<double, 2> shared{o.m, o.l};
  std::vector<Bounds> bounds(ready.size());
  for (std::size_t j : kept) bounds[j] = bounds_for(ready[j], o);
  if (o.fit_m || o.fit_l) {
    ceres::Problem pb;
    for (std::size_t j : kept) add_follower(pb, ready[j], fits[j], shared.data(), bounds[j], o.fit_lag);
    if (!o.fit_m || !o.fit_l) pb.SetManifold(shared.data(), new ceres::SubsetManifold(2, {o.fit_m ? 1 : 0}));
    pb.SetParameterLowerBound(shared.data(), 0, -2.0);
    pb.SetParameterUpperBound(shared.data(), 0, 2.0);
    pb.SetParameterLowerBound(shared.data(), 1, 0.0);
    pb.SetParameterUpperBound(shared.data(), 1, 5.0);
    solve(pb, true, o.cancel, static_cast<int>(o.threads == 0 ? std::thread::hardware_concurrency() : o.threads));
  }
  for (std::size_t j : kept) fits[j].shared = shared;

  // The Jacobian at the optimum, column by column of the free numbers.
  std::vector<Column> cols;
  for (std::size_t j : kept) {
    cols.push_back({fits[j].driver.data(), 0, "alpha", j, false});
    cols.push_back({fits[j].driver.data(), 1, "tau", j, false});
    if (o.fit_lag) cols.push_back({fits[j].driver.data(), 2, "actuator_lag", j, false});
    cols.push_back({fits[j].offsets.data(), 0, "initial position offset", j, true});
    cols.push_back({fits[j].offsets.data(), 1, "initial speed offset", j, true});
  }
  if (o.fit_m) cols.push_back({shared.data(), 0, "m", SIZE_MAX, false});
  if (o.fit_l) cols.push_back({shared.data(), 1, "l", SIZE_MAX, false});
  std::vector<ResidualGroup> groups;
  std::size_t rows = 0;
  for (std::size_t j : kept) groups.push_back({rows, ready[j].count}), rows += ready[j].count;
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols.size()));
  Eigen::VectorXd r(static_cast<Eigen::Index>(rows));
  for (std::size_t g = 0; g < kept.size(); ++g) {
    const Prepared& p = ready[kept[g]];
    const std::vector<double> x = replayed_positions(p, fits[kept[g]], o.fit_lag);
    for (std::size_t k = 0; k < p.count; ++k)
      r[static_cast<Eigen::Index>(groups[g].begin + k)] = x[k] - p.pair->follower_position[p.first + k];
  }
  parallel_for(cols.size(), o.threads, [&](std::size_t c) {
    Column col = cols[c];
    const double x = col.block[col.index];
    const double dx = 1e-6 * std::max(std::abs(x), col.nuisance ? 1e-2 : 1e-3);
    // Copies of the numbers for this column's thread: the blocks are shared.
    for (std::size_t g = 0; g < kept.size(); ++g) {
      const std::size_t j = kept[g];
      if (col.follower != SIZE_MAX && col.follower != j) continue;
      Numbers n = fits[j];
      double* mine = col.follower == SIZE_MAX ? n.shared.data() : (col.nuisance ? n.offsets.data() : n.driver.data());
      std::array<std::vector<double>, 2> side;
      for (int sgn = 0; sgn < 2; ++sgn) {
        mine[col.index] = x + (sgn ? dx : -dx);
        side[sgn] = replayed_positions(ready[j], n, o.fit_lag);
      }
      for (std::size_t k = 0; k < ready[j].count; ++k)
        J(static_cast<Eigen::Index>(groups[g].begin + k), static_cast<Eigen::Index>(c)) =
            (side[1][k] - side[0][k]) / (2 * dx);
    }
  });
  const Eigen::MatrixXd cov = batch_means_covariance(J, r, groups) +
                              leader_noise_covariance(J, ready, kept, fits, groups, o.fit_lag, o.threads);
  auto var = [&](std::size_t c) { return cov(static_cast<Eigen::Index>(c), static_cast<Eigen::Index>(c)); };

  for (std::size_t g = 0; g < kept.size(); ++g) {
    const std::size_t j = kept[g];
    const Numbers& n = fits[j];
    FollowerCalibration f;
    f.label = ready[j].pair->label;
    f.follower = ready[j].pair->follower;
    f.leader = ready[j].pair->leader;
    std::vector<std::size_t> mine;
    for (std::size_t c = 0; c < cols.size(); ++c) {
      if (cols[c].follower != j) continue;
      const Bounds& bj = bounds[j];
      const double x = cols[c].block[cols[c].index];
      if (cols[c].name == "alpha")
        f.alpha = estimate(x, var(c), bj.alpha_lo, bj.alpha_hi),
        check_estimate(f.warnings, "alpha", f.alpha, bj.alpha_lo, bj.alpha_hi);
      if (cols[c].name == "tau")
        f.tau = estimate(x, var(c), bj.tau_lo, bj.tau_hi),
        check_estimate(f.warnings, "tau", f.tau, bj.tau_lo, bj.tau_hi);
      if (cols[c].name == "actuator_lag")
        f.actuator_lag = estimate(x, var(c), bj.lag_lo, bj.lag_hi),
        check_estimate(f.warnings, "actuator_lag", *f.actuator_lag, bj.lag_lo, bj.lag_hi);
      if (!cols[c].nuisance) mine.push_back(c);
    }
    for (std::size_t c = 0; c < cols.size(); ++c)
      if (cols[c].follower == SIZE_MAX) mine.push_back(c);
    // The strongest correlation among the fitted numbers (the nuisance offsets aside).
    double strongest = 0;
    for (std::size_t a = 0; a < mine.size(); ++a)
      for (std::size_t b = a + 1; b < mine.size(); ++b) {
        const double rho = cov(static_cast<Eigen::Index>(mine[a]), static_cast<Eigen::Index>(mine[b])) /
                           std::sqrt(var(mine[a]) * var(mine[b]));
        if (!std::isfinite(rho)) continue;
        if (std::abs(rho) > std::abs(strongest)) {
          strongest = rho;
          f.correlation_note =
              cols[mine[a]].name + " ~ " + cols[mine[b]].name + ": r = " + format_brief(std::round(rho * 1000) / 1000);
        }
        if (std::abs(rho) > 0.95)
          f.warnings.push_back(cols[mine[a]].name + " and " + cols[mine[b]].name + " are strongly correlated (r = " +
                               format_brief(std::round(rho * 1000) / 1000) + "): the record barely tells them apart");
      }
    describe(f, ready[j], n, o);
    out.vehicles.push_back(std::move(f));
  }
  for (std::size_t c = 0; c < cols.size(); ++c) {
    if (cols[c].follower != SIZE_MAX) continue;
    const double lo = cols[c].index == 0 ? -2.0 : 0.0, hi = cols[c].index == 0 ? 2.0 : 5.0;
    const Estimate e = estimate(cols[c].block[cols[c].index], var(c), lo, hi);
    (cols[c].index == 0 ? out.m_fit : out.l_fit) = e;
    check_estimate(out.warnings, cols[c].name, e, lo, hi);
  }
  out.m = shared[0];
  out.l = shared[1];
  return out;
}

}  // namespace ccfm
