// The paper's own scheme: forward Euler with update time Ts and each delay
// rounded to a whole number of steps, d_i = round(tau_i / Ts); the leader's
// position is Euler-integrated too. Kept to reproduce the paper's figures and
// to measure its error, not for accuracy (first order). A follower with
// actuator lag T adds the explicit update a[n + 1] = a[n] + Ts (c[n] - a[n]) / T
// of its acceleration toward the law's command c.
#include <algorithm>
#include <cmath>
#include <vector>

#include "sim/actuator_lag.hpp"
#include "sim/integrate.hpp"
#include "sim/sim_internal.hpp"

namespace ccfm::detail {

namespace {

// The states live in a ring of rows n - dmax .. n plus the one being written;
// every state at steps n <= 0 equals the initial state (the paper's scheme).
class EulerStepper {
 public:
  explicit EulerStepper(const SimContext& c) : c_(c), n1_(c.n + 1), dgroup_(n1_, 0) {
    const double Ts = c.settings.step;
    std::size_t dmax = 0;
    // Followers with equal d read the same row.
    for (std::size_t i = 1; i < n1_; ++i) {
      const auto d = static_cast<std::size_t>(std::lround(c.tau[i] / Ts));
      dmax = std::max(dmax, d);
      auto it = std::find(dval_.begin(), dval_.end(), d);
      dgroup_[i] = static_cast<std::size_t>(it - dval_.begin());
      if (it == dval_.end()) dval_.push_back(d);
    }
    rows_.resize(dval_.size());
    D_ = dmax + 2;
    X_.resize(D_ * n1_);
    V_.resize(D_ * n1_);
    for (std::size_t r = 0; r < D_; ++r) {
      std::copy(c.x_init.begin(), c.x_init.end(), X_.begin() + static_cast<long>(r * n1_));
      std::copy(c.u_init.begin(), c.u_init.end(), V_.begin() + static_cast<long>(r * n1_));
    }
    acc_.assign(n1_, 0.0);
    acc_new_.assign(n1_, 0.0);
    cur_ = D_ - 1;
    compute_acc(cur_, acc_);
    if (c_.any_lag) {
      cmd_ = acc_;  // a lagged follower starts at its command, with a = 0 (equilibrium) unless perturbed
      cmd_new_.assign(n1_, 0.0);
      for (std::size_t i = 1; i < n1_; ++i)
        if (c_.lag[i] > 0) acc_[i] = c_.a_init[i];
    }
    if (c_.ring) acc_[0] = acc_[c_.n];
  }

  StepData initial() const {
    const double *x = row_x(cur_), *v = row_v(cur_);
    return {0.0, 0.0, x, v, acc_.data(), x, v, acc_.data(), n1_, c_.ring ? nullptr : &c_.leader};
  }
  const double* current_x() const { return row_x(cur_); }

  // The grid's steps are Ts to rounding; the update uses Ts itself, as the paper's scheme does.
  double attempt(double t, double h, double) {
    const double Ts = c_.settings.step;
    const std::size_t nxt = (cur_ + 1) % D_;
    const double *x = row_x(cur_), *v = row_v(cur_);
    double *xn = &X_[nxt * n1_], *vn = &V_[nxt * n1_];
    for (std::size_t i = 0; i < n1_; ++i) xn[i] = x[i] + Ts * v[i];
    for (std::size_t i = 1; i < n1_; ++i) vn[i] = v[i] + Ts * acc_[i];
    vn[0] = c_.leader.speed(t + h);
    if (c_.ring) {
      xn[0] = xn[c_.n] + c_.ring_length;
      vn[0] = vn[c_.n];
    }
    if (!c_.any_lag) {
      compute_acc(nxt, acc_new_);  // a[n + 1] for the next step, from the delayed rows
    } else {
      compute_acc(nxt, cmd_new_);
      for (std::size_t i = 1; i < n1_; ++i)
        acc_new_[i] = c_.lag[i] > 0 ? lag_euler(Ts, c_.lag[i], acc_[i], cmd_[i]) : cmd_new_[i];
    }
    if (c_.ring) acc_new_[0] = acc_new_[c_.n];
    t0_ = t;
    t1_ = t + h;
    return 0.0;
  }
  const double* new_x() const { return row_x((cur_ + 1) % D_); }
  const double* new_u() const { return row_v((cur_ + 1) % D_); }
  const double* new_a() const { return acc_new_.data(); }

  void commit(double) {
    prev_ = cur_;
    cur_ = (cur_ + 1) % D_;
    acc_.swap(acc_new_);
    cmd_.swap(cmd_new_);
  }
  // Euler's acceleration is constant over each step: the one at its start.
  StepData last_step() const {
    return {t0_,         t1_,         row_x(prev_),    row_v(prev_), acc_new_.data(),
            row_x(cur_), row_v(cur_), acc_new_.data(), n1_,          c_.ring ? nullptr : &c_.leader};
  }
  void after_accept(double) {}
  std::size_t history_rows() const { return D_; }
  void final_state(SimulationResult& r) const {
    r.final_position.assign(row_x(cur_), row_x(cur_) + n1_);
    r.final_speed.assign(row_v(cur_), row_v(cur_) + n1_);
  }

 private:
  const double* row_x(std::size_t r) const { return &X_[r * n1_]; }
  const double* row_v(std::size_t r) const { return &V_[r * n1_]; }

  // The accelerations at the row `at`, from the rows d_i steps before it.
  void compute_acc(std::size_t at, std::vector<double>& out) {
    for (std::size_t g = 0; g < dval_.size(); ++g) rows_[g] = ((at + D_ - dval_[g]) % D_) * n1_;
    out[0] = 0.0;
    c_.with_law([&](const auto& acc) {
      for (std::size_t i = 1; i < n1_; ++i) {
        const std::size_t r = rows_[dgroup_[i]];
        const double* xr = &X_[r];
        const double* vr = &V_[r];
        out[i] = acc(i, vr[i], vr[i - 1], xr[i], xr[i - 1], V_[at * n1_ + i]);
      }
    });
  }

  const SimContext& c_;
  std::size_t n1_;
  std::vector<std::size_t> dgroup_, dval_, rows_;
  std::size_t D_ = 0, cur_ = 0, prev_ = 0;
  std::vector<double> X_, V_, acc_, acc_new_;
  std::vector<double> cmd_, cmd_new_;  // with lag: the commands at the current and the new row
  double t0_ = 0.0, t1_ = 0.0;
};

}  // namespace

SimulationResult run_euler(const SimContext& c, Observer& obs) {
  EulerStepper st(c);
  // The paper's scheme has no partial step: validate_simulation made Ts divide the duration.
  const double Ts = c.settings.step;
  FixedGrid grid(static_cast<double>(std::llround(c.settings.duration / Ts)) * Ts, Ts);
  return integrate(c, st, grid, obs);
}

}  // namespace ccfm::detail
