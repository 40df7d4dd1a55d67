// The paper's own scheme: forward Euler with update time Ts and each delay
// rounded to a whole number of steps, d_i = round(tau_i / Ts); the leader's
// position is Euler-integrated too. Kept to reproduce the paper's figures and
// to measure its error, not for accuracy (first order).
#include <algorithm>
#include <cmath>
#include <vector>

#include "sim_internal.hpp"

namespace ccfm::detail {

SimulationResult run_euler(const SimContext& c, Observer& obs) {
  const SimulationSettings& sim = c.settings;
  const double Ts = sim.step;
  const std::size_t n1 = c.n + 1;
  std::vector<std::size_t> d(n1, 0);
  std::size_t dmax = 0;
  for (std::size_t i = 1; i < n1; ++i) dmax = std::max(dmax, d[i] = static_cast<std::size_t>(std::lround(c.tau[i] / Ts)));
  // Rows of the ring by delay: followers with equal d read the same row.
  std::vector<std::size_t> dval;
  std::vector<std::size_t> dgroup(n1, 0);
  for (std::size_t i = 1; i < n1; ++i) {
    auto it = std::find(dval.begin(), dval.end(), d[i]);
    dgroup[i] = static_cast<std::size_t>(it - dval.begin());
    if (it == dval.end()) dval.push_back(d[i]);
  }
  const std::size_t D = dmax + 2;  // rows n - dmax .. n, plus the one being written
  // Every state at steps n <= 0 equals the initial state (the paper's scheme).
  std::vector<double> X(D * n1), V(D * n1);
  for (std::size_t r = 0; r < D; ++r) {
    std::copy(c.x_init.begin(), c.x_init.end(), X.begin() + static_cast<long>(r * n1));
    std::copy(c.u_init.begin(), c.u_init.end(), V.begin() + static_cast<long>(r * n1));
  }
  std::vector<double> acc(n1, 0.0), acc_prev(n1, 0.0);
  std::vector<std::size_t> rows(dval.size());
  std::size_t cur = D - 1;
  SimulationResult res;
  auto compute_acc = [&](std::vector<double>& out) {
    for (std::size_t g = 0; g < dval.size(); ++g) rows[g] = ((cur + D - dval[g]) % D) * n1;
    out[0] = 0.0;
    with_power(c.m, [&](auto pm) {
      with_power(c.l, [&](auto pl) {
        for (std::size_t i = 1; i < n1; ++i) {
          const std::size_t r = rows[dgroup[i]];
          const double* xr = &X[r];
          const double* vr = &V[r];
          out[i] = ccfm_acceleration(c.gain[i], pm, pl, vr[i], vr[i - 1], xr[i], xr[i - 1]);
        }
      });
    });
  };
  compute_acc(acc);
  {
    const double* x = &X[cur * n1];
    const double* v = &V[cur * n1];
    obs.start({0.0, 0.0, x, v, acc.data(), x, v, acc.data(), n1, &c.leader});
  }
  const auto steps = static_cast<std::size_t>(std::llround(sim.duration / Ts));
  for (std::size_t k = 1; k <= steps; ++k) {
    if (c.cancelled()) {
      res.stop = {StopCause::Interrupted, res.final_time, 0, "interrupted"};
      break;
    }
    const std::size_t nxt = (cur + 1) % D;
    const double *x = &X[cur * n1], *v = &V[cur * n1];
    double *xn = &X[nxt * n1], *vn = &V[nxt * n1];
    for (std::size_t i = 0; i < n1; ++i) xn[i] = x[i] + Ts * v[i];
    for (std::size_t i = 1; i < n1; ++i) vn[i] = v[i] + Ts * acc[i];
    const double t0 = static_cast<double>(k - 1) * Ts, t1 = static_cast<double>(k) * Ts;
    vn[0] = c.leader.speed(t1);
    cur = nxt;
    acc_prev.swap(acc);
    compute_acc(acc);  // a[n] for the next step, from the delayed rows
    const StopEvent ev = c.check(t0, x, t1, xn, vn, acc.data());
    if (ev.cause == StopCause::NonFinite) {
      res.stop = ev;
      break;
    }
    // Euler's acceleration is constant over each step.
    obs.step({t0, t1, x, v, acc_prev.data(), xn, vn, acc_prev.data(), n1, &c.leader});
    ++res.steps;
    res.final_time = t1;
    if (ev.cause != StopCause::Completed) {
      res.stop = ev;
      break;
    }
  }
  res.history_rows = D;
  res.final_position.assign(&X[cur * n1], &X[cur * n1] + n1);
  res.final_speed.assign(&V[cur * n1], &V[cur * n1] + n1);
  obs.finish(res.stop);
  return res;
}

}  // namespace ccfm::detail
