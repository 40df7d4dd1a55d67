#include "ccfm/linear/linear.hpp"
#include "ccfm/linear/small_delay.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "ccfm/linear/string_stability.hpp"
#include "ccfm/numerics/lambert_w.hpp"
#include "ccfm/numerics/spectrum.hpp"

namespace ccfm {

namespace {
constexpr double kPi = std::numbers::pi;

// Monotone bisection for f(x) = target on [lo, hi], f increasing.
template <class F>
double bisect_increasing(F f, double target, double lo, double hi) {
  for (int it = 0; it < 200 && hi - lo > 1e-16 * std::max(1.0, std::abs(hi)); ++it) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) < target ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}
}  // namespace

std::complex<double> characteristic_root(const DelayLoop& loop, int branch) {
  if (loop.tau == 0.0) return {-loop.gain, 0.0};
  return lambert_w({-loop.gain_tau(), 0.0}, branch) / loop.tau;
}

std::complex<double> rightmost_root(const DelayLoop& loop) {
  if (loop.lag == 0.0) return characteristic_root(loop, 0);
  const std::vector<CharacteristicRoot> roots = characteristic_roots(loop_system(loop));
  // The upper one of a pair, as Lambert W's principal branch gives it.
  std::complex<double> z = roots.front().lambda;
  return {z.real(), std::abs(z.imag())};
}

double characteristic_residual(const DelayLoop& loop, std::complex<double> lambda) {
  const std::complex<double> e = std::exp(-lambda * loop.tau);
  const std::complex<double> l2 = loop.lag * lambda * lambda;
  return std::abs(l2 + lambda + loop.gain * e) / (std::abs(l2) + std::abs(lambda) + loop.gain * std::abs(e));
}

double convergence_rate(const DelayLoop& loop) { return -rightmost_root(loop).real(); }

double convergence_rate_fb(const DelayLoop& loop) {
  if (loop.lag != 0.0) throw std::domain_error("convergence_rate_fb: the paper's route has no actuator lag");
  if (loop.tau == 0.0) return loop.gain;
  const double x = loop.gain_tau();
  if (on_threshold(x, threshold::kNonOscillatory)) return 1.0 / loop.tau;  // sigma tau = 1
  if (x < threshold::kNonOscillatory) {
    // s e^{-s} = x has its smaller root on (0, 1), where s e^{-s} increases.
    const double s = bisect_increasing([](double y) { return y * std::exp(-y); }, x, 0.0, 1.0);
    return s / loop.tau;
  }
  // mu/sin(mu) e^{-mu cot mu} increases from 1/e to infinity on (0, pi); work in logs.
  auto log_f = [](double mu) { return std::log(mu / std::sin(mu)) - mu / std::tan(mu); };
  const double mu = bisect_increasing(log_f, std::log(x), 1e-9, kPi - 1e-15);
  return mu / std::tan(mu) / loop.tau;
}

PlatoonLinear analyze_linear(const Platoon& platoon, double U,
                             const std::function<void(std::size_t, std::size_t)>& progress) {
  return analyze_linear(platoon, U, LinearOptions{}, progress);
}

PlatoonLinear analyze_linear(const Platoon& platoon, double U, const LinearOptions& options,
                             const std::function<void(std::size_t, std::size_t)>& progress) {
  platoon.require_ghr("the closed-form linear analysis");
  const std::size_t N = platoon.size();
  PlatoonLinear out{};
  const double kappa = platoon.kappa();
  std::vector<DelayLoop> loops;
  for (std::size_t i = 1; i <= platoon.size(); ++i) {
    if (progress && i % 4096 == 0) progress(i, 2 * N);
    const Vehicle& veh = platoon.follower(i);
    if (i > 1) {
      // A repeat of the vehicle ahead (a `count` table): the same numbers, computed once.
      const Vehicle& prev = platoon.follower(i - 1);
      if (veh == prev) {
        out.vehicles.push_back(out.vehicles.back());
        out.vehicles.back().index = i;
        loops.push_back(loops.back());
        continue;
      }
    }
    VehicleLinear v{};
    v.index = i;
    v.alpha = veh.alpha;
    v.tau = veh.tau;
    v.headway = veh.headway;
    v.actuator_lag = veh.actuator_lag;
    v.beta_star = platoon.beta_star(i, U);
    v.gain = kappa * v.beta_star;
    v.beta_tau = v.gain * veh.tau;
    const double T = veh.actuator_lag;
    const DelayLoop loop{v.gain, veh.tau, T};
    v.regime = classify(loop);
    v.locally_stable = v.regime < Regime::HopfBoundary;
    v.on_boundary = v.regime == Regime::HopfBoundary;
    v.non_oscillatory = v.regime == Regime::NonOscillatory;
    v.string_stable = v.regime <= Regime::OscillatoryStringStable;
    v.small_delay_stable = v.beta_tau < 1.0;
    v.no_delay_eigenvalue = -v.gain;
    // Sec. 4's Taylor expansion has no lag: with one it is not reported.
    if (v.beta_tau != 1.0 && T == 0.0) v.small_delay_eigenvalue = -v.gain / (1.0 - v.beta_tau);
    if (T > 0) v.no_delay_eigenvalue = rightmost_root(DelayLoop{v.gain, 0.0, T}).real();
    v.paper_condition_lhs = kappa * std::pow(U, platoon.m()) / std::pow(veh.headway, platoon.l());
    if (veh.tau > 0) {
      v.kappa_cr = critical_kappa(v.beta_star, veh.tau, T);
      v.tau_cr_s = T == 0.0 ? threshold::kHopf / v.gain : critical_delay(v.gain, T);
      v.alpha_cr = veh.alpha * *v.kappa_cr / kappa;  // the alpha that puts this vehicle at kappa_cr = kappa
      v.omega0_rad_s = hopf_frequency(veh.tau, T);
      v.hopf_transversality = hopf_transversality(veh.tau, *v.kappa_cr, T);
      // kappa U^m / b^l < g_cr / alpha, the paper's pi / (2 alpha tau) for T = 0.
      v.paper_condition_rhs =
          T == 0.0 ? threshold::kHopf / (veh.alpha * veh.tau) : critical_gain(veh.tau, T) / veh.alpha;
    }
    v.rightmost_root = rightmost_root(loop);
    v.convergence_rate = -v.rightmost_root.real();
    v.tau_star_s = fastest_delay(v.gain, T);
    if (v.locally_stable) {
      const GainPeak p = peak_gain(loop);
      v.peak_gain = p.gain;
      v.peak_frequency = p.frequency;
    }
    loops.push_back(loop);
    out.vehicles.push_back(v);
  }
  // Amplification from the leader is defined up to the first locally unstable vehicle.
  std::size_t stable_prefix = 0;
  while (stable_prefix < out.vehicles.size() && out.vehicles[stable_prefix].locally_stable) ++stable_prefix;
  loops.resize(options.leader_amplification ? stable_prefix : 0);
  const auto amp =
      leader_amplification(loops, progress ? std::function<void(std::size_t, std::size_t)>(
                                                 [&](std::size_t done, std::size_t) { progress(N + done, 2 * N); })
                                           : std::function<void(std::size_t, std::size_t)>());
  for (std::size_t j = 0; j < amp.size(); ++j) out.vehicles[j].leader_amplification = amp[j].gain;

  const auto& vs = out.vehicles;
  // The first to lose stability as kappa grows: largest kappa beta* tau, or with
  // lags the smallest kappa_cr (a vehicle without delay never loses it).
  if (!platoon.has_lag()) {
    out.critical_vehicle =
        std::max_element(vs.begin(), vs.end(), [](auto& a, auto& b) { return a.beta_tau < b.beta_tau; })->index;
  } else {
    auto kc = [](const VehicleLinear& v) { return v.kappa_cr.value_or(std::numeric_limits<double>::infinity()); };
    out.critical_vehicle =
        std::min_element(vs.begin(), vs.end(), [&](auto& a, auto& b) { return kc(a) < kc(b); })->index;
  }
  const auto slow =
      std::min_element(vs.begin(), vs.end(), [](auto& a, auto& b) { return a.convergence_rate < b.convergence_rate; });
  out.slowest_vehicle = slow->index;
  out.convergence_rate = slow->convergence_rate;
  out.locally_stable = std::all_of(vs.begin(), vs.end(), [](auto& v) { return v.locally_stable; });
  out.non_oscillatory = std::all_of(vs.begin(), vs.end(), [](auto& v) { return v.non_oscillatory; });
  out.string_stable = std::all_of(vs.begin(), vs.end(), [](auto& v) { return v.string_stable; });
  return out;
}

SmallDelaySystem small_delay_system(const Platoon& platoon, double U) {
  platoon.require_ghr("the small-delay system");
  const auto n = static_cast<Eigen::Index>(platoon.size());
  SmallDelaySystem s{Eigen::MatrixXd::Zero(n, n), Eigen::MatrixXd::Identity(n, n)};
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto vi = static_cast<std::size_t>(i) + 1;
    const double gi = platoon.kappa() * platoon.beta_star(vi, U);
    const double denom = 1.0 - gi * platoon.follower(vi).tau;
    s.A_s(i, i) = -gi / denom;
    if (i > 0) {
      const double gj = platoon.kappa() * platoon.beta_star(vi - 1, U);
      s.A_s(i, i - 1) = gj / denom;
      // The paper prints this entry with a minus sign; the Taylor expansion
      // v_j(t - tau_j) ~ v_j - tau_j v_j' puts +g_j tau_j v_j' on the left.
      s.B(i, i - 1) = gj * platoon.follower(vi - 1).tau / denom;
    }
  }
  return s;
}

Eigen::MatrixXd SmallDelaySystem::dynamics() const { return B.triangularView<Eigen::UnitLower>().solve(A_s); }

Eigen::MatrixXd no_delay_matrix(const Platoon& platoon, double U) {
  platoon.require_ghr("the no-delay matrix");
  const auto n = static_cast<Eigen::Index>(platoon.size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    A(i, i) = -platoon.kappa() * platoon.beta_star(static_cast<std::size_t>(i) + 1, U);
    if (i > 0) A(i, i - 1) = -A(i - 1, i - 1);
  }
  return A;
}

}  // namespace ccfm
