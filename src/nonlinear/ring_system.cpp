// The ring road as a delay equation (ring_system.hpp), and what its states mean
// for the periodic orbits (orbits.hpp, ring_orbit_model).
#include "nonlinear/ring_system.hpp"

#include <algorithm>
#include <string>

#include "ccfm/core/error.hpp"
#include "ccfm/model/laws/ghr_kernel.hpp"
#include "ccfm/nonlinear/orbits.hpp"

namespace ccfm {

namespace {

// The ring as a DDE in the deviations from its uniform flow: spacings y_1..y_{N-1}
// (y_N = -(y_1 + ... + y_{N-1}): the length is held, which removes the neutral
// family of other lengths), speeds w_1..w_N and, with a lag, accelerations a_n:
//   y_n' = w_{n-1} - w_n,  a_n = kappa f(s_n + y_n, U + w_n, w_{n-1} - w_n, U + w_n(t))
// (all but the last at t - tau_n), w_n' = a_n, or T a_n' = cmd - a_n with a lag.
template <Law L>
DdeSystem ring_dde(const L& law, const std::vector<typename L::Params>& params, const Platoon& p, const Road& road,
                   double kappa) {
  const std::size_t N = p.size();
  DdeSystem s;
  s.delays = {0.0};
  std::vector<std::size_t> delay_of(N, 0), w(N), a(N, 0);
  std::vector<bool> lagged(N);
  for (std::size_t n = 0; n < N; ++n) {
    const double tau = p.follower(n + 1).tau;
    if (tau > 0) {
      auto it = std::find(s.delays.begin(), s.delays.end(), tau);
      delay_of[n] = static_cast<std::size_t>(it - s.delays.begin());
      if (it == s.delays.end()) s.delays.push_back(tau);
    }
  }
  std::size_t idx = N - 1;  // y_1..y_{N-1} first
  for (std::size_t n = 0; n < N; ++n) w[n] = idx++;
  for (std::size_t n = 0; n < N; ++n) {
    lagged[n] = p.follower(n + 1).actuator_lag > 0;
    if (lagged[n]) a[n] = idx++;
  }
  s.n = idx;
  s.equilibrium.assign(s.n, 0.0);
  std::vector<double> spacing(N), lag(N);
  for (std::size_t n = 0; n < N; ++n) {
    spacing[n] = p.follower(n + 1).headway;
    lag[n] = p.follower(n + 1).actuator_lag;
  }
  const double U = road.speed;
  s.rhs = [=](const std::vector<std::vector<Dual3>>& x,
              std::vector<Dual3>& out) {  // the law copied: the system outlives its platoon
    const auto y = [&](std::size_t j, std::size_t n) {
      if (n + 1 < N) return x[j][n];
      Dual3 sum(0.0);
      for (std::size_t m = 0; m + 1 < N; ++m) sum = sum + x[j][m];
      return -sum;
    };
    for (std::size_t n = 0; n < N; ++n) {
      const std::size_t prev = (n + N - 1) % N, j = delay_of[n];
      if (n + 1 < N) out[n] = x[0][w[prev]] - x[0][w[n]];
      const LawInputs<Dual3> in{Dual3(spacing[n]) + y(j, n), Dual3(U) + x[j][w[n]], x[j][w[prev]] - x[j][w[n]],
                                Dual3(U) + x[0][w[n]]};
      const Dual3 cmd = Dual3(kappa) * law.acceleration(params[n], in);
      if (lagged[n]) {
        out[w[n]] = x[0][a[n]];
        out[a[n]] = (cmd - x[0][a[n]]) * Dual3(1.0 / lag[n]);
      } else {
        out[w[n]] = cmd;
      }
    }
  };
  return s;
}

// A GHR ring with m = 0 and no lag. Each car keeps v_n - kappa alpha_n G(s_n(t - tau_n))
// (G' = s^-l: the law is kappa alpha_n d/dt G(s_n(t - tau_n))), so the speeds follow
// from the spacings and the constants; at the uniform flow (U, b_n) the constants are
// U - kappa alpha_n G(b_n), and the spacings' deviations y_n obey
//   y_n' = kappa alpha_{n-1} [G(b_{n-1} + y_{n-1}) - G(b_{n-1})](t - tau_{n-1})
//        - kappa alpha_n [G(b_n + y_n) - G(b_n)](t - tau_n),
// y_N = -(y_1 + ... + y_{N-1}) (the length held). This removes GHR's continuum (every
// common speed, every spacing) by its invariants, and the equilibrium is isolated.
DdeSystem ghr_m0_ring_dde(const Platoon& p, double kappa) {
  const std::size_t N = p.size();
  DdeSystem s;
  s.delays = {0.0};
  std::vector<std::size_t> delay_of(N, 0);
  std::vector<double> gain(N), b(N);
  for (std::size_t n = 0; n < N; ++n) {
    const Vehicle& v = p.follower(n + 1);
    auto it = std::find(s.delays.begin(), s.delays.end(), v.tau);
    delay_of[n] = static_cast<std::size_t>(it - s.delays.begin());
    if (it == s.delays.end()) s.delays.push_back(v.tau);
    gain[n] = kappa * v.alpha;
    b[n] = v.headway;
  }
  s.n = N - 1;
  s.equilibrium.assign(s.n, 0.0);
  const double l = p.l();
  s.rhs = [=](const std::vector<std::vector<Dual3>>& x, std::vector<Dual3>& out) {
    const auto y = [&](std::size_t j, std::size_t n) {
      if (n + 1 < N) return x[j][n];
      Dual3 sum(0.0);
      for (std::size_t m = 0; m + 1 < N; ++m) sum = sum + x[j][m];
      return -sum;
    };
    // Car n's speed deviation kappa alpha_n [G(b_n + y_n) - G(b_n)], at its delay.
    const auto w = [&](std::size_t n) {
      const Dual3 g = headway_potential(l, Dual3(b[n]) + y(delay_of[n], n)) - Dual3(headway_potential(l, b[n]));
      return Dual3(gain[n]) * g;
    };
    for (std::size_t n = 0; n + 1 < N; ++n) out[n] = w((n + N - 1) % N) - w(n);
  };
  return s;
}

}  // namespace

namespace detail {

void require_reducible_ring(const Platoon& platoon) {
  // GHR's equilibria are a continuum (every common speed, every spacing): with
  // m = 0 and no lag its invariants reduce the ring to the spacings, else not.
  const char* why = platoon.size() < 2    ? "a single car (its spacing is the ring's length for ever)"
                    : platoon.other_law() ? nullptr
                    : platoon.m() != 0.0  ? "m != 0 (the speed's power ties the cycle to the continuum of speeds)"
                    : platoon.has_lag()   ? "an actuator lag"
                                          : nullptr;
  if (why)
    throw InputError(std::string("a ring's Hopf point and periodic orbits are computed for two cars or more, under a "
                                 "law with a spacing policy or under GHR with m = 0 without lag (where each car's "
                                 "v - kappa alpha G(s(t - tau)) is conserved and the ring reduces to its spacings); "
                                 "this ring has ") +
                     why + " (`ccfm analyze` gives its linear verdict)");
}

DdeSystem ring_system(const Platoon& platoon, const Road& road, double kappa) {
  require_reducible_ring(platoon);
  if (const OtherLaw* law = platoon.other_law())
    return std::visit([&](const auto& lf) { return ring_dde(lf.law, lf.params, platoon, road, kappa); }, *law);
  return ghr_m0_ring_dde(platoon, kappa);
}

}  // namespace detail

OrbitModel ring_orbit_model(const Platoon& platoon, const Road& road) {
  detail::require_reducible_ring(platoon);
  const std::size_t N = platoon.size();
  const std::size_t n = detail::ring_system(platoon, road, 1.0).n;
  std::vector<double> b(N);
  for (std::size_t k = 0; k < N; ++k) b[k] = platoon.follower(k + 1).headway;
  const double U = road.speed;
  // Car k's spacing deviation: y_k, the last one minus the others' sum.
  const auto y = [N](const Eigen::VectorXd& x, std::size_t k) {
    return k + 1 < N ? x(static_cast<Eigen::Index>(k)) : -x.head(static_cast<Eigen::Index>(N - 1)).sum();
  };
  OrbitModel r;
  r.family = [=](double kappa) { return detail::ring_system(platoon, road, kappa); };
  r.spacing = b[0];
  r.layout.headway = Eigen::VectorXd::Unit(static_cast<Eigen::Index>(n), 0);
  r.layout.relative_speed = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
  if (platoon.other_law()) {
    // Car 1's relative speed: car N's speed deviation minus its own.
    const auto w = [N](std::size_t k) { return static_cast<Eigen::Index>(N - 1 + k); };
    r.layout.relative_speed(w(N - 1)) = 1.0;
    r.layout.relative_speed(w(0)) = -1.0;
    r.layout.every_car = [=](const Eigen::VectorXd& x, double) {
      std::array<double, 2> low{1e300, 1e300};
      for (std::size_t k = 0; k < N; ++k) {
        low[0] = std::min(low[0], U + x(w(k)));
        low[1] = std::min(low[1], b[k] + y(x, k));
      }
      return low;
    };
  } else {
    // GHR with m = 0: car 1's relative speed is its spacing's rate, each car's speed
    // U + kappa alpha_k [G(b_k + y_k) - G(b_k)] at its delay (the range over a period the same).
    r.layout.relative_speed(0) = 1.0;
    r.layout.speed_from_rate = true;
    std::vector<double> alpha(N);
    for (std::size_t k = 0; k < N; ++k) alpha[k] = platoon.follower(k + 1).alpha;
    const double l = platoon.l();
    r.layout.every_car = [=](const Eigen::VectorXd& x, double kappa) {
      std::array<double, 2> low{1e300, 1e300};
      for (std::size_t k = 0; k < N; ++k) {
        const double s = b[k] + y(x, k);
        low[1] = std::min(low[1], s);
        low[0] = std::min(low[0], U + kappa * alpha[k] * (headway_potential(l, s) - headway_potential(l, b[k])));
      }
      return low;
    };
  }
  return r;
}

}  // namespace ccfm
