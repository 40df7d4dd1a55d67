#include "ccfm/linear/law_linearisation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <variant>
#include <vector>

#include "ccfm/core/error.hpp"
#include "ccfm/core/ranges.hpp"
#include "ccfm/model/laws/ghr.hpp"
#include "ccfm/numerics/spectrum.hpp"
#include "linear/golden_section.hpp"

namespace ccfm {

LinearDde follower_system(const FollowerLoop& loop) {
  const LawPartials& d = loop.d;
  const double T = loop.lag, delayed_speed = d.v - d.dv;
  // State order: [y,] w [, a]. Row "acc" is where the commanded acceleration goes.
  const bool with_y = !loop.neutral_spacing(), with_a = T > 0.0;
  const Eigen::Index y = 0, w = with_y ? 1 : 0, a = w + 1;
  const Eigen::Index n = (with_y ? 1 : 0) + 1 + (with_a ? 1 : 0);
  Eigen::MatrixXd A0 = Eigen::MatrixXd::Zero(n, n), A1 = Eigen::MatrixXd::Zero(n, n);
  if (with_y) A0(y, w) = -1.0;
  // The command, scaled by 1/T into a' when there is a lag, else w' itself.
  const Eigen::Index acc = with_a ? a : w;
  const double scale = with_a ? 1.0 / T : 1.0;
  if (with_a) {
    A0(w, a) = 1.0;
    A0(a, a) = -1.0 / T;
  }
  A0(acc, w) += scale * d.v_now;
  A1(acc, w) = scale * delayed_speed;
  if (with_y) A1(acc, y) = scale * d.s;

  LinearDde sys;
  sys.A0 = A0;
  if (loop.tau == 0.0) {
    sys.A0 += A1;
  } else {
    sys.delays = {loop.tau};
    sys.A = {A1};
  }
  return sys;
}

std::complex<double> characteristic_function(const FollowerLoop& loop, std::complex<double> lambda) {
  const LawPartials& d = loop.d;
  const std::complex<double> E = std::exp(-lambda * loop.tau);
  return (1.0 + loop.lag * lambda) * lambda * lambda - d.v_now * lambda - E * ((d.v - d.dv) * lambda - d.s);
}

std::complex<double> speed_transfer(const FollowerLoop& loop, std::complex<double> lambda) {
  const std::complex<double> E = std::exp(-lambda * loop.tau);
  return E * (loop.d.dv * lambda + loop.d.s) / characteristic_function(loop, lambda);
}

double log_speed_gain(const FollowerLoop& loop, double w) {
  const LawPartials& d = loop.d;
  const double c = std::cos(w * loop.tau), s = std::sin(w * loop.tau), e = d.v - d.dv;
  // D(jw) = -w^2 - (s e w - c f_s) + j (-T w^3 - f_vnow w - (c e w + s f_s)); |N|^2 = f_dv^2 w^2 + f_s^2.
  const double re = -w * w - (s * e * w - c * d.s), im = -loop.lag * w * w * w - d.v_now * w - (c * e * w + s * d.s);
  return 0.5 * (std::log(d.dv * d.dv * w * w + d.s * d.s) - std::log(re * re + im * im));
}

std::vector<FollowerLoop> follower_loops(const Platoon& platoon, double U) {
  std::vector<FollowerLoop> loops;
  const double kappa = platoon.kappa();
  const auto scaled = [&](FollowerLoop loop) {
    loop.d = {kappa * loop.d.s, kappa * loop.d.v, kappa * loop.d.dv, kappa * loop.d.v_now};
    return loop;
  };
  // kappa is GHR's own parameter: the law object holds it.
  const laws::Ghr ghr(platoon.m(), platoon.l(), kappa);
  for (std::size_t i = 1; i <= platoon.size(); ++i) {
    const Vehicle& v = platoon.follower(i);
    if (!platoon.other_law()) {
      loops.push_back(follower_loop(ghr, {v.alpha}, v.headway, U, v.tau, v.actuator_lag));
      continue;
    }
    const double s = platoon.equilibrium_spacing(i, U);
    std::visit(
        [&](const auto& lf) {
          loops.push_back(scaled(follower_loop(lf.law, lf.params[i - 1], s, U, v.tau, v.actuator_lag)));
        },
        *platoon.other_law());
  }
  return loops;
}

namespace {

// |H(jw)|^2 = gain^2 (1 + curvature w^2 + O(w^4)) near w = 0, from the Taylor
// coefficients of D (docs/laws.md). With a spacing policy (f_s != 0) H(0) = 1;
// a neutral spacing divides D and the numerator by lambda first.
struct LowFrequency {
  double gain, curvature;  // 1, s^2
};
LowFrequency low_frequency(const FollowerLoop& loop) {
  const LawPartials& d = loop.d;
  const double p = d.dv - d.v - d.v_now, q = 1.0 - d.v_now * loop.tau;
  if (!loop.neutral_spacing()) return {1.0, (d.dv * d.dv - p * p + 2.0 * d.s * q) / (d.s * d.s)};
  if (p == 0.0) return {kInf, 0.0};
  const double r = loop.lag + loop.tau - 0.5 * d.v_now * loop.tau * loop.tau;
  return {std::abs(d.dv / p), -(q * q - 2.0 * p * r) / (p * p)};
}

GainPeak sup_gain(const FollowerLoop& loop, const LowFrequency& low, double W) {
  GainPeak best{low.gain, 0.0};
  if (!(W > 0.0)) return best;
  constexpr int kPoints = 4096;
  const double lo = std::log(1e-6 * W), hi = std::log(W);
  const auto log_gain = [&](double w) { return log_speed_gain(loop, w); };
  std::vector<double> grid(kPoints), values(kPoints);
  for (int k = 0; k < kPoints; ++k) {
    grid[static_cast<std::size_t>(k)] = std::exp(lo + (hi - lo) * k / (kPoints - 1));
    values[static_cast<std::size_t>(k)] = log_gain(grid[static_cast<std::size_t>(k)]);
  }
  const auto k = static_cast<std::size_t>(std::max_element(values.begin(), values.end()) - values.begin());
  const double a = k == 0 ? 0.5 * grid[0] : grid[k - 1], b = grid[std::min(k + 1, grid.size() - 1)];
  const auto [w, v] = detail::golden_section_maximum(log_gain, a, b);
  if (std::exp(v) > best.gain) best = {std::exp(v), w};
  return best;
}

}  // namespace

// Above W, |N| <= |f_dv| w + |f_s| < w^2 - (|f_vnow| + |f_v - f_dv|) w - |f_s| <= |D|: |H| < 1.
double unit_gain_bound(const LawPartials& d) {
  const double A = std::abs(d.dv) + std::abs(d.v_now) + std::abs(d.v - d.dv);
  return 0.5 * (A + std::sqrt(A * A + 8.0 * std::abs(d.s)));
}

std::string describe(const LoopAnalysis& r) {
  if (!r.locally_stable) return "unstable";
  return std::string("stable, ") + (r.non_oscillatory ? "non-oscillatory" : "oscillatory") + ", string " +
         (r.string_stable ? "stable" : "unstable");
}

int verdict_rank(const LoopAnalysis& r) {
  if (!r.locally_stable) return 4;
  return (r.non_oscillatory ? 0 : 1) + (r.string_stable ? 0 : 2);
}

LoopAnalysis analyze_loop(const FollowerLoop& loop) {
  LoopAnalysis r;
  const std::vector<CharacteristicRoot> roots = characteristic_roots(follower_system(loop));
  r.rightmost_root = roots.front().lambda;
  r.convergence_rate = -r.rightmost_root.real();
  r.locally_stable = r.rightmost_root.real() < 0.0;
  if (!r.locally_stable) return r;
  r.non_oscillatory =
      std::abs(r.rightmost_root.imag()) <= kRealRootTolerance * std::max(1.0, std::abs(r.rightmost_root));
  const LowFrequency low = low_frequency(loop);
  const double W = unit_gain_bound(loop.d);
  r.peak = sup_gain(loop, low, W);
  // |H| = 1 at w -> 0 and rising: above 1 at frequencies the grid may start above.
  // The curvature is scaled by W^2 to be dimensionless, with the gain's tolerance.
  const bool rises_from_one = std::abs(low.gain - 1.0) <= kGainTolerance && low.curvature * W * W > kGainTolerance;
  r.string_stable = r.peak->gain <= 1.0 + kGainTolerance && !rises_from_one;
  return r;
}

}  // namespace ccfm
