// Explicit Runge-Kutta steppers for the platoon DDE: classical RK4 on a fixed
// step (the default) and Dormand-Prince 5(4) with error control (adaptive).
// Delayed states come from the History's cubic Hermite interpolant. For a
// follower with tau > 0 the acceleration depends on delayed states only, so it
// is evaluated once per distinct stage abscissa c (RK4: c = 1/2 and 1), and
// its value at c = 1 is the acceleration stored for the new row (FSAL).
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <type_traits>
#include <utility>

#include "ccfm/sim/history.hpp"
#include "sim/actuator_lag.hpp"
#include "sim/integrate.hpp"
#include "sim/sim_internal.hpp"
#include "sim/tableaux.hpp"

namespace ccfm::detail {

// Rows at -tau_max - h and 0 (left limit, a = 0) hold the linear initial history;
// a second row at 0 holds the right limit of the acceleration.
void push_initial_history(const SimContext& c, double h, History& hist, std::vector<double>& cmd) {
  const std::size_t n1 = c.n + 1;
  std::vector<double> x(n1), u = c.u_init, a(n1, 0.0);
  if (c.tau_max > 0) {
    const double t0 = -(c.tau_max + h);
    for (std::size_t i = 0; i < n1; ++i) x[i] = c.x_init[i] + c.u_init[i] * t0;
    x[0] = c.lead_x(t0);
    u[0] = c.lead_u(t0);
    hist.push(t0, x.data(), u.data(), a.data());
    u[0] = c.u_init[0];
  }
  hist.push(0.0, c.x_init.data(), c.u_init.data(), a.data());
  a[0] = c.lead_a(0.0);
  std::vector<double> u_right = c.u_init;
  u_right[0] = c.lead_u(0.0);
  for (std::size_t i = 1; i < n1; ++i) {
    if (c.tau[i] > 0) {
      const double s = -c.tau[i];
      const History::Span sp = hist.locate(s);
      const History::Base hb = hist.base();
      const double xl = i == 1 ? c.lead_x(s) : sp.x(hb, i - 1);
      const double ul = i == 1 ? c.lead_u(s) : sp.u(hb, i - 1);
      a[i] = c.accel(i, sp.u(hb, i), ul, sp.x(hb, i), xl);
    } else {
      a[i] = c.accel(i, c.u_init[i], i == 1 ? u_right[0] : c.u_init[i - 1], c.x_init[i], c.x_init[i - 1]);
    }
    // A lagged follower starts at its command, with a = 0 (equilibrium) unless perturbed.
    if (c.lag[i] > 0) cmd[i] = std::exchange(a[i], c.a_init[i]);
  }
  hist.push(0.0, c.x_init.data(), u_right.data(), a.data());
}

namespace {

template <class T>
class RkStepper {
 public:
  static constexpr int S = T::S;
  struct Lookup {  // a delayed time's interpolation weights and the leader's exact state there
    History::Span span;
    double x_leader, u_leader;
  };
  struct Delayed {  // one follower's inputs at a delayed time: its own and its leader's state
    double xs, us, xl, ul;
  };

  explicit RkStepper(const SimContext& ctx, double first_step) : c_(ctx), hist_(ctx.n + 1, T::embedded) {
    // Distinct nonzero abscissae: stages with equal c share one evaluation.
    for (int k = 1; k < S; ++k) {
      int found = -1;
      for (int j = 0; j < ncv_; ++j)
        if (cvals_[j] == T::c[k]) found = j;
      if (found < 0) cvals_[found = ncv_++] = T::c[k];
      cidx_[k] = found;
    }
    lookups_.resize(static_cast<std::size_t>(ncv_) * std::max<std::size_t>(c_.taus.size(), 1));
    hints_.assign(lookups_.size(), 0);
    // The fixed grid's step, for History::span_on_grid (the wavefront engine takes the same Spans).
    if (!T::embedded && c_.settings.method == Method::Rk4) grid_H_ = c_.settings.step;
    for (double tau : c_.taus) tau_over_H_.push_back(grid_H_ > 0 ? tau / grid_H_ : 0.0);
    lead_group_ = c_.n >= 1 ? c_.group[1] : -1;
    next_zero_.assign(c_.n + 2, 0);
    for (std::size_t i = 1; i < c_.n; ++i) next_zero_[i] = c_.tau[i + 1] == 0.0;
    next_zero_[0] = c_.n >= 1 && c_.tau[1] == 0.0;
    if (c_.any_lag) {
      cmd_.assign(c_.n + 1, 0.0);
      cmd_new_.assign(c_.n + 1, 0.0);
      inv_lag_.assign(c_.n + 1, 0.0);
      for (std::size_t i = 1; i <= c_.n; ++i)
        if (c_.lag[i] > 0) inv_lag_[i] = 1.0 / c_.lag[i];
    }
    init_history(first_step);
  }

  History& history() { return hist_; }

  // One step from the newest row at time t with size h into (xn_, un_, an_);
  // returns the scaled error estimate (0 without an embedded pair).
  double attempt(double t, double h, double tol) {
    return c_.with_law([&](const auto& acc) {
      if (c_.reads_v_now)
        return c_.any_lag ? attempt_with<true, true>(acc, t, h, tol) : attempt_with<false, true>(acc, t, h, tol);
      return c_.any_lag ? attempt_with<true, false>(acc, t, h, tol) : attempt_with<false, false>(acc, t, h, tol);
    });
  }

  // Lagged: some follower has an actuator lag; Now: the law reads v_now (each
  // its own instantiation, so that the paper's model keeps its fast path untouched).
  template <bool Lagged, bool Now, class Accel>
  double attempt_with(const Accel& acc, double t, double h, double tol) {
    // The new row is written straight into the history's next slot.
    const History::Slot slot = hist_.next_slot();
    xn_ = slot.x;
    un_ = slot.u;
    an_ = slot.a;
    cx_ = slot.cx;
    cu_ = slot.cu;
    const std::size_t L = hist_.size() - 1;
    const double *x = hist_.x(L), *u = hist_.u(L), *a = hist_.a(L);
    const std::size_t ng = c_.taus.size();
    long long k_step = grid_H_ > 0 ? History::grid_index(t, grid_H_) : -1;
    if (k_step >= 0 && static_cast<double>(k_step + 1) * grid_H_ - t != h) k_step = -1;  // a cut step
    for (int cv = 0; cv < ncv_; ++cv)
      for (std::size_t g = 0; g < ng; ++g) {
        const double s = t + cvals_[cv] * h - c_.taus[g];
        Lookup& lk = lookups_[cv * ng + g];
        lk.span = hist_.locate(s, hints_[cv * ng + g], {grid_H_, k_step, cvals_[cv], tau_over_H_[g]});
        // Only follower 1 reads the leader (exactly, from its profile), and only in its own group.
        if (static_cast<int>(g) == lead_group_) {
          // The stage at the step's end sees the leader's speed from inside the step.
          lk.u_leader = cvals_[cv] == 1.0 ? c_.lead_u_before(s) : c_.lead_u(s);
          lk.x_leader = c_.lead_x(s);
        }
      }
    std::array<double, S> prevX{}, prevU{};
    if (next_zero_[0])
      for (int k = 0; k < S; ++k) {
        const double s = t + T::c[k] * h;
        prevX[k] = c_.lead_x(s);
        prevU[k] = T::c[k] == 0.0 ? c_.lead_u_after(s) : T::c[k] == 1.0 ? c_.lead_u_before(s) : c_.lead_u(s);
      }
    xn_[0] = c_.lead_x(t + h);
    un_[0] = c_.lead_u_before(t + h);
    an_[0] = c_.lead_a(t + h);
    if (cx_) cx_[0] = cu_[0] = 0.0;  // the leader is exact, never interpolated
    double err = 0.0;
    // Restrict-qualified outputs: stores to the new row cannot change the lookups,
    // so their weights and row addresses stay in registers across vehicles.
    double* __restrict xo = xn_;
    double* __restrict uo = un_;
    double* __restrict ao = an_;
    const Lookup* __restrict lks = lookups_.data();
    const History::Base hb = hist_.base();
    constexpr bool now = Now;
    for (std::size_t i = 1; i <= c_.n; ++i) {
      const int g = c_.group[i];
      // The delayed inputs at each distinct abscissa; with them, unless the law
      // reads v_now, the stage accelerations (which then need no stage state).
      [[maybe_unused]] std::array<Delayed, Now ? S : 1> dl;
      std::array<double, S> ac{};
      if (g >= 0) {
        for (int cv = 0; cv < ncv_; ++cv) {
          const Lookup& lk = lks[cv * ng + static_cast<std::size_t>(g)];
          const double xs = lk.span.x(hb, i), us = lk.span.u(hb, i);
          const double xl = i == 1 ? lk.x_leader : lk.span.x(hb, i - 1);
          const double ul = i == 1 ? lk.u_leader : lk.span.u(hb, i - 1);
          if constexpr (Now)
            dl[cv] = {xs, us, xl, ul};
          else
            ac[cv] = acc(i, us, ul, xs, xl);
        }
      }
      // Stage k's acceleration when the own speed at its time is u_now.
      auto stage = [&](int k, [[maybe_unused]] double u_now) {
        if constexpr (Now) {
          const Delayed& d = dl[cidx_[k]];
          return acc(i, d.us, d.ul, d.xs, d.xl, u_now);
        } else {
          return ac[cidx_[k]];
        }
      };
      if constexpr (Lagged) {
        if (c_.lag[i] > 0) {
          if constexpr (std::is_same_v<T, Rk4Tableau>) {
            if (g >= 0 && !next_zero_[i] && !now) {
              const double c1 = ac[cidx_[3]];
              const LagRow r = lag_rk4_known(h, inv_lag_[i], x[i], u[i], a[i], cmd_[i], ac[cidx_[1]], c1);
              xo[i] = r.x;
              uo[i] = r.u;
              ao[i] = r.a;
              cmd_new_[i] = c1;
              continue;
            }
          }
          err = std::max(err, lagged_vehicle(acc, stage, i, g, prevX, prevU, h, tol, x, u, a, xo, uo, ao));
          continue;
        }
      }
      if (g >= 0) {
        if constexpr (std::is_same_v<T, Rk4Tableau>) {
          if (!next_zero_[i] && !now) {
            // RK4 with accelerations known in advance (a0, a_half twice, a1): Simpson for u,
            // and x gains h u + h^2/6 (a0 + 2 a_half). Same result, a quarter of the work.
            const LagRow r = rk4_known(h, x[i], u[i], a[i], ac[cidx_[1]], ac[cidx_[3]]);
            xo[i] = r.x;
            uo[i] = r.u;
            ao[i] = r.a;
            continue;
          }
        }
      }
      std::array<double, S> Ak{}, Uk{}, Xk{};
      Ak[0] = a[i];
      Uk[0] = u[i];
      Xk[0] = x[i];
      if (g >= 0) {
        for (int k = 1; k < S; ++k) {
          double su = 0.0;
          for (int j = 0; j < k; ++j) su += T::A[k][j] * Ak[j];
          Uk[k] = u[i] + h * su;
          Ak[k] = stage(k, Uk[k]);
        }
        if (next_zero_[i])
          for (int k = 1; k < S; ++k) {
            double sx = 0.0;
            for (int j = 0; j < k; ++j) sx += T::A[k][j] * Uk[j];
            Xk[k] = x[i] + h * sx;
          }
      } else {
        // No delay: the acceleration depends on the stage states of this vehicle and its leader.
        for (int k = 1; k < S; ++k) {
          double sx = 0.0, su = 0.0;
          for (int j = 0; j < k; ++j) {
            sx += T::A[k][j] * Uk[j];
            su += T::A[k][j] * Ak[j];
          }
          Xk[k] = x[i] + h * sx;
          Uk[k] = u[i] + h * su;
          Ak[k] = acc(i, Uk[k], prevU[k], Xk[k], prevX[k]);
        }
      }
      double bx = 0.0, bu = 0.0;
      for (int k = 0; k < S; ++k) {
        bx += T::b[k] * Uk[k];
        bu += T::b[k] * Ak[k];
      }
      xn_[i] = x[i] + h * bx;
      un_[i] = u[i] + h * bu;
      if constexpr (T::embedded) {
        double ex = 0.0, eu = 0.0;
        for (int k = 0; k < S; ++k) {
          ex += T::e[k] * Uk[k];
          eu += T::e[k] * Ak[k];
        }
        // Positions are scaled by the headway, speeds by max(1, |u|).
        const double sx = tol * c_.headway[i], su = tol * std::max(1.0, std::abs(u[i]));
        err = std::max({err, std::abs(h * ex) / sx, std::abs(h * eu) / su});
        double dx = 0.0, du = 0.0;
        for (int k = 0; k < S; ++k) {
          dx += T::d[k] * Uk[k];
          du += T::d[k] * Ak[k];
        }
        cx_[i] = h * dx;
        cu_[i] = h * du;
      }
      // The new row's acceleration: the last stage's when it is at t + h and
      // reads the past alone; with v_now, at the new row's own speed.
      if (g >= 0 && T::c[S - 1] == 1.0)
        an_[i] = now ? stage(S - 1, un_[i]) : Ak[S - 1];
      else
        an_[i] = acc(i, un_[i], un_[i - 1], xn_[i], xn_[i - 1]);
      if (next_zero_[i]) {
        prevX = Xk;
        prevU = Uk;
      }
    }
    return err;
  }

  // One lagged follower's step (actuator_lag.hpp); its command goes to cmd_new_.
  // `stage(k, u_now)` is a delayed follower's stage-k command (attempt_with's).
  template <class Accel, class Stage>
  double lagged_vehicle(const Accel& acc, const Stage& stage, std::size_t i, int g, std::array<double, S>& prevX,
                        std::array<double, S>& prevU, double h, double tol, const double* x, const double* u,
                        const double* a, double* __restrict xo, double* __restrict uo, double* __restrict ao) {
    const LagStep<T> r = lag_step<T>(h, c_.lag[i], x[i], u[i], a[i], cmd_[i], [&](int k, double Xk, double Uk) {
      return g >= 0 ? stage(k, Uk) : acc(i, Uk, prevU[k], Xk, prevX[k]);
    });
    xo[i] = r.x;
    uo[i] = r.u;
    ao[i] = r.a;
    if (g >= 0 && T::c[S - 1] == 1.0)
      cmd_new_[i] = c_.reads_v_now ? stage(S - 1, r.u) : r.c_last;
    else
      cmd_new_[i] = acc(i, r.u, uo[i - 1], r.x, xo[i - 1]);
    if (next_zero_[i]) {
      prevX = r.X;
      prevU = r.U;
    }
    if constexpr (!T::embedded) return 0.0;
    cx_[i] = r.dx;
    cu_[i] = r.du;
    // Positions scaled by the headway, speeds by max(1, |u|), accelerations by max(1, |a|).
    const double sx = tol * c_.headway[i], su = tol * std::max(1.0, std::abs(u[i]));
    const double sa = tol * std::max(1.0, std::abs(a[i]));
    return std::max({std::abs(r.ex) / sx, std::abs(r.eu) / su, std::abs(r.ea) / sa});
  }

  void commit(double t_new) {
    if (c_.any_lag) cmd_.swap(cmd_new_);
    hist_.push_next(t_new);
    // The next step looks no further back than t_new - tau_max.
    hist_.drop_before(t_new - c_.tau_max);
  }

  /// After a step that ends where vehicle 1 sees the leader's speed jump
  /// (t_jump + tau_1), the new row holds the left limits; this appends a
  /// second row at the same time with the right limits, from which the next
  /// step starts (the History reads the later of two equal times). Without it
  /// RK4 is first-order accurate on the paper's own leader.
  void after_accept(double t1) {
    if (c_.speed_jumps.empty() || c_.n == 0) return;
    const double s = t1 - c_.tau[1];
    const double ua = c_.lead_u_after(s);
    if (c_.lead_u_before(s) == ua) return;
    const std::size_t L = hist_.size() - 1, n1 = c_.n + 1;
    std::vector<double> x(hist_.x(L), hist_.x(L) + n1), u(hist_.u(L), hist_.u(L) + n1), a(hist_.a(L), hist_.a(L) + n1);
    double a1 = 0.0;
    if (c_.tau[1] > 0) {
      const History::Span sp = hist_.locate(s);
      const History::Base hb = hist_.base();
      a1 = c_.accel(1, sp.u(hb, 1), ua, sp.x(hb, 1), c_.lead_x(s));
    } else {
      a1 = c_.accel(1, u[1], ua, x[1], x[0]);
    }
    // With a lag the command jumps and the acceleration, a state, does not.
    (c_.lag[1] > 0 ? cmd_[1] : a[1]) = a1;
    u[0] = c_.lead_u_after(t1);
    a[0] = c_.lead_a(t1);
    hist_.push(t1, x.data(), u.data(), a.data());
  }

  StepData last_step() const {
    const std::size_t L = hist_.size() - 1;
    return {hist_.time(L - 1), hist_.time(L), hist_.x(L - 1), hist_.u(L - 1), hist_.a(L - 1),
            hist_.x(L),        hist_.u(L),    hist_.a(L),     c_.n + 1,       &c_.leader};
  }
  StepData initial() const {
    const std::size_t L = hist_.size() - 1;
    return {0.0, 0.0, hist_.x(L), hist_.u(L), hist_.a(L), hist_.x(L), hist_.u(L), hist_.a(L), c_.n + 1, &c_.leader};
  }
  void final_state(SimulationResult& r) const {
    const std::size_t L = hist_.size() - 1;
    r.final_position.assign(hist_.x(L), hist_.x(L) + c_.n + 1);
    r.final_speed.assign(hist_.u(L), hist_.u(L) + c_.n + 1);
  }
  const double* current_x() const { return hist_.x(hist_.size() - 1); }
  std::size_t history_rows() const { return hist_.peak_size(); }
  const double* new_x() const { return xn_; }
  const double* new_u() const { return un_; }
  const double* new_a() const { return an_; }

 private:
  void init_history(double h) { push_initial_history(c_, h, hist_, cmd_); }

  const SimContext& c_;
  History hist_;
  // The row being computed, inside the history's next slot; cx_, cu_ only for embedded pairs.
  double *xn_ = nullptr, *un_ = nullptr, *an_ = nullptr, *cx_ = nullptr, *cu_ = nullptr;
  std::array<double, S> cvals_{};
  std::array<int, S> cidx_{};
  int ncv_ = 0;
  std::vector<Lookup> lookups_;
  std::vector<std::size_t> hints_;     // per lookup: where its delayed time was found last step (History::locate)
  double grid_H_ = 0.0;                // fixed-step rk4: the grid's step (0: none)
  std::vector<double> tau_over_H_;     // per delay group
  int lead_group_ = -1;                // follower 1's delay group: the one lookup that needs the leader
  std::vector<char> next_zero_;        // [i]: follower i+1 has no delay and needs i's stage states
  std::vector<double> cmd_, cmd_new_;  // lagged followers' commanded accelerations: newest row, attempted row
  std::vector<double> inv_lag_;        // 1 / T (0 without lag)
};

}  // namespace

SimulationResult run_rk4(const SimContext& c, Observer& obs) { return run_fixed_grid<RkStepper<Rk4Tableau>>(c, obs); }

SimulationResult run_adaptive(const SimContext& c, Observer& obs) {
  return run_error_controlled<RkStepper<Dp5Tableau>>(c, obs);
}

}  // namespace ccfm::detail
