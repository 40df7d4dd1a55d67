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

#include "ccfm/history.hpp"
#include "sim_internal.hpp"

namespace ccfm::detail {

namespace {

struct Rk4Tableau {
  static constexpr int S = 4;
  static constexpr bool embedded = false;
  static constexpr std::array<double, S> d{};  // no continuous extension beyond cubic Hermite
  static constexpr std::array<double, S> c{0.0, 0.5, 0.5, 1.0};
  static constexpr std::array<std::array<double, S>, S> A{{{0, 0, 0, 0}, {0.5, 0, 0, 0}, {0, 0.5, 0, 0}, {0, 0, 1, 0}}};
  static constexpr std::array<double, S> b{1.0 / 6, 1.0 / 3, 1.0 / 3, 1.0 / 6};
  static constexpr std::array<double, S> e{0, 0, 0, 0};
};

struct Dp5Tableau {
  static constexpr int S = 7;
  static constexpr bool embedded = true;
  static constexpr std::array<double, S> c{0.0, 0.2, 0.3, 0.8, 8.0 / 9, 1.0, 1.0};
  static constexpr std::array<std::array<double, S>, S> A{{
      {0, 0, 0, 0, 0, 0, 0},
      {1.0 / 5, 0, 0, 0, 0, 0, 0},
      {3.0 / 40, 9.0 / 40, 0, 0, 0, 0, 0},
      {44.0 / 45, -56.0 / 15, 32.0 / 9, 0, 0, 0, 0},
      {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729, 0, 0, 0},
      {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656, 0, 0},
      {35.0 / 384, 0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84, 0},
  }};
  static constexpr std::array<double, S> b{35.0 / 384, 0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84, 0};
  // b - b* (the embedded 4th-order weights).
  // The 4th-order continuous extension (Hairer's dopri5): over a step,
  // y(t + theta h) = cubic Hermite + theta^2 (1 - theta)^2 h sum_k d_k K_k.
  static constexpr std::array<double, S> d{-12715105075.0 / 11282082432, 0, 87487479700.0 / 32700410799,
                                           -10690763975.0 / 1880347072,  701980252875.0 / 199316789632,
                                           -1453857185.0 / 822651844,    69997945.0 / 29380423};
  static constexpr std::array<double, S> e{35.0 / 384 - 5179.0 / 57600,     0, 500.0 / 1113 - 7571.0 / 16695,
                                           125.0 / 192 - 393.0 / 640,       -2187.0 / 6784 + 92097.0 / 339200,
                                           11.0 / 84 - 187.0 / 2100,        -1.0 / 40};
};

template <class T>
class RkStepper {
 public:
  static constexpr int S = T::S;
  struct Lookup {  // a delayed time's interpolation weights and the leader's exact state there
    History::Span span;
    double x_leader, u_leader;
  };

  explicit RkStepper(const SimContext& ctx, double first_step)
      : c_(ctx), hist_(ctx.n + 1, T::embedded) {
    // Distinct nonzero abscissae: stages with equal c share one evaluation.
    for (int k = 1; k < S; ++k) {
      int found = -1;
      for (int j = 0; j < ncv_; ++j)
        if (cvals_[j] == T::c[k]) found = j;
      if (found < 0) cvals_[found = ncv_++] = T::c[k];
      cidx_[k] = found;
    }
    lookups_.resize(static_cast<std::size_t>(ncv_) * std::max<std::size_t>(c_.taus.size(), 1));
    next_zero_.assign(c_.n + 2, 0);
    for (std::size_t i = 1; i < c_.n; ++i) next_zero_[i] = c_.tau[i + 1] == 0.0;
    next_zero_[0] = c_.n >= 1 && c_.tau[1] == 0.0;
    init_history(first_step);
  }

  History& history() { return hist_; }

  // One step from the newest row at time t with size h into (xn_, un_, an_);
  // returns the scaled error estimate (0 without an embedded pair).
  double attempt(double t, double h, double tol) {
    return with_power(c_.m, [&](auto pm) {
      return with_power(c_.l, [&](auto pl) { return attempt_with(pm, pl, t, h, tol); });
    });
  }

  template <class PM, class PL>
  double attempt_with(const PM& pm, const PL& pl, double t, double h, double tol) {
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
    for (int cv = 0; cv < ncv_; ++cv)
      for (std::size_t g = 0; g < ng; ++g) {
        const double s = t + cvals_[cv] * h - c_.taus[g];
        // The stage at the step's end sees the leader's speed from inside the step.
        const double ul = cvals_[cv] == 1.0 ? c_.lead_u_before(s) : c_.lead_u(s);
        lookups_[cv * ng + g] = {hist_.locate(s), c_.lead_x(s), ul};
      }
    std::array<double, S> prevX{}, prevU{};
    if (next_zero_[0])
      for (int k = 0; k < S; ++k) {
        prevX[k] = c_.lead_x(t + T::c[k] * h);
        const double s = t + T::c[k] * h;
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
    for (std::size_t i = 1; i <= c_.n; ++i) {
      const int g = c_.group[i];
      std::array<double, S> ac{};
      if (g >= 0) {
        for (int cv = 0; cv < ncv_; ++cv) {
          const Lookup& lk = lks[cv * ng + static_cast<std::size_t>(g)];
          const double xs = lk.span.x(hb, i), us = lk.span.u(hb, i);
          const double xl = i == 1 ? lk.x_leader : lk.span.x(hb, i - 1);
          const double ul = i == 1 ? lk.u_leader : lk.span.u(hb, i - 1);
          ac[cv] = ccfm_acceleration(c_.gain[i], pm, pl, us, ul, xs, xl);
        }
        if constexpr (std::is_same_v<T, Rk4Tableau>) {
          if (!next_zero_[i]) {
            // RK4 with accelerations known in advance (a0, a_half twice, a1): Simpson for u,
            // and x gains h u + h^2/6 (a0 + 2 a_half). Same result, a quarter of the work.
            const double a0 = a[i], ah = ac[cidx_[1]], a1 = ac[cidx_[3]];
            xo[i] = x[i] + h * u[i] + h * h / 6.0 * (a0 + 2.0 * ah);
            uo[i] = u[i] + h / 6.0 * (a0 + 4.0 * ah + a1);
            ao[i] = a1;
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
          Ak[k] = ac[cidx_[k]];
          double su = 0.0;
          for (int j = 0; j < k; ++j) su += T::A[k][j] * Ak[j];
          Uk[k] = u[i] + h * su;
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
          Ak[k] = ccfm_acceleration(c_.gain[i], pm, pl, Uk[k], prevU[k], Xk[k], prevX[k]);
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
      an_[i] = (g >= 0 && T::c[S - 1] == 1.0) ? Ak[S - 1] : ccfm_acceleration(c_.gain[i], pm, pl, un_[i], un_[i - 1], xn_[i], xn_[i - 1]);
      if (next_zero_[i]) {
        prevX = Xk;
        prevU = Uk;
      }
    }
    return err;
  }

  void commit(double t_new) {
    hist_.push_next(t_new);
    // The next step looks no further back than t_new - tau_max.
    hist_.drop_before(t_new - c_.tau_max);
  }

  /// After a step that ends where vehicle 1 sees the leader's speed jump
  /// (t_jump + tau_1), the new row holds the left limits; this appends a
  /// second row at the same time with the right limits, from which the next
  /// step starts (the History reads the later of two equal times). Without it
  /// RK4 is first-order accurate on the paper's own leader.
  void split_at_jump(double t1) {
    if (c_.speed_jumps.empty() || c_.n == 0) return;
    const double s = t1 - c_.tau[1];
    const double ua = c_.lead_u_after(s);
    if (c_.lead_u_before(s) == ua) return;
    const std::size_t L = hist_.size() - 1, n1 = c_.n + 1;
    std::vector<double> x(hist_.x(L), hist_.x(L) + n1), u(hist_.u(L), hist_.u(L) + n1), a(hist_.a(L), hist_.a(L) + n1);
    if (c_.tau[1] > 0) {
      const History::Span sp = hist_.locate(s);
      const History::Base hb = hist_.base();
      a[1] = c_.accel(1, sp.u(hb, 1), ua, sp.x(hb, 1), c_.lead_x(s));
    } else {
      a[1] = c_.accel(1, u[1], ua, x[1], x[0]);
    }
    u[0] = c_.lead_u_after(t1);
    a[0] = c_.lead_a(t1);
    hist_.push(t1, x.data(), u.data(), a.data());
  }

  StepData last_step() const {
    const std::size_t L = hist_.size() - 1;
    return {hist_.time(L - 1), hist_.time(L), hist_.x(L - 1), hist_.u(L - 1), hist_.a(L - 1),
            hist_.x(L),        hist_.u(L),    hist_.a(L),     c_.n + 1, &c_.leader};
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
  const double* new_x() const { return xn_; }
  const double* new_u() const { return un_; }
  const double* new_a() const { return an_; }

 private:

  // Rows at -tau_max - h and 0 (left limit, a = 0) hold the linear initial history;
  // a second row at 0 holds the right limit of the acceleration.
  void init_history(double h) {
    const std::size_t n1 = c_.n + 1;
    std::vector<double> x(n1), u = c_.u_init, a(n1, 0.0);
    if (c_.tau_max > 0) {
      const double t0 = -(c_.tau_max + h);
      for (std::size_t i = 0; i < n1; ++i) x[i] = c_.x_init[i] + c_.u_init[i] * t0;
      x[0] = c_.lead_x(t0);
      u[0] = c_.lead_u(t0);
      hist_.push(t0, x.data(), u.data(), a.data());
      u[0] = c_.u_init[0];
    }
    hist_.push(0.0, c_.x_init.data(), c_.u_init.data(), a.data());
    a[0] = c_.lead_a(0.0);
    std::vector<double> u_right = c_.u_init;
    u_right[0] = c_.lead_u(0.0);
    for (std::size_t i = 1; i < n1; ++i) {
      if (c_.tau[i] > 0) {
        const double s = -c_.tau[i];
        const History::Span sp = hist_.locate(s);
        const History::Base hb = hist_.base();
        const double xl = i == 1 ? c_.lead_x(s) : sp.x(hb, i - 1);
        const double ul = i == 1 ? c_.lead_u(s) : sp.u(hb, i - 1);
        a[i] = c_.accel(i, sp.u(hb, i), ul, sp.x(hb, i), xl);
      } else {
        a[i] = c_.accel(i, c_.u_init[i], i == 1 ? u_right[0] : c_.u_init[i - 1], c_.x_init[i], c_.x_init[i - 1]);
      }
    }
    hist_.push(0.0, c_.x_init.data(), u_right.data(), a.data());
  }

  const SimContext& c_;
  History hist_;
  // The row being computed, inside the history's next slot; cx_, cu_ only for embedded pairs.
  double *xn_ = nullptr, *un_ = nullptr, *an_ = nullptr, *cx_ = nullptr, *cu_ = nullptr;
  std::array<double, S> cvals_{};
  std::array<int, S> cidx_{};
  int ncv_ = 0;
  std::vector<Lookup> lookups_;
  std::vector<char> next_zero_;  // [i]: follower i+1 has no delay and needs i's stage states
};

// The times where the initial history's jump at t = 0 (and the leader's
// breakpoints) make the solution non-smooth: b + tau_j1 + ... + tau_jk for
// k < 5 (beyond that the jumps are in derivatives a 5th-order method ignores).
std::vector<double> discontinuities(const SimContext& c, double T) {
  std::vector<double> level{0.0};
  for (double b : c.leader.breakpoints())
    if (b > 0 && b <= T) level.push_back(b);
  std::vector<double> all = level;
  for (int depth = 1; depth < 5 && !level.empty() && all.size() < 20000; ++depth) {
    std::vector<double> next;
    for (double b : level)
      for (double tau : c.taus)
        if (b + tau <= T) next.push_back(b + tau);
    std::sort(next.begin(), next.end());
    next.erase(std::unique(next.begin(), next.end(), [](double p, double q) { return q - p < 1e-12; }), next.end());
    all.insert(all.end(), next.begin(), next.end());
    level = std::move(next);
  }
  std::sort(all.begin(), all.end());
  all.erase(std::unique(all.begin(), all.end(), [](double p, double q) { return q - p < 1e-12; }), all.end());
  return all;
}

// Checks the new row, commits it and shows it to the observer; false when the
// run must stop (a non-finite row is not shown, a collision row is).
template <class Stepper>
bool accept_step(const SimContext& c, Stepper& st, double t, const double* x_prev, double t1, Observer& obs,
                 SimulationResult& res) {
  const StopEvent ev = c.check(t, x_prev, t1, st.new_x(), st.new_u(), st.new_a());
  if (ev.cause == StopCause::NonFinite) {
    res.stop = ev;
    return false;
  }
  st.commit(t1);
  obs.step(st.last_step());
  st.split_at_jump(t1);
  ++res.steps;
  res.final_time = t1;
  if (ev.cause != StopCause::Completed) {
    res.stop = ev;
    return false;
  }
  return true;
}

}  // namespace

SimulationResult run_rk4(const SimContext& c, Observer& obs) {
  const SimulationSettings& sim = c.settings;
  RkStepper<Rk4Tableau> st(c, sim.step);
  obs.start(st.initial());
  SimulationResult res;
  const auto steps = static_cast<std::size_t>(std::ceil(sim.duration / sim.step - 1e-9));
  // A grid step that straddles a discontinuity is cut there: across a kink
  // neither RK4 nor the Hermite history keeps its order (a delay of pi/7 s on
  // a 0.01 s grid otherwise errs by 3% at the first peak and invents sign
  // changes of the relative speed).
  const std::vector<double> bps = discontinuities(c, sim.duration);
  std::size_t next_bp = 0;
  bool go = true;
  for (std::size_t k = 0; k < steps && go; ++k) {
    if (c.cancelled()) {
      res.stop = {StopCause::Interrupted, res.final_time, 0, "interrupted"};
      break;
    }
    double t = static_cast<double>(k) * sim.step;
    const double t_end = std::min(static_cast<double>(k + 1) * sim.step, sim.duration);
    const double eps = 1e-12 * std::max(1.0, t_end);
    while (go && t < t_end) {
      while (next_bp < bps.size() && bps[next_bp] <= t + eps) ++next_bp;
      const double t1 = next_bp < bps.size() && bps[next_bp] < t_end - eps ? bps[next_bp] : t_end;
      const History& h = st.history();
      const double* x_prev = h.x(h.size() - 1);
      st.attempt(t, t1 - t, 0.0);
      go = accept_step(c, st, t, x_prev, t1, obs, res);
      t = t1;
    }
  }
  res.history_rows = st.history().peak_size();
  st.final_state(res);
  obs.finish(res.stop);
  return res;
}

SimulationResult run_adaptive(const SimContext& c, Observer& obs) {
  const SimulationSettings& sim = c.settings;
  const double T = sim.duration, tol = sim.tolerance;
  // A step no longer than the smallest delay keeps every delayed state in the past.
  const double h_max = c.tau_min_positive > 0 ? c.tau_min_positive : T;
  double h = std::min(sim.step, h_max);
  RkStepper<Dp5Tableau> st(c, h);
  const std::vector<double> bps = discontinuities(c, T);
  std::size_t next_bp = 0;
  obs.start(st.initial());
  SimulationResult res;
  double t = 0.0;
  while (t < T) {
    if (c.cancelled()) {
      res.stop = {StopCause::Interrupted, t, 0, "interrupted"};
      break;
    }
    while (next_bp < bps.size() && bps[next_bp] <= t + 1e-12) ++next_bp;
    h = std::min({h, h_max, T - t});
    double t1 = t + h;
    if (next_bp < bps.size() && bps[next_bp] <= t1 + 1e-12 * std::max(1.0, t1)) t1 = bps[next_bp];  // step onto it
    if (T - t1 < 1e-12 * std::max(1.0, T)) t1 = T;
    h = t1 - t;
    if (!(h > 1e-14 * std::max(1.0, t))) {
      res.stop = {StopCause::NonFinite, t, 0, "step size underflow at t = " + std::to_string(t) + " s"};
      break;
    }
    const History& hist = st.history();
    const double* x_prev = hist.x(hist.size() - 1);
    const double err = st.attempt(t, h, tol);
    const double factor = err > 0 ? 0.9 * std::pow(err, -0.2) : 5.0;
    if (!(err <= 1.0)) {
      ++res.rejected_steps;
      h *= std::clamp(std::isfinite(factor) ? factor : 0.2, 0.2, 1.0);
      continue;
    }
    if (!accept_step(c, st, t, x_prev, t1, obs, res)) break;
    t = t1;
    h *= std::clamp(factor, 0.2, 5.0);
  }
  res.history_rows = st.history().peak_size();
  st.final_state(res);
  obs.finish(res.stop);
  return res;
}

}  // namespace ccfm::detail
