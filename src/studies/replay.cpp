#include "ccfm/studies/replay.hpp"

#include <cmath>

#include "ccfm/core/error.hpp"
#include "ccfm/model/laws/ghr_kernel.hpp"
#include "sim/actuator_lag.hpp"
#include "studies/replay_rows.hpp"

namespace ccfm {

Replay replay_follower(const ObservedPair& pair, const DriverParameters& d, const ReplaySettings& s) {
  const double h = s.step;
  const std::vector<double>& t = pair.time;
  detail::check_replay_window(t, d.tau, s);
  const detail::ObservedLeader leader(pair);
  detail::ReplayRows rows(pair, s);
  const Power pm(s.m), pl(s.l);
  const bool integer_m = s.m == std::floor(s.m);
  const bool lagged = d.actuator_lag > 0.0;
  const double inv_T = lagged ? 1.0 / d.actuator_lag : 0.0;

  const std::size_t steps = rows.steps();
  std::size_t hint_lead = 0;
  Replay r;
  // The command at time q + tau from the states at q = time - tau.
  auto command = [&](double q, std::size_t newest) -> double {
    const auto [xl, ul] = leader.at(q, hint_lead);
    const auto [xf, uf] = rows.at(q, newest);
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

  const auto start_state = rows.start_state();
  rows.X[0] = start_state.first + s.dx0;
  rows.U[0] = start_state.second + s.du0;
  double c0 = command(s.start - d.tau, 0);
  rows.A[0] = lagged ? rows.past().slope_of_speed(s.start) : c0;
  std::size_t done = 0;
  for (std::size_t j = 0; j < steps && r.ok; ++j) {
    const double tj = s.start + static_cast<double>(j) * h;
    // tau >= h: every delayed time is at or before tj, so the rows up to j serve.
    const double ch = command(tj + 0.5 * h - d.tau, j);
    const double c1 = command(tj + h - d.tau, j);
    if (!r.ok) break;
    const detail::LagRow row = lagged ? detail::lag_rk4_known(h, inv_T, rows.X[j], rows.U[j], rows.A[j], c0, ch, c1)
                                      : detail::rk4_known(h, rows.X[j], rows.U[j], c0, ch, c1);
    if (!std::isfinite(row.x) || !std::isfinite(row.u) || !std::isfinite(row.a)) {
      r.ok = false;
      r.failure = "non-finite state at t = " + format_number(tj + h) + " s";
      break;
    }
    rows.X[j + 1] = row.x, rows.U[j + 1] = row.u, rows.A[j + 1] = row.a;
    c0 = c1;
    done = j + 1;
  }
  rows.sample(t, done, r);
  return r;
}

}  // namespace ccfm
