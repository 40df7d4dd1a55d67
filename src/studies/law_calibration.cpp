// calibrate --law: any law of the registry fitted to a follower, as GHR's fit
// is (calibration.cpp): a profile over tau with the law's keys fitted at each
// point, Ceres' bounded Levenberg-Marquardt over every number from the best
// one, intervals by the same sandwich covariance; then AIC and BIC, by which
// the laws are compared.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>

#include "ccfm/core/error.hpp"
#include "ccfm/core/parallel.hpp"
#include "ccfm/linear/law_linearisation.hpp"
#include "ccfm/studies/replay.hpp"
#include "studies/calibration_fit.hpp"

namespace ccfm::detail {

namespace {

// A law's keys as the fit sees them: where each starts, its bounds, and which are free.
struct KeySpace {
  std::vector<std::string> names, units;
  std::vector<double> start, lo, hi;
  std::vector<bool> free;
  std::size_t free_count() const { return static_cast<std::size_t>(std::count(free.begin(), free.end(), true)); }
};

// Bounds of a free key: its allowed range, narrowed to three decades either
// side of its start where the range is unbounded (Levenberg-Marquardt needs a
// box, and a fit outside it says so: check_estimate), nudged inside open ends.
std::pair<double, double> fit_bounds(double start, double lo, bool lo_open, double hi, bool hi_open) {
  const double mag = std::max(std::abs(start), 1e-3);
  double a = std::isfinite(lo) ? lo : start - 1e3 * mag, b = std::isfinite(hi) ? hi : start + 1e3 * mag;
  if (start > 0 && a <= 0) a = std::max(a, start * 1e-3);
  if (start > 0) b = std::min(b, start * 1e3);
  if (lo_open && a == lo) a = lo + 1e-9 * mag;
  if (hi_open && b == hi) b = hi - 1e-9 * mag;
  return {a, b};
}

KeySpace key_space(const OtherLaw& law) {
  KeySpace k;
  std::visit(
      [&](const auto& lf) {
        for (const auto& row : lf.law.parameters()) {
          const double start = std::isfinite(row.typical) ? row.typical : row.default_value.value_or(NAN);
          if (!std::isfinite(start))
            throw InputError("calibrate --law " + std::string(lf.law.kName) + ": the key " + std::string(row.key) +
                             " has neither a default nor a typical value to start from");
          const auto [a, b] = fit_bounds(start, row.lo, row.lo_open, row.hi, row.hi_open);
          k.names.emplace_back(row.key);
          k.units.emplace_back(row.unit);
          k.start.push_back(start);
          k.lo.push_back(a);
          k.hi.push_back(b);
          // Dimensionless exponents (IDM's delta) are held at their default, as the literature does.
          k.free.push_back(row.unit != "1");
        }
      },
      law);
  return k;
}

double equilibrium_at(const OtherLaw& law, const std::vector<double>& values, double speed) {
  return std::visit(
      [&](const auto& lf) {
        typename std::decay_t<decltype(lf)>::law_type::Params p{};
        const auto table = lf.law.parameters();
        for (std::size_t k = 0; k < table.size(); ++k) p.*(table[k].member) = values[k];
        const EquilibriumSpacing e = lf.law.equilibrium(p, speed);
        return e.kind == EquilibriumSpacing::Kind::Spacing ? e.spacing : std::numeric_limits<double>::quiet_NaN();
      },
      law);
}

// A start whose equilibrium at the observed mean speed is the observed mean
// spacing: the first free key with a unit of time, else of length, that can
// make it so (bisection over its bounds). Without one the typical values stand.
void match_equilibrium(const OtherLaw& law, KeySpace& k, const Prepared& p) {
  for (const char* unit : {"s", "m"}) {
    for (std::size_t i = 0; i < k.names.size(); ++i) {
      if (!k.free[i] || k.units[i] != unit) continue;
      std::vector<double> v = k.start;
      auto gap = [&](double x) {
        v[i] = x;
        return equilibrium_at(law, v, p.mean_speed) - p.mean_spacing;
      };
      double a = k.lo[i], b = k.hi[i];
      double ga = gap(a), gb = gap(b);
      if (!(std::isfinite(ga) && std::isfinite(gb)) || ga * gb > 0) continue;
      for (int it = 0; it < 200 && b - a > 1e-12 * std::max(1.0, std::abs(a)); ++it) {
        const double c = 0.5 * (a + b), gc = gap(c);
        if (!std::isfinite(gc)) break;
        (gc * ga <= 0 ? b : a) = c;
        if (gc * ga > 0) ga = gc;
      }
      k.start[i] = 0.5 * (a + b);
      return;
    }
  }
}

// The numbers of one fit: the free keys then tau (one block), and the initial state's offsets.
struct LawNumbers {
  std::vector<double> x;
  std::array<double, 2> offsets{};
};

struct LawProblem {
  const Prepared* p;
  const OtherLaw* law;
  const KeySpace* keys;
  std::vector<double> values(const double* x) const {
    std::vector<double> v = keys->start;
    std::size_t j = 0;
    for (std::size_t i = 0; i < v.size(); ++i)
      if (keys->free[i]) v[i] = x[j++];
    return v;
  }
  double tau(const double* x) const { return x[keys->free_count()]; }
  // The replayed positions at the window's samples (NaN from a breakdown on).
  std::vector<double> positions(const Prepared& on, const double* x, const double* offsets) const {
    std::vector<double> out(on.count, std::numeric_limits<double>::quiet_NaN());
    const double t = tau(x);
    if (!(t >= on.step)) return out;
    const Replay r =
        replay_follower(*on.pair, *law, values(x), t, {0.0, 0.0, on.start, on.step, offsets[0], offsets[1]});
    std::copy_n(r.position.begin(), std::min(r.position.size(), on.count), out.begin());
    return out;
  }
};

struct LawResidual {
  const LawProblem* problem;
  bool operator()(double const* const* par, double* res) const {
    const Prepared& p = *problem->p;
    const std::vector<double> x = problem->positions(p, par[0], par[1]);
    for (std::size_t k = 0; k < p.count; ++k) {
      if (std::isnan(x[k])) return false;
      res[k] = x[k] - p.pair->follower_position[p.first + k];
    }
    return true;
  }
};

template <ceres::NumericDiffMethodType Method>
ceres::CostFunction* law_cost(const LawProblem& problem, int size) {
  auto* f = new ceres::DynamicNumericDiffCostFunction<LawResidual, Method>(new LawResidual{&problem});
  f->AddParameterBlock(size);
  f->AddParameterBlock(2);
  f->SetNumResiduals(static_cast<int>(problem.p->count));
  return f;
}

void add_law(ceres::Problem& pb, const LawProblem& problem, LawNumbers& n, const std::vector<double>& lo,
             const std::vector<double>& hi, bool central) {
  const int size = static_cast<int>(n.x.size());
  pb.AddResidualBlock(central ? law_cost<ceres::CENTRAL>(problem, size) : law_cost<ceres::FORWARD>(problem, size),
                      nullptr, n.x.data(), n.offsets.data());
  for (int i = 0; i < size; ++i) {
    pb.SetParameterLowerBound(n.x.data(), i, lo[static_cast<std::size_t>(i)]);
    pb.SetParameterUpperBound(n.x.data(), i, hi[static_cast<std::size_t>(i)]);
  }
}

}  // namespace

void information_criteria(LawCalibration& c, std::size_t samples) {
  const double n = static_cast<double>(std::max<std::size_t>(samples, 1));
  const double k = static_cast<double>(c.fitted_numbers);
  const double rss_over_n = std::max(c.rmse_spacing_m * c.rmse_spacing_m, 1e-300);
  c.aic = n * std::log(rss_over_n) + 2.0 * k;
  c.bic = n * std::log(rss_over_n) + k * std::log(n);
}

std::optional<LawCalibration> fit_law(const Prepared& p, const OtherLaw& law, const CalibrationOptions& o) {
  KeySpace keys = key_space(law);
  match_equilibrium(law, keys, p);
  const std::size_t F = keys.free_count();
  std::vector<double> lo, hi;
  for (std::size_t i = 0; i < keys.names.size(); ++i)
    if (keys.free[i]) lo.push_back(keys.lo[i]), hi.push_back(keys.hi[i]);
  const double tau_lo = std::max(o.tau_min, p.step), tau_hi = o.tau_max;
  lo.push_back(tau_lo), hi.push_back(tau_hi);
  const LawProblem problem{&p, &law, &keys};

  LawNumbers n;
  for (std::size_t i = 0; i < keys.names.size(); ++i)
    if (keys.free[i]) n.x.push_back(keys.start[i]);
  n.x.push_back(tau_lo);
  const std::vector<double> start = n.x;
  LawNumbers best;
  double best_cost = std::numeric_limits<double>::infinity();
  const int points = std::max(2, static_cast<int>(std::ceil((tau_hi - tau_lo) / kProfileSpacing)) + 1);
  for (int g = 0; g < points; ++g) {
    // Every point from the start: with several keys a previous point's drift
    // along a poorly identified direction (IDM's v0) would carry into the next.
    n.x = start;
    n.x[F] = tau_lo + (tau_hi - tau_lo) * g / (points - 1);
    n.offsets = {0.0, 0.0};
    ceres::Problem pb;
    add_law(pb, problem, n, lo, hi, false);
    pb.SetManifold(n.x.data(), new ceres::SubsetManifold(static_cast<int>(F + 1), {static_cast<int>(F)}));
    pb.SetParameterBlockConstant(n.offsets.data());
    if (cancelled(o)) return std::nullopt;
    const double cost = solve(pb, false, o.cancel);
    if (cost < best_cost) best_cost = cost, best = n;
  }
  if (!std::isfinite(best_cost)) return std::nullopt;
  {
    ceres::Problem pb;
    add_law(pb, problem, best, lo, hi, true);
    solve(pb, true, o.cancel);
  }
  if (cancelled(o)) return std::nullopt;

  // The Jacobian at the optimum by central differences: the free keys, tau, the two offsets.
  const auto rows = static_cast<Eigen::Index>(p.count);
  const std::size_t cols = F + 3;
  Eigen::MatrixXd J(rows, static_cast<Eigen::Index>(cols));
  Eigen::VectorXd r(rows);
  const std::vector<double> at = problem.positions(p, best.x.data(), best.offsets.data());
  for (std::size_t k = 0; k < p.count; ++k) {
    if (std::isnan(at[k])) return std::nullopt;
    r[static_cast<Eigen::Index>(k)] = at[k] - p.pair->follower_position[p.first + k];
  }
  parallel_for(cols, o.threads, [&](std::size_t c) {
    LawNumbers m = best;
    const bool nuisance = c > F;
    double& v = nuisance ? m.offsets[c - F - 1] : m.x[c];
    const double x = v, dx = 1e-6 * std::max(std::abs(x), nuisance ? 1e-2 : 1e-3);
    v = x + dx;
    const std::vector<double> up = problem.positions(p, m.x.data(), m.offsets.data());
    v = x - dx;
    const std::vector<double> down = problem.positions(p, m.x.data(), m.offsets.data());
    for (std::size_t k = 0; k < p.count; ++k)
      J(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(c)) = (up[k] - down[k]) / (2 * dx);
  });
  const std::vector<ResidualGroup> groups{{0, p.count}};
  const ReplayAt replay = [&](std::size_t, const Prepared& on) {
    return problem.positions(on, best.x.data(), best.offsets.data());
  };
  const Eigen::MatrixXd cov =
      batch_means_covariance(J, r, groups) + leader_noise_covariance(J, {&p}, groups, replay, o.threads);

  LawCalibration out;
  out.law = law_name(law);
  std::size_t j = 0;
  for (std::size_t i = 0; i < keys.names.size(); ++i) {
    if (!keys.free[i]) {
      out.fixed.emplace_back(keys.names[i], keys.start[i]);
      continue;
    }
    out.keys.push_back(keys.names[i]);
    out.values.push_back(
        estimate(best.x[j], cov(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(j)), lo[j], hi[j]));
    check_estimate(out.warnings, keys.names[i], out.values.back(), lo[j], hi[j]);
    ++j;
  }
  out.keys.emplace_back("tau");
  out.values.push_back(
      estimate(best.x[F], cov(static_cast<Eigen::Index>(F), static_cast<Eigen::Index>(F)), tau_lo, tau_hi));
  check_estimate(out.warnings, "tau", out.values.back(), tau_lo, tau_hi);
  out.correlation_note = correlation_warnings(cov, out.keys, out.warnings);
  out.fitted_numbers = cols;

  const std::vector<double> values = problem.values(best.x.data());
  const Replay rep =
      replay_follower(*p.pair, law, values, best.x[F], {0.0, 0.0, p.start, p.step, best.offsets[0], best.offsets[1]});
  describe_fit(out, p, rep);
  information_criteria(out, p.count);
  if (out.rmse_spacing_m > std::max(3.0 * p.noise, 1e-3) && out.residual_autocorrelation > 0.5)
    out.warnings.push_back(
        "residuals are not noise-like: spacing RMSE " + format_brief(out.rmse_spacing_m) +
        " m against position noise ~" + format_brief(p.noise) + " m, lag-1 autocorrelation " +
        format_brief(std::round(out.residual_autocorrelation * 1000) / 1000) +
        ": the law may be missing dynamics (an actuator lag), the car may follow another law, or the leader is "
        "misidentified");

  // The fitted law's verdicts at the observed mean speed, at its own equilibrium spacing there.
  std::visit(
      [&](const auto& lf) {
        typename std::decay_t<decltype(lf)>::law_type::Params q{};
        const auto table = lf.law.parameters();
        for (std::size_t k = 0; k < table.size(); ++k) q.*(table[k].member) = values[k];
        const EquilibriumSpacing e = lf.law.equilibrium(q, p.mean_speed);
        if (e.kind != EquilibriumSpacing::Kind::Spacing) {
          out.regime_basis = "the fitted law has no equilibrium at the observed mean speed: no verdicts";
          return;
        }
        out.equilibrium_spacing_m = e.spacing;
        const LoopAnalysis a = analyze_loop(follower_loop(lf.law, q, e.spacing, p.mean_speed, best.x[F], 0.0));
        out.locally_stable = a.locally_stable;
        out.non_oscillatory = a.non_oscillatory;
        out.string_stable = a.string_stable;
        out.regime_basis = "the fitted law linearised at the observed mean speed and its own equilibrium spacing there";
      },
      law);
  return out;
}

}  // namespace ccfm::detail
