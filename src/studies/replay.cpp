#include "ccfm/studies/replay.hpp"

#include <algorithm>
#include <cmath>

#include "ccfm/core/error.hpp"
#include "ccfm/core/hermite.hpp"
#include "ccfm/model/laws/ghr_kernel.hpp"
#include "sim/actuator_lag.hpp"
#include "studies/observed_path.hpp"

namespace ccfm {

namespace {
constexpr double kPinningHalfWindow = 1.0;  // s: the leader speed's drift is averaged over 2 s
}  // namespace

Replay replay_follower(const ObservedPair& pair, const DriverParameters& d, const ReplaySettings& s) {
  const double h = s.step;
  const std::vector<double>& t = pair.time;
  if (!(d.tau >= h))
    throw InputError("replay: tau = " + format_number(d.tau) + " s is shorter than the step " + format_number(h) +
                     " s");
  if (!(s.start - d.tau >= t.front()) || !(s.start < t.back()))
    throw InputError("replay: start " + format_number(s.start) +
                     " s needs the record from start - tau = " + format_number(s.start - d.tau) + " s; it covers " +
                     format_number(t.front()) + " to " + format_number(t.back()) + " s");
  const std::vector<double> leader_speed =
      detail::pinned_speed(t, pair.leader_position, pair.leader_speed, kPinningHalfWindow);
  const detail::ObservedPath leader(t, pair.leader_position, leader_speed);
  const detail::ObservedPath past(t, pair.follower_position, pair.follower_speed);
  const Power pm(s.m), pl(s.l);
  const bool integer_m = s.m == std::floor(s.m);
  const bool lagged = d.actuator_lag > 0.0;
  const double inv_T = lagged ? 1.0 / d.actuator_lag : 0.0;

  const auto steps = static_cast<std::size_t>(std::ceil((t.back() - s.start) / h * (1 - 1e-12)));
  std::vector<double> X(steps + 1), U(steps + 1), A(steps + 1);  // the replay's rows at start + j h
  std::size_t hint_lead = 0, hint_past = 0;
  Replay r;
  // The command at time q + tau from the states at q = time - tau.
  auto command = [&](double q, std::size_t newest) -> double {
    const auto [xl, ul] = leader.at(q, hint_lead);
    double xf, uf;
    if (q < s.start) {
      const auto v = past.at(q, hint_past);
      xf = v.first, uf = v.second;
    } else {
      const double pos = (q - s.start) / h;
      auto j = static_cast<std::size_t>(pos);
      if (j >= newest) j = newest == 0 ? 0 : newest - 1;
      const double theta = pos - static_cast<double>(j);
      if (theta == 0.0 || j + 1 > newest) {
        xf = X[j], uf = U[j];
      } else {
        const HermiteWeights w = hermite_weights(theta, h);
        xf = w(X[j], U[j], X[j + 1], U[j + 1]);
        uf = w(U[j], A[j], U[j + 1], A[j + 1]);
      }
    }
    const double gap = xl - xf;
    if (!(gap > 0.0) || (!integer_m && uf < 0.0)) {
      r.ok = false;
      r.failure = !(gap > 0.0) ? "spacing " + format_number(gap) + " m <= 0 at t = " + format_number(q) + " s"
                               : "negative speed " + format_number(uf) +
                                     " m/s under non-integer m at t = " + format_number(q) + " s";
      return 0.0;
    }
    return ccfm_acceleration(d.alpha, pm, pl, uf, ul, xf, xl);
  };

  const auto start_state = past.at(s.start, hint_past);
  hint_past = 0;
  X[0] = start_state.first + s.dx0;
  U[0] = start_state.second + s.du0;
  double c0 = command(s.start - d.tau, 0);
  A[0] = lagged ? past.slope_of_speed(s.start) : c0;
  std::size_t done = 0;
  for (std::size_t j = 0; j < steps && r.ok; ++j) {
    const double tj = s.start + static_cast<double>(j) * h;
    // tau >= h: every delayed time is at or before tj, so the rows up to j serve.
    const double ch = command(tj + 0.5 * h - d.tau, j);
    const double c1 = command(tj + h - d.tau, j);
    if (!r.ok) break;
    const detail::LagRow row = lagged ? detail::lag_rk4_known(h, inv_T, X[j], U[j], A[j], c0, ch, c1)
                                      : detail::rk4_known(h, X[j], U[j], c0, ch, c1);
    if (!std::isfinite(row.x) || !std::isfinite(row.u) || !std::isfinite(row.a)) {
      r.ok = false;
      r.failure = "non-finite state at t = " + format_number(tj + h) + " s";
      break;
    }
    X[j + 1] = row.x, U[j + 1] = row.u, A[j + 1] = row.a;
    c0 = c1;
    done = j + 1;
  }
  // The samples inside the replayed rows, by the same Hermite interpolant.
  r.first = static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), s.start) - t.begin());
  const double t_done = s.start + static_cast<double>(done) * h;
  for (std::size_t k = r.first; k < t.size() && t[k] <= t_done * (1 + 1e-15) + 1e-12; ++k) {
    const double pos = (t[k] - s.start) / h;
    std::size_t j = std::min(static_cast<std::size_t>(pos), done == 0 ? 0 : done - 1);
    const double theta = std::min(pos - static_cast<double>(j), 1.0);
    if (done == 0) {
      r.position.push_back(X[0]);
      r.speed.push_back(U[0]);
      continue;
    }
    const HermiteWeights w = hermite_weights(theta, h);
    r.position.push_back(w(X[j], U[j], X[j + 1], U[j + 1]));
    r.speed.push_back(w(U[j], A[j], U[j + 1], A[j + 1]));
  }
  if (!r.ok) r.failure += " (replay stopped there; " + std::to_string(r.position.size()) + " samples kept)";
  return r;
}

}  // namespace ccfm
