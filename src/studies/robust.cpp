#include "ccfm/studies/robust.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "ccfm/core/error.hpp"
#include "ccfm/core/ranges.hpp"
#include "ccfm/linear/delay_loop.hpp"
#include "ccfm/model/laws/ghr.hpp"
#include "ccfm/nonlinear/operating_range.hpp"
#include "ccfm/sim/equilibrium.hpp"
#include "ccfm/sim/metrics.hpp"
#include "ccfm/sim/resources.hpp"
#include "ccfm/sim/simulate.hpp"
#include "studies/robust_internal.hpp"

namespace ccfm {

namespace {
using Field = UncertainParameter::Field;

// One platoon's numbers (nominal, or with a sample's draws in place).
struct Numbers {
  std::vector<double> alpha, tau, b, lag;  // per follower, 0-based
  double U = 0, m = 0, l = 0, kappa = 1;
  // m = 0 behind a run that leaves its equilibrium: each follower's speed change
  // from its start to the worst (lowest) speed, and its start headway's offset from
  // b. The gain is then at the spacing the invariant gives there, from the
  // sample's own alpha and b (operating_range.hpp); empty otherwise.
  std::vector<double> dv, dh;
  double gain(std::size_t i) const {
    if (!dv.empty() && m == 0.0) {
      const auto h = settled_spacing(l, kappa * alpha[i], InvariantStart{b[i] + dh[i], 0.0}, dv[i]);
      return h ? kappa * laws::ghr_beta_star(alpha[i], m, l, U, *h) : kInf;  // no equilibrium there: fails everything
    }
    return kappa * laws::ghr_beta_star(alpha[i], m, l, U, b[i]);
  }
  double& at(const UncertainParameter& p) {
    switch (p.field) {
      case Field::Alpha: return alpha[p.vehicle - 1];
      case Field::Tau: return tau[p.vehicle - 1];
      case Field::Headway: return b[p.vehicle - 1];
      case Field::ActuatorLag: return lag[p.vehicle - 1];
      case Field::LeaderSpeed: return U;
      case Field::M: return m;
      case Field::L: return l;
      case Field::RoadLength:
      case Field::LawKey: break;  // the sampled route's only
    }
    return U;
  }
};

Numbers nominal(const StudyCase& s) {
  Numbers n;
  for (const Vehicle& v : s.platoon.followers()) {
    n.alpha.push_back(v.alpha);
    n.tau.push_back(v.tau);
    n.b.push_back(v.headway);
    n.lag.push_back(v.actuator_lag);
  }
  n.U = s.leader.final_speed();
  n.m = s.platoon.m();
  n.l = s.platoon.l();
  n.kappa = s.platoon.kappa();
  if (leaves_equilibrium(s)) {
    const double lo = s.leader.speed_range().first;
    const std::vector<InvariantStart> starts = invariant_starts(s);
    for (std::size_t i = 0; i < starts.size(); ++i) {
      n.dv.push_back(lo - starts[i].speed);
      n.dh.push_back(starts[i].delayed_headway - n.b[i]);
    }
  }
  return n;
}

// Follower i's three failures: [not locally stable, oscillatory, string unstable].
std::array<bool, 3> vehicle_fails(const Numbers& n, std::size_t i) {
  const double g = n.gain(i);
  const Regime r = n.lag[i] == 0.0 ? classify(g * n.tau[i]) : classify(DelayLoop{g, n.tau[i], n.lag[i]});
  return {r >= Regime::HopfBoundary, r != Regime::NonOscillatory, r >= Regime::OscillatoryStringUnstable};
}

// The gain above which criterion c fails for a loop (tau, T): the regime thresholds.
double threshold_gain(Criterion c, double tau, double T) {
  if (tau == 0.0 && T == 0.0) return kInf;
  switch (c) {
    case Criterion::LocallyStable: return tau == 0.0 ? kInf : critical_gain(tau, T);
    case Criterion::NonOscillatory: return non_oscillatory_gain(tau, T);
    case Criterion::StringStable: return string_stable_gain(tau, T);
  }
  return kInf;
}

struct Range {
  double lo, hi;
};

// min over the (tau, T) box of threshold_gain, and where. Without lag the
// thresholds are c / tau: exact at tau = hi. With lag: a 9 x 9 grid refined
// twice around its best point (tested against a 200 x 200 brute force).
std::pair<double, std::array<double, 2>> min_threshold(Criterion c, Range tau, Range T, bool& exact) {
  if (T.hi == 0.0) return {threshold_gain(c, tau.hi, 0.0), {tau.hi, 0.0}};
  exact = exact && tau.lo == tau.hi && T.lo == T.hi;
  double best = kInf;
  std::array<double, 2> at{tau.hi, T.hi};
  Range a = tau, b = T;
  for (int round = 0; round < 3; ++round) {
    const int n = 9;
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < n; ++k) {
        const double t = a.lo + (a.hi - a.lo) * i / (n - 1), L = b.lo + (b.hi - b.lo) * k / (n - 1);
        const double g = threshold_gain(c, t, L);
        if (g < best) best = g, at = {t, L};
      }
    const double da = (a.hi - a.lo) / (n - 1), db = (b.hi - b.lo) / (n - 1);
    a = {std::max(tau.lo, at[0] - da), std::min(tau.hi, at[0] + da)};
    b = {std::max(T.lo, at[1] - db), std::min(T.hi, at[1] + db)};
  }
  return {best, at};
}

WorstCase worst_case(const StudyCase& s) {
  const std::size_t N = s.platoon.size();
  const Numbers nom = nominal(s);
  // Each number's range: its own when uncertain, else the nominal value.
  std::vector<Range> A(N), Tau(N), B(N), Lag(N);
  for (std::size_t i = 0; i < N; ++i)
    A[i] = {nom.alpha[i], nom.alpha[i]}, Tau[i] = {nom.tau[i], nom.tau[i]}, B[i] = {nom.b[i], nom.b[i]},
    Lag[i] = {nom.lag[i], nom.lag[i]};
  Range U{nom.U, nom.U}, M{nom.m, nom.m}, L{nom.l, nom.l};
  for (const auto& p : s.uncertain) {
    const Range r{p.value.lower(), p.value.upper()};
    switch (p.field) {
      case Field::Alpha: A[p.vehicle - 1] = r; break;
      case Field::Tau: Tau[p.vehicle - 1] = r; break;
      case Field::Headway: B[p.vehicle - 1] = r; break;
      case Field::ActuatorLag: Lag[p.vehicle - 1] = r; break;
      case Field::LeaderSpeed: U = r; break;
      case Field::M: M = r; break;
      case Field::L: L = r; break;
      case Field::RoadLength:
      case Field::LawKey: break;  // the sampled route's only
    }
  }
  WorstCase w;
  for (double& x : w.margin) x = kInf;
  double weakest = kInf;
  for (std::size_t i = 0; i < N; ++i) {
    // g = kappa alpha U^m b^-l: increasing in alpha; log(U^m b^-l) = m ln U - l ln b is
    // bilinear in (m, ln U) and (l, ln b), so its maximum over the box is at a corner.
    double gmax = 0, worst_alpha = A[i].hi;
    std::array<double, 4> corner{};
    if (!nom.dv.empty() && M.lo == 0.0 && M.hi == 0.0) {
      // At the spacing the invariant gives, g = kappa alpha / h(alpha, b)^l is not
      // monotone in alpha (a small alpha lets the spacing close): a 257-point grid
      // over alpha's range, b and l at their ends (h grows with b).
      Numbers n = nom;
      const int K = A[i].lo == A[i].hi ? 1 : 257;
      w.exact = w.exact && K == 1;
      for (int k = 0; k < K; ++k) {
        n.alpha[i] = K == 1 ? A[i].hi : A[i].lo + (A[i].hi - A[i].lo) * k / (K - 1);
        for (double b : {B[i].lo, B[i].hi})
          for (double l : {L.lo, L.hi}) {
            n.b[i] = b, n.l = l;
            const double g = n.gain(i);
            if (g > gmax) gmax = g, corner = {nom.U, 0.0, b, l}, worst_alpha = n.alpha[i];
          }
      }
    } else {
      for (double u : {U.lo, U.hi})
        for (double m : {M.lo, M.hi})
          for (double b : {B[i].lo, B[i].hi})
            for (double l : {L.lo, L.hi}) {
              const double g = s.platoon.kappa() * laws::ghr_beta_star(A[i].hi, m, l, u, b);
              if (g > gmax) gmax = g, corner = {u, m, b, l};
            }
    }
    w.beta_tau_max = std::max(w.beta_tau_max, gmax * Tau[i].hi);
    double stable_margin = kInf;
    std::array<double, 2> stable_at{Tau[i].hi, Lag[i].hi};
    for (Criterion c : kCriteria) {
      const auto [gt, at] = min_threshold(c, Tau[i], Lag[i], w.exact);
      const double margin = gt / gmax;
      double& wm = w.margin[static_cast<int>(c)];
      wm = std::min(wm, margin);
      if (c == Criterion::LocallyStable) stable_margin = margin, stable_at = at;
    }
    if (stable_margin < weakest || w.critical_vehicle == 0) {
      weakest = stable_margin;
      w.critical_vehicle = i + 1;
      w.parameters = {
          {"alpha", worst_alpha}, {"tau", stable_at[0]}, {"headway", corner[2]}, {"actuator_lag", stable_at[1]},
          {"speed", corner[0]},   {"m", corner[1]},      {"l", corner[3]}};
    }
  }
  // Boundaries as classify() draws them: stable strictly below g_cr, the others up to their threshold.
  w.locally_stable = w.margin[0] > 1.0 * (1 + kBoundaryTolerance);
  w.non_oscillatory = w.margin[1] >= 1.0 / (1 + kBoundaryTolerance);
  w.string_stable = w.margin[2] >= 1.0 / (1 + kBoundaryTolerance);
  return w;
}

// The leader's and the tail's largest speed deviation from the final speed U.
class SpeedDeviation : public BlockObserver {
 public:
  SpeedDeviation(std::size_t tail, double U) : tail_(tail), U_(U) {}
  void start(const StepData& s) override { step(s); }
  void step(const StepData& s) override {
    lead_ = std::max(lead_, std::abs(s.u1[0] - U_));
    tail_dev_ = std::max(tail_dev_, std::abs(s.u1[tail_] - U_));
  }
  // Under the block protocol: each block's peaks, kept once it commits.
  void begin_block(const BlockInfo& b) override {
    steps_ = b.steps;
    block_lead_ = block_tail_ = 0.0;
  }
  void vehicle_block(const VehicleBlock& v) override {
    if (v.vehicle != 0 && v.vehicle != tail_) return;
    double& peak = v.vehicle == 0 ? block_lead_ : block_tail_;
    for (std::size_t k = 1; k <= steps_; ++k) peak = std::max(peak, std::abs(v.u[k] - U_));
  }
  void commit_block() override {
    lead_ = std::max(lead_, block_lead_);
    tail_dev_ = std::max(tail_dev_, block_tail_);
  }
  double amplification() const { return lead_ > 0 ? tail_dev_ / lead_ : std::numeric_limits<double>::quiet_NaN(); }

 private:
  std::size_t tail_;
  double U_, lead_ = 0, tail_dev_ = 0;
  std::size_t steps_ = 0;
  double block_lead_ = 0, block_tail_ = 0;
};

Quantiles quantiles_of(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  Quantiles q;
  if (v.empty()) {
    q.p05 = q.p50 = q.p95 = std::numeric_limits<double>::quiet_NaN();
    return q;
  }
  std::sort(v.begin(), v.end());
  // The empirical quantile with linear interpolation (type 7, numpy's default).
  auto at = [&](double p) {
    const double h = (static_cast<double>(v.size()) - 1) * p;
    const auto k = static_cast<std::size_t>(std::floor(h));
    return k + 1 < v.size() ? v[k] + (h - static_cast<double>(k)) * (v[k + 1] - v[k]) : v[k];
  };
  return {at(0.05), at(0.5), at(0.95)};
}
// An estimator's value and standard error as reported: the index clipped to [0, 1],
// where indices lie, and informative when the error is at most 0.1 and the value
// within two errors of [0, 1] (else it is noise, or the estimator's bias).
SobolIndex sobol_index(double estimate, double se) {
  return {std::clamp(estimate, 0.0, 1.0), se, estimate, se <= 0.1 && estimate >= -2 * se && estimate <= 1 + 2 * se};
}

}  // namespace

namespace detail {
// Whether a drawn value is one the model accepts.
bool acceptable(const UncertainParameter& p, double x) {
  try {
    require_valid(p, x);
  } catch (const ValidationError&) {
    return false;
  }
  return true;
}

double draw(const UncertainParameter& p, std::uint64_t seed, std::size_t j, std::size_t param, int stream) {
  for (std::uint64_t attempt = 0;; ++attempt) {
    const std::uint64_t key = (static_cast<std::uint64_t>(stream) << 62) ^ (attempt << 40) ^ param;
    const double x = p.value.quantile(uniform_draw(seed, j, key));
    if (p.value.bounded() || acceptable(p, x) || attempt > 1000) return x;
  }
}

// The first-order index Var(E[y | x]) / Var(y) from the samples alone (Plischke,
// Borgonovo and Smith 2013, "Global sensitivity measures from given data", Eur.
// J. Oper. Res. 226): the samples sorted by x and cut into M equal-count bins,
// the between-bin variance of y's bin means over y's variance, less what the bin
// means' own noise adds to it, (sum_m s_m^2 - Var(y)) / (S Var(y)) with s_m^2 the
// variance within bin m ((M - 1) / S when y does not depend on x; nearly 0 when y is
// a step in x). Its standard error by the delta
// method, bin m holding n_m samples with mean offset d_m and within-bin variance
// s_m^2: sqrt(sum_m 4 n_m d_m^2 s_m^2 + 2 s_m^4) / (S Var(y)) (the bin means' noise
// through the square; with no dependence it is sqrt(2 M) / S). M = cbrt(S), at
// least 2: bins wide enough to average, narrow enough to follow E[y | x].
SobolIndex given_data_index(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t S = x.size();
  double mean = 0;
  for (double v : y) mean += v;
  mean /= static_cast<double>(S);
  double var = 0;
  for (double v : y) var += (v - mean) * (v - mean);
  var /= static_cast<double>(S);
  if (S < 4 || var <= 0) return {};  // y never or always the same: nothing to apportion
  std::vector<std::size_t> order(S);
  for (std::size_t j = 0; j < S; ++j) order[j] = j;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return x[a] < x[b]; });
  const auto M = std::max<std::size_t>(2, static_cast<std::size_t>(std::cbrt(static_cast<double>(S))));
  double between = 0, noise = 0, within = 0;
  for (std::size_t m = 0; m < M; ++m) {
    const std::size_t lo = S * m / M, hi = S * (m + 1) / M;
    double sum = 0, sum2 = 0;
    for (std::size_t k = lo; k < hi; ++k) sum += y[order[k]], sum2 += y[order[k]] * y[order[k]];
    const double n = static_cast<double>(hi - lo), bin_mean = sum / n, d = bin_mean - mean;
    const double s2 = std::max(0.0, sum2 / n - bin_mean * bin_mean);
    between += n * d * d;
    within += s2;
    noise += 4 * n * d * d * s2 + 2 * s2 * s2;
  }
  const double n = static_cast<double>(S);
  return sobol_index((between - (within - var)) / (n * var), std::sqrt(noise) / (n * var));
}
}  // namespace detail

std::string to_string(Criterion c) {
  switch (c) {
    case Criterion::LocallyStable: return "locally_stable";
    case Criterion::NonOscillatory: return "non_oscillatory";
    case Criterion::StringStable: return "string_stable";
  }
  return "?";
}

Probability wilson_interval(std::size_t k, std::size_t n) {
  Probability p;
  p.failures = k;
  p.samples = n;
  if (n == 0) return p;
  const double z = 1.959963984540054, nn = static_cast<double>(n), ph = static_cast<double>(k) / nn;
  const double den = 1 + z * z / nn, centre = (ph + z * z / (2 * nn)) / den;
  const double half = z * std::sqrt(ph * (1 - ph) / nn + z * z / (4 * nn * nn)) / den;
  p.estimate = ph;
  // The interval holds the estimate (at k = 0 or n its end is the estimate, up to rounding).
  p.ci_low = std::min(ph, std::max(0.0, centre - half));
  p.ci_high = std::max(ph, std::min(1.0, centre + half));
  return p;
}

StudyEstimate estimate_robust(const StudyCase& s, const RobustOptions& opt) {
  const double N = static_cast<double>(s.platoon.size()), S = static_cast<double>(opt.samples),
               P = static_cast<double>(s.uncertain.size());
  double platoon_params = 0;
  for (const auto& p : s.uncertain) platoon_params += p.vehicle == 0;
  const unsigned workers = study_workers(opt.threads);
  StudyEstimate e = estimate_platoon_report(s.platoon.size());
  e.workers = workers;
  // The report's per-parameter sensitivities (three criteria, an index and its error each).
  e.kept_bytes += 1000 * P;
  // A follower's three verdicts cost about 0.3 us (closed forms): a sample
  // judges the platoon under A and B, each follower's own parameters once
  // more, and the whole platoon again for each platoon-wide parameter.
  e.cpu_seconds = S * 3e-7 * (2 * N + (P - platoon_params) + platoon_params * N);
  if (s.platoon.other_law() || s.road.ring() || opt.sampled) {
    // The sampled route judges each draw (and up to 2^8 corners) once, by a
    // spectrum: 5e-4 s per follower's loop, a ring's closed loop ~6e-6 N^3 s (a
    // heterogeneous 22-car ring: 65 ms).
    const double judgements = S + (P <= 8 ? std::pow(2.0, P) : 0.0);
    e.cpu_seconds = judgements * (s.road.ring() ? std::max(1e-4, 6e-6 * N * N * N) : 5e-4 * N);
  }
  // Kept per sample: the draws of A and B (P doubles each) and the failures
  // (3 per follower under A, 3 per parameter under A_B), plus vector headers;
  // per worker two copies of the platoon's numbers.
  e.kept_bytes += S * (16 * P + 3 * N + 3 * P + 120) + workers * 2 * 32 * N;
  if (opt.simulate) {
    e.add_simulations(estimate_resources(s), S, false);
    e.kept_bytes += S * 80;  // each sample's status and four metrics
  }
  return e;
}

namespace {
// The closed-form route: the regime thresholds at each draw, the exact worst
// case over the ranges, and Saltelli's first-order indices from A, B and A_B.
void closed_form_verdicts(const StudyCase& s, const RobustOptions& opt, RobustResult& r, const Progress& progress) {
  const std::size_t N = s.platoon.size(), S = opt.samples, P = s.uncertain.size();
  r.worst = worst_case(s);

  const Numbers nom = nominal(s);
  // Monte Carlo (matrix A) and the Sobol estimator's second matrix B, drawn per sample index.
  r.drawn.assign(S, std::vector<double>(P));
  std::vector<std::vector<double>> drawnB(S, std::vector<double>(P));
  r.fails.assign(S, {false, false, false});
  std::vector<std::vector<std::array<bool, 3>>> vfails(S);  // [sample][vehicle] under A
  std::vector<std::array<bool, 3>> failsB(S);
  // [sample][parameter][criterion]: the platoon's failures under A with parameter i taken from B.
  std::vector<std::vector<std::array<bool, 3>>> failsAB(S, std::vector<std::array<bool, 3>>(P));
  auto platoon_fails = [&](const Numbers& n, std::vector<std::array<bool, 3>>* per) {
    std::array<bool, 3> f{false, false, false};
    if (per) per->resize(N);
    for (std::size_t i = 0; i < N; ++i) {
      const auto v = vehicle_fails(n, i);
      if (per) (*per)[i] = v;
      for (int c = 0; c < 3; ++c)
        f[static_cast<std::size_t>(c)] = f[static_cast<std::size_t>(c)] || v[static_cast<std::size_t>(c)];
    }
    return f;
  };
  parallel_for(
      S, opt.threads,
      [&](std::size_t j) {
        if (opt.cancel && opt.cancel->load(std::memory_order_relaxed)) return;
        Numbers a = nom, b = nom;
        for (std::size_t p = 0; p < P; ++p) {
          a.at(s.uncertain[p]) = r.drawn[j][p] = detail::draw(s.uncertain[p], opt.seed, j, p, 0);
          b.at(s.uncertain[p]) = drawnB[j][p] = detail::draw(s.uncertain[p], opt.seed, j, p, 1);
        }
        r.fails[j] = platoon_fails(a, &vfails[j]);
        failsB[j] = platoon_fails(b, nullptr);
        // A with parameter p from B: a follower's own number changes only its own verdicts.
        std::array<int, 3> count{0, 0, 0};
        for (std::size_t i = 0; i < N; ++i)
          for (int c = 0; c < 3; ++c) count[static_cast<std::size_t>(c)] += vfails[j][i][static_cast<std::size_t>(c)];
        // A_B^p: A with its parameter p set from B in place and restored after
        // (a copy of A per parameter made this O(followers x parameters) a sample).
        for (std::size_t p = 0; p < P; ++p) {
          const UncertainParameter& up = s.uncertain[p];
          double& x = a.at(up);
          const double saved = x;
          x = drawnB[j][p];
          if (up.vehicle == 0) {
            failsAB[j][p] = platoon_fails(a, nullptr);
          } else {
            const std::size_t i = up.vehicle - 1;
            const auto v = vehicle_fails(a, i);
            for (int c = 0; c < 3; ++c) {
              const auto cc = static_cast<std::size_t>(c);
              failsAB[j][p][cc] = count[cc] - vfails[j][i][cc] + v[cc] > 0;
            }
          }
          x = saved;
        }
      },
      progress && !opt.simulate ? progress : Progress{});

  for (int c = 0; c < 3; ++c) {
    std::size_t k = 0;
    for (const auto& f : r.fails) k += f[static_cast<std::size_t>(c)];
    r.failure[c] = wilson_interval(k, S);
  }
  r.per_vehicle.resize(N);
  for (std::size_t i = 0; i < N; ++i)
    for (int c = 0; c < 3; ++c) {
      std::size_t k = 0;
      for (std::size_t j = 0; j < S; ++j) k += vfails[j][i][static_cast<std::size_t>(c)];
      r.per_vehicle[i][static_cast<std::size_t>(c)] = wilson_interval(k, S);
    }
  // First-order Sobol indices (Saltelli et al. 2010, Comput. Phys. Commun. 181):
  // S_i = mean(f(B) (f(A_B^i) - f(A))) / Var(f), Var over A and B together; the
  // standard error is that of the mean of the summand, divided by Var.
  r.sensitivity.assign(3, std::vector<SobolIndex>(P));
  for (int c = 0; c < 3; ++c) {
    const auto cc = static_cast<std::size_t>(c);
    double mean = 0;
    for (std::size_t j = 0; j < S; ++j) mean += r.fails[j][cc] + failsB[j][cc];
    mean /= 2.0 * static_cast<double>(S);
    const double var = mean * (1 - mean);
    for (std::size_t p = 0; p < P; ++p) {
      if (var <= 0) continue;  // the criterion always or never fails: nothing to apportion
      double sum = 0, sum2 = 0;
      for (std::size_t j = 0; j < S; ++j) {
        const double y = static_cast<double>(failsB[j][cc]) *
                         (static_cast<double>(failsAB[j][p][cc]) - static_cast<double>(r.fails[j][cc]));
        sum += y;
        sum2 += y * y;
      }
      const double n = static_cast<double>(S), my = sum / n;
      const double sd = std::sqrt(std::max(0.0, sum2 / n - my * my) * n / (n - 1));
      const double estimate = my / var, se = sd / std::sqrt(n) / var;
      r.sensitivity[cc][p] = sobol_index(estimate, se);
    }
  }
}
}  // namespace

RobustResult analyze_robust(const StudyCase& s, const RobustOptions& opt, const Progress& progress) {
  if (s.uncertain.empty())
    throw InputError(s.source +
                     ": no uncertain number (give alpha, tau, headway, actuator_lag, leader.speed, m or l as "
                     "{ min = ..., max = ... } or a distribution)");
  if (opt.samples < 2) throw ValidationError("samples", std::to_string(opt.samples), "must be >= 2");
  const std::size_t N = s.platoon.size(), S = opt.samples, P = s.uncertain.size();
  RobustResult r;
  r.samples = S;
  r.seed = opt.seed;
  for (const auto& p : s.uncertain) r.parameters.push_back(p.key());
  if (s.platoon.other_law() || s.road.ring() || opt.sampled) {
    r.route = "sampled";
    detail::sample_verdicts(s, opt, r, progress);
  } else {
    closed_form_verdicts(s, opt, r, progress);
  }

  if (opt.simulate) {
    r.status.assign(S, "");
    r.metrics.assign(S, {});
    auto run_sample = [&](std::size_t j) {
      std::vector<Assignment> ov;
      for (std::size_t p = 0; p < P; ++p) ov.push_back({s.uncertain[p].key(), format_number(r.drawn[j][p])});
      const SimulationCase sj = s.build(ov, false);
      const SimulationSettings& sim = sj.simulation;
      MetricsObserver m(N, sim.epsilon, sim.duration, sim.window);
      SpeedDeviation dev(N, sj.road.ring() ? sj.road.speed : sj.leader.final_speed());
      ObserverList both({&m, &dev});
      const SimulationResult res = simulate(sj, both, opt.cancel);
      r.status[j] = to_string(res.stop.cause);
      const RunMetrics& rm = m.result();
      double peak = 0, minh = kInf;
      for (const auto& v : rm.vehicles)
        peak = std::max(peak, v.peak_relative_speed), minh = std::min(minh, v.min_headway);
      const double nan = std::numeric_limits<double>::quiet_NaN();
      r.metrics[j] = {rm.platoon_settling_time.value_or(nan), peak, minh,
                      // A ring has no leader to amplify.
                      res.stop.cause == StopCause::Completed && !sj.road.ring() ? dev.amplification() : nan};
    };
    // A sample's outcome as text and back, exactly (shortest round-trip numbers).
    auto encode = [&](std::size_t j) {
      std::string t = r.status[j];
      for (double x : r.metrics[j]) t.append(" ").append(std::isfinite(x) ? format_number(x) : std::string("nan"));
      return t;
    };
    auto decode = [&](std::size_t j, const std::string& t) {
      std::size_t at = t.find(' ');
      r.status[j] = t.substr(0, at);
      for (double& x : r.metrics[j]) {
        const std::size_t next = t.find(' ', at + 1);
        const std::string f = t.substr(at + 1, next == std::string::npos ? std::string::npos : next - at - 1);
        x = f == "nan" ? std::numeric_limits<double>::quiet_NaN() : std::stod(f);
        at = next;
      }
    };
    ThreadExecutor local(opt.threads);
    (opt.executor ? *opt.executor : local).run(S, run_sample, encode, decode, progress);
    std::size_t collisions = 0;
    for (const auto& st : r.status) collisions += st == "collision";
    r.collision = wilson_interval(collisions, S);
    // One rule for the quantiles and the figure: the runs that completed.
    const char* names[] = {"settling_time", "peak_relative_speed", "min_headway", "amplification"};
    for (std::size_t j = 0; j < S; ++j) r.quantile_runs += r.status[j] == "completed";
    for (std::size_t k = 0; k < 4; ++k) {
      std::vector<double> v;
      for (std::size_t j = 0; j < S; ++j)
        if (r.status[j] == "completed") v.push_back(r.metrics[j][k]);
      r.quantiles[names[k]] = quantiles_of(std::move(v));
    }
    std::vector<double> crashed(S);
    for (std::size_t j = 0; j < S; ++j) crashed[j] = r.status[j] == "collision" ? 1.0 : 0.0;
    for (std::size_t p = 0; p < P; ++p) {
      std::vector<double> x(S);
      for (std::size_t j = 0; j < S; ++j) x[j] = r.drawn[j][p];
      r.collision_sensitivity.push_back(detail::given_data_index(x, crashed));
    }
  }
  return r;
}

}  // namespace ccfm
