#pragma once
// The linear stability of a ring's uniform flow (docs/ring.md). With each car's
// loop linearised at its spacing (law_linearisation.hpp), the deviations obey
//   y_n' = w_{n-1} - w_n   (w_0 = w_N: car 1 follows car N),
//   (1 + T d/dt) w_n' = f_vnow w_n + [f_s y_n + f_v w_n + f_dv (w_{n-1} - w_n)](t - tau).
// Identical cars: the modes y_n, w_n ~ z^n with z = e^{i theta}, theta = 2 pi k / N,
// decouple; mode k is the follower's loop with w_{n-1} = c w_n, c = e^{-i theta}:
//   g_k(lambda) = (1 + T lambda) lambda^2 - f_vnow lambda
//                 - e^{-lambda tau} [(f_v - f_dv + c f_dv) lambda + (c - 1) f_s] = 0,
// i.e. D(lambda) = c N(lambda) with D, N the open loop's (H = N / D). Mode k
// and mode N - k are complex conjugates: one real system holds both. Other
// rings: the full loop's spectrum. The roots of the ring's neutral families
// (lambda = 0: its length for a law with a spacing policy, GHR's continuum of
// equilibria) carry no dynamics and are excluded from the verdict.
#include <complex>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "ccfm/linear/law_linearisation.hpp"
#include "ccfm/model/platoon.hpp"
#include "ccfm/model/road.hpp"

namespace ccfm {

struct LinearDde;  // spectrum.hpp

struct RingAnalysis {
  double speed = 0.0;           // m/s, the uniform flow's
  std::vector<double> spacing;  // m, car i's at [i - 1]
  bool identical = false;       // every car's loop alike: the wave numbers; else the full loop
  /// How the roots were found: "wave_numbers" (identical cars), "full_loop"
  /// (the closed loop's spectrum) or "continuation" (from the ring of mean cars).
  std::string method;
  bool locally_stable = false;  // every non-neutral root in the open left half-plane
  /// The wave number k in [0, N / 2] of the rightmost root: 0 the ring's common
  /// speed, 1 one wave round the ring, ...
  std::size_t critical_mode = 0;
  std::complex<double> rightmost_root;  // 1/s, Im >= 0
  double convergence_rate = 0.0;        // -Re(rightmost root), 1/s
  double omega = 0.0;                   // |Im(rightmost root)|, rad/s
  /// The speed (m/s, road frame; negative: backwards) at which the critical
  /// mode's crests travel, U + s omega / theta with s the mean spacing; none for k = 0.
  std::optional<double> wave_speed;
  std::size_t neutral_roots = 0;  // zero roots excluded (the neutral families)
};

struct RingOptions {
  /// Heterogeneous rings of up to this many cars take the full loop's spectrum
  /// (2N or 3N states: the engine's cost grows as their cube); longer ones are
  /// continued from the ring of mean cars (docs/ring.md).
  std::size_t full_loop_up_to = 24;
};

/// The ring's uniform flow (road.speed, each car at its headway, which the
/// scenario set to its ring spacing) and its linear stability.
RingAnalysis analyze_ring(const Platoon& platoon, const Road& road, const RingOptions& options = {});

/// g_k(lambda) above for theta = 2 pi k / N: zero at mode k's roots.
std::complex<double> ring_mode_function(const FollowerLoop& loop, double theta, std::complex<double> lambda);
/// Mode theta (with its conjugate, -theta) as a real linear DDE for the
/// spectrum engine: states (y, w [, a]) in real and imaginary parts, without y
/// when the spacing is neutral or theta = 0 (then y' = 0: the neutral root).
LinearDde ring_mode_system(const FollowerLoop& loop, double theta);
/// The full loop of a ring of these cars (car n at [n - 1]): states y_n, w_n [, a_n]
/// per car, without y when every spacing is neutral.
LinearDde ring_system(const std::vector<FollowerLoop>& loops);

/// kappa beta* tau at which the uniform flow of N identical GHR cars without
/// lag loses stability: mode 1's x / (2 sin x), x = pi / N (docs/ring.md; pi / 4
/// at N = 2, tending to 1/2). Every N >= 2; N = 1 has no such boundary (infinity).
double ghr_ring_boundary_beta_tau(std::size_t N);

}  // namespace ccfm
