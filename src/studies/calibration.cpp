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
#include <thread>

#include <ceres/ceres.h>
#include <Eigen/Dense>

#include "ccfm/core/error.hpp"
#include "ccfm/linear/linear.hpp"
#include "ccfm/model/laws/ghr.hpp"
#include "ccfm/model/platoon.hpp"
#include "ccfm/studies/replay.hpp"
#include "studies/calibration_fit.hpp"

namespace ccfm {

namespace {
using namespace detail;

// The names joined by `sep`, `skip` left out.
std::string join(const std::vector<std::string>& names, const std::string& sep, const std::string& skip) {
  std::string out;
  for (const auto& n : names)
    if (n != skip) out += (out.empty() ? "" : sep) + n;
  return out;
}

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

// alpha within four decades of its start, and within the law's own range (GHR's
// parameter table, as every other law's calibration takes it).
Bounds bounds_for(const Prepared& p, const CalibrationOptions& o) {
  const auto table = laws::Ghr::parameters();
  const auto alpha = *std::find_if(table.begin(), table.end(), [](const auto& q) { return q.key == "alpha"; });
  return {std::max(alpha.lo, p.alpha0 * 1e-4),
          std::min(alpha.hi, p.alpha0 * 1e4),
          std::max(o.tau_min, p.step),
          o.tau_max,
          p.step,
          o.lag_max};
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

struct Column {
  double* block;
  int index;
  std::string name;
  std::size_t follower;  // SIZE_MAX for the shared numbers
  bool nuisance;
};

// What a smooth misfit points to: an unfitted actuator lag, or, once one was
// fitted and did not remove it, something the law has no term for.
std::string misfit_hint(bool lag_fitted) {
  if (!lag_fitted)
    return "the model may be missing dynamics (an actuator lag? --fit alpha,tau,actuator_lag) or the leader is "
           "misidentified";
  return "a fitted actuator lag did not remove them: the car may follow another law (a spacing policy, as an "
         "ACC's constant time headway: this law has none), or the driver changed, or the leader is misidentified";
}

// The fit window and what the record says over it.
void describe_window(FollowerCalibration& f, const Prepared& p) {
  f.fit_start_s = p.pair->time[p.first];
  f.fit_end_s = p.pair->time.back();
  f.samples = p.count;
  f.mean_speed_mps = p.mean_speed;
  f.mean_spacing_m = p.mean_spacing;
  f.measurement_noise_m = p.noise;
}

void describe(FollowerCalibration& f, const Prepared& p, const Numbers& n, const CalibrationOptions& o) {
  const ReplaySettings s{n.shared[0], n.shared[1], p.start, p.step, n.offsets[0], n.offsets[1]};
  const Replay r = replay_follower(*p.pair, {n.driver[0], n.driver[1], o.fit_lag ? n.driver[2] : 0.0}, s);
  const ObservedPair& q = *p.pair;
  ResidualSummary sum = summarize(p, r);
  f.time = std::move(sum.time);
  f.observed_spacing = std::move(sum.observed_spacing);
  f.fitted_spacing = std::move(sum.fitted_spacing);
  f.observed_speed = std::move(sum.observed_speed);
  f.fitted_speed = std::move(sum.fitted_speed);
  f.rmse_spacing_m = sum.rmse_spacing_m;
  f.rmse_speed_mps = sum.rmse_speed_mps;
  f.residual_autocorrelation = sum.residual_autocorrelation;
  describe_window(f, p);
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

void CalibrationOptions::set_laws(const std::vector<std::string>& names) {
  laws.clear();
  const std::vector<std::string> known = law_names();
  for (const auto& n : names) {
    if (n == "custom")
      throw InputError(
          "law: \"custom\" cannot be calibrated from the command line (its expression is a "
          "scenario's); the built-in laws are " +
          join(known, ", ", "custom"));
    if (std::find(known.begin(), known.end(), n) == known.end())
      throw InputError("law: unknown law \"" + echo(n) + "\" (known: " + join(known, ", ", "custom") + ")");
    if (std::find(laws.begin(), laws.end(), n) != laws.end()) throw InputError("law: \"" + n + "\" is named twice");
    if (n != "ghr" && (fit_lag || fit_m || fit_l))
      throw InputError("law: " + n +
                       " is fitted in its own keys and tau; --fit actuator_lag, m and l are GHR's: "
                       "with another law named, fit alpha,tau");
    laws.push_back(n);
  }
  if (laws.empty()) throw InputError("law: name at least one law (e.g. ghr,idm,acc)");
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
  // Each other law compared: a fit as GHR's, its forward differences over its keys and tau.
  double law_factor = 0;
  for (const auto& name : o.laws)
    if (auto law = other_law_named(name))
      law_factor +=
          std::visit([](const auto& lf) { return 0.5 * (static_cast<double>(lf.law.parameters().size()) + 1); }, *law);
  const bool ghr = o.laws.empty() || std::find(o.laws.begin(), o.laws.end(), "ghr") != o.laws.end();
  e.cpu_seconds *= (ghr ? 1.0 : 0.0) + law_factor;
  e.runs = static_cast<double>(pairs.size());
  // The shared fit of m or l solves every pair together, on the workers.
  if (o.fit_m || o.fit_l) e.cpu_seconds += rows * 2e-4 * (o.fit_lag ? 2.0 : 1.0);
  // The Jacobian of the intervals, dense: every row by every free number.
  e.kept_bytes = rows * cols * 8.0 + rows * 48.0;
  return e;
}

namespace {
// GHR's fit of every ready pair into out: the profile and fit per follower,
// the shared m, l, and the intervals.
void fit_ghr(const std::vector<Prepared>& ready, const CalibrationOptions& o, CalibrationResult& out,
             const Progress& progress) {
  std::vector<Numbers> fits(ready.size());
  parallel_for(
      ready.size(), o.threads, [&](std::size_t j) { fits[j] = fit_one(ready[j], o); }, progress);
  if (cancelled(o)) return;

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
  if (kept.empty()) return;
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
  std::vector<const Prepared*> kept_ready;
  for (std::size_t j : kept) kept_ready.push_back(&ready[j]);
  const ReplayAt replay_kept = [&](std::size_t g, const Prepared& p) {
    return replayed_positions(p, fits[kept[g]], o.fit_lag);
  };
  const Eigen::MatrixXd cov =
      batch_means_covariance(J, r, groups) + leader_noise_covariance(J, kept_ready, groups, replay_kept, o.threads);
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
    std::vector<std::string> names;
    for (std::size_t c : mine) names.push_back(cols[c].name);
    f.correlation_note = correlation_warnings(cov, mine, names, f.warnings);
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
}

// GHR's fit of f as one of the laws compared.
LawCalibration ghr_as_law(const FollowerCalibration& f, const CalibrationResult& r) {
  LawCalibration c;
  c.law = "ghr";
  c.keys = {"alpha"};
  c.values = {f.alpha};
  if (f.actuator_lag) c.keys.emplace_back("actuator_lag"), c.values.push_back(*f.actuator_lag);
  c.keys.emplace_back("tau");
  c.values.push_back(f.tau);
  c.fixed = {{"m", r.m}, {"l", r.l}};
  c.rmse_spacing_m = f.rmse_spacing_m;
  c.rmse_speed_mps = f.rmse_speed_mps;
  double so = 0;
  for (double s : f.observed_spacing) so += s * s;
  const double rms = std::sqrt(so / static_cast<double>(std::max<std::size_t>(1, f.observed_spacing.size())));
  c.nrmse_spacing = rms > 0 ? f.rmse_spacing_m / rms : 0.0;
  c.residual_autocorrelation = f.residual_autocorrelation;
  c.fitted_numbers = c.keys.size() + 2;  // and the two offsets of the initial state
  information_criteria(c, f.samples);
  c.locally_stable = f.locally_stable;
  c.non_oscillatory = f.non_oscillatory;
  c.string_stable = f.string_stable;
  c.equilibrium_spacing_m = f.mean_spacing_m;
  c.regime_basis = "the linear analysis at the follower's observed mean speed and spacing, taken as an equilibrium";
  c.warnings = f.warnings;
  c.fitted_spacing = f.fitted_spacing;
  c.fitted_speed = f.fitted_speed;
  return c;
}

// A follower's record over its fit window, for a follower GHR did not fit.
FollowerCalibration observed_only(const Prepared& p) {
  const ObservedPair& q = *p.pair;
  FollowerCalibration f;
  f.label = q.label;
  f.follower = q.follower;
  f.leader = q.leader;
  describe_window(f, p);
  for (std::size_t i = p.first; i < q.time.size(); ++i) {
    f.time.push_back(q.time[i]);
    f.observed_spacing.push_back(q.leader_position[i] - q.follower_position[i]);
    f.observed_speed.push_back(q.follower_speed[i]);
  }
  for (const auto& note : q.notes) f.warnings.push_back(note);
  return f;
}

// calibrate --law: every other law fitted to every ready pair, beside GHR's
// fits when it is among the laws; each follower's best law by BIC.
void compare_laws(const std::vector<Prepared>& ready, const CalibrationOptions& o, CalibrationResult& out, bool ghr,
                  const Progress& progress) {
  std::vector<OtherLaw> others;
  for (const auto& name : o.laws)
    if (name != "ghr") others.push_back(*other_law_named(name));
  const std::size_t L = others.size();
  std::vector<std::optional<LawCalibration>> fits(ready.size() * L);
  CalibrationOptions inner = o;
  inner.threads = 1;  // the pairs and laws run in parallel; each fit's own loops do not
  parallel_for(
      fits.size(), o.threads, [&](std::size_t k) { fits[k] = fit_law(ready[k / L], others[k % L], inner); }, progress);
  if (cancelled(o)) return;
  std::vector<FollowerCalibration> merged;
  for (std::size_t j = 0; j < ready.size(); ++j) {
    const std::string& label = ready[j].pair->label;
    auto made = std::find_if(out.vehicles.begin(), out.vehicles.end(),
                             [&](const FollowerCalibration& f) { return f.label == label; });
    FollowerCalibration f = made != out.vehicles.end() ? std::move(*made) : observed_only(ready[j]);
    if (made != out.vehicles.end()) f.laws.push_back(ghr_as_law(f, out));
    for (std::size_t k = 0; k < L; ++k)
      if (fits[j * L + k]) f.laws.push_back(std::move(*fits[j * L + k]));
    if (f.laws.empty()) {
      if (!ghr) out.skipped.push_back({label, "the replay broke down at every tau tried, under every law"});
      continue;
    }
    if (ghr && made == out.vehicles.end()) {
      // GHR could not fit it (its reason is among the skipped), the other laws could.
      for (auto s = out.skipped.begin(); s != out.skipped.end(); ++s)
        if (s->label == label) {
          f.warnings.push_back("ghr: " + s->reason);
          out.skipped.erase(s);
          break;
        }
    }
    f.best_law =
        std::min_element(f.laws.begin(), f.laws.end(), [](const auto& a, const auto& b) { return a.bic < b.bic; })->law;
    merged.push_back(std::move(f));
  }
  out.vehicles = std::move(merged);
}
}  // namespace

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
  const bool ghr = o.laws.empty() || std::find(o.laws.begin(), o.laws.end(), "ghr") != o.laws.end();
  if (ghr) fit_ghr(ready, o, out, progress);
  if (!o.laws.empty() && !cancelled(o)) compare_laws(ready, o, out, ghr, progress);
  return out;
}

}  // namespace ccfm
