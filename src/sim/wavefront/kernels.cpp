// The wavefront engine's kernels (engine.hpp): one vehicle over a block of
// steps, euler or rk4, with or without an actuator lag, for any law.
#include <algorithm>
#include <cmath>
#include <limits>

#include "ccfm/core/hermite.hpp"
#include "sim/actuator_lag.hpp"
#include "sim/wavefront/engine.hpp"
#include "sim/wavefront/evaluate.hpp"

namespace ccfm::detail::wavefront {

template <bool Lagged, class Accel>
bool WavefrontEngine::euler_vehicle(std::size_t i, std::size_t K, const Accel& acc) {
  const double Ts = c_.settings.step;
  double* __restrict X = self_.x.data();
  double* __restrict U = self_.u.data();
  double* __restrict A = self_.a.data();
  const double* __restrict Xp = prev_.x.data();
  const double* __restrict Up = prev_.u.data();
  const std::size_t d = d_[i], w = w_;
  const auto f = acc.vehicle(i);
  const double T = c_.lag[i];
  double x = X[w - 1], u = U[w - 1], a = A[w - 1];
  double cmd = tails_.cmd[i];
  // The commands of d consecutive rows read rows before them all: evaluated
  // together (they vectorise), then the two-term recurrence runs in registers.
  // d = 0 reads the row being written, so it goes one row at a time.
  const std::size_t chunk = std::max<std::size_t>(d, 1);
  Health health;
  cmd_buf_.resize(chunk);
  double* __restrict C = cmd_buf_.data();
  for (std::size_t k0 = 1; k0 <= K; k0 += chunk) {
    const std::size_t len = std::min(chunk, K - k0 + 1), p0 = w - 1 + k0;
    if (d > 0) evaluate<1, 1>(f, len, C, U + p0 - d, Up + p0 - d, X + p0 - d, Xp + p0 - d);
    for (std::size_t j = 0; j < len; ++j) {
      const std::size_t p = p0 + j;
      x = x + Ts * u;
      u = u + Ts * a;
      X[p] = x;
      U[p] = u;
      const double c = d > 0 ? C[j] : f(u, Up[p], x, Xp[p]);
      if constexpr (Lagged) {
        a = lag_euler(Ts, T, a, cmd);
        cmd = c;
      } else {
        a = c;
      }
      A[p] = a;
      health.add(Xp[p] - x, x, u, a);
    }
  }
  tails_.cmd[i] = cmd;
  return health.ok(u_floor_);
}

template <bool Lagged, class Accel>
bool WavefrontEngine::rk4_vehicle(std::size_t i, std::size_t K, const Accel& acc) {
  // The table's stride is the block's length, which K (shortened by a breakdown ahead) may be less than.
  const History::Span* __restrict sp =
      table_ ? &plan_.spans[static_cast<std::size_t>(c_.group[i]) * 2 * (plan_.tt.size() - w_)]
             : group_spans(c_.group[i]);
  const SpanPlan plan = table_ ? plan_.plans[static_cast<std::size_t>(c_.group[i])] : plan_one_;
  double* __restrict X = self_.x.data();
  double* __restrict U = self_.u.data();
  double* __restrict A = self_.a.data();
  const double* __restrict Xp = prev_.x.data();
  const double* __restrict Up = prev_.u.data();
  const double* __restrict Ap = prev_.a.data();
  const double* __restrict XMp = prev_.xm.data();
  const double* __restrict UMp = prev_.um.data();
  double* __restrict XM = self_.xm.data();
  double* __restrict UM = self_.um.data();
  const double* __restrict LX = plan_.lead_x.data();
  const double* __restrict LU = plan_.lead_u.data();
  const bool first = i == 1;
  const auto f = acc.vehicle(i);
  const double inv_T = c_.lag[i] > 0 ? 1.0 / c_.lag[i] : 0.0;
  double cmd = tails_.cmd[i];
  const std::size_t w = w_;
  Health health;
  const double* __restrict T_ = plan_.tt.data();
  ac_buf_.resize(2 * std::max(plan.lag, plan.lag_fast));
  double* __restrict AC = ac_buf_.data();
  // The stage accelerations of `lag` consecutive steps read only rows before
  // them all: evaluated together, then the recurrence runs.
  for (std::size_t k0 = 1, len = 0; k0 <= K; k0 += len) {
    len = std::min(k0 < plan.from ? plan.lag : plan.lag_fast, K - k0 + 1);
    if (k0 < plan.from && k0 + len > plan.from) len = plan.from - k0;  // the fast path starts at a chunk
    const std::size_t p0 = w - 1 + k0;
    const bool fast = k0 >= plan.from;
    if (fast && plan.uniform) {
      // After the cuts: the midpoint (c = 1/2) and the row (c = 1) at fixed distances back.
      const std::size_t qm0 = p0 - plan.back[0], q10 = p0 - plan.back[1];
      if (first) {
        const double *lx = LX + 2 * (k0 - 1), *lu = LU + 2 * (k0 - 1);
        evaluate<2, 2>(f, len, AC, UM + qm0, lu, XM + qm0, lx);
        evaluate<2, 2>(f, len, AC + 1, U + q10, lu + 1, X + q10, lx + 1);
      } else {
        evaluate<2, 1>(f, len, AC, UM + qm0, UMp + qm0, XM + qm0, XMp + qm0);
        evaluate<2, 1>(f, len, AC + 1, U + q10, Up + q10, X + q10, Xp + q10);
      }
    } else if (fast && plan.between) {
      // After the cuts, a delay the step does not divide: two rows at fixed
      // distances back, one set of weights (span_x's expression, so the same bits).
      const History::Span wm = plan.w[0], w1 = plan.w[1];
      const std::size_t qm0 = p0 - plan.back[0], q10 = p0 - plan.back[1];
      auto at = [](const History::Span& wt, const double* x, const double* u, std::size_t q) {
        return wt.w00 * x[q] + wt.w10 * u[q] + wt.w01 * x[q + 1] + wt.w11 * u[q + 1];
      };
      for (std::size_t j = 0; j < len; ++j) {
        const std::size_t qm = qm0 + j, q1 = q10 + j, n = 2 * (k0 - 1 + j);
        const double xl0 = first ? LX[n] : at(wm, Xp, Up, qm), ul0 = first ? LU[n] : at(wm, Up, Ap, qm);
        const double xl1 = first ? LX[n + 1] : at(w1, Xp, Up, q1), ul1 = first ? LU[n + 1] : at(w1, Up, Ap, q1);
        AC[2 * j] = f(at(wm, U, A, qm), ul0, at(wm, X, U, qm), xl0);
        AC[2 * j + 1] = f(at(w1, U, A, q1), ul1, at(w1, X, U, q1), xl1);
      }
    } else {
      for (std::size_t j = 0; j < len; ++j)
        for (int cv = 0; cv < 2; ++cv) {
          const std::size_t n = 2 * (k0 - 1 + j) + static_cast<std::size_t>(cv);
          const History::Span& s = sp[n];
          const double xs = span_x(s, X, U, XM), us = span_x(s, U, A, UM);
          const double xl = first ? LX[n] : span_x(s, Xp, Up, XMp);
          const double ul = first ? LU[n] : span_x(s, Up, Ap, UMp);
          AC[2 * j + static_cast<std::size_t>(cv)] = f(us, ul, xs, xl);
        }
    }
    // The state carried in registers (through memory, each step would wait on the last one's stores).
    double x = X[p0 - 1], u = U[p0 - 1], a = A[p0 - 1];
    for (std::size_t j = 0; j < len; ++j) {
      const std::size_t p = p0 + j;
      const double h = T_[p] - T_[p - 1];
      const double ah = AC[2 * j], a1 = AC[2 * j + 1];
      LagRow r;
      if constexpr (Lagged) {
        if (inv_T > 0) {
          r = lag_rk4_known(h, inv_T, x, u, a, cmd, ah, a1);
          cmd = a1;
        } else {
          r = rk4_known(h, x, u, a, ah, a1);
        }
      } else {
        r = rk4_known(h, x, u, a, ah, a1);
      }
      X[p] = r.x;
      U[p] = r.u;
      A[p] = r.a;
      const HermiteWeights wm = hermite_weights(0.5, h);  // Column::store_midpoint, with the row in registers
      XM[p] = wm(x, u, r.x, r.u);
      UM[p] = wm(u, a, r.u, r.a);
      health.add(Xp[p] - r.x, r.x, r.u, r.a);
      x = r.x;
      u = r.u;
      a = r.a;
    }
  }
  tails_.cmd[i] = cmd;
  return health.ok(u_floor_);
}

std::size_t WavefrontEngine::compute_vehicle(std::size_t i, std::size_t K) {
  const std::size_t w = w_;
  if (i == 0) {
    // The leader: euler integrates its position and takes its speed from the
    // profile; rk4 takes its exact state (leader_rows).
    for (std::size_t k = 1; k <= K; ++k) {
      const std::size_t p = w - 1 + k;
      const double t = plan_.tt[p - 1];
      if (rk4_) {
        self_.x[p] = plan_.leader_x[k - 1];
        self_.u[p] = plan_.leader_u[k - 1];
        self_.a[p] = plan_.leader_a[k - 1];
        self_.store_midpoint(p, plan_.tt[p] - t);
      } else {
        self_.x[p] = self_.x[p - 1] + c_.settings.step * self_.u[p - 1];
        self_.u[p] = plan_.leader_u[k - 1];
        self_.a[p] = 0.0;
      }
    }
    return first_bad_row(i, K);
  }
  const bool healthy = c_.with_law([&](const auto& acc) {
    if (rk4_) return c_.any_lag ? rk4_vehicle<true>(i, K, acc) : rk4_vehicle<false>(i, K, acc);
    return c_.lag[i] > 0 ? euler_vehicle<true>(i, K, acc) : euler_vehicle<false>(i, K, acc);
  });
  return healthy ? K + 1 : first_bad_row(i, K);
}

// The first row of vehicle i that fails the fast test (the leader: that is not finite), or K + 1.
std::size_t WavefrontEngine::first_bad_row(std::size_t i, std::size_t K) const {
  const std::size_t o = w_ - 1;
  for (std::size_t k = 1; k <= K; ++k) {
    const double x = self_.x[o + k];
    // The leader has no gap to keep, and its speed may have either sign.
    const double gap = i == 0 ? 1.0 : prev_.x[o + k] - x;
    if (!row_healthy(gap, x, self_.u[o + k], self_.a[o + k], i == 0 ? -std::numeric_limits<double>::max() : u_floor_))
      return k;
  }
  return K + 1;
}

}  // namespace ccfm::detail::wavefront
