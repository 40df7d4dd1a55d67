// The ring's Runge-Kutta steppers (rk4 on a fixed grid, Dormand-Prince 5(4)
// with error control). On a ring car 1 follows car N, so a chain of cars
// without delay has no first car and stepper_rk.cpp's vehicle-by-vehicle order
// (each car after its predecessor's stages) does not exist: here each stage is
// taken for every car before the next. Column 0 of every row is car N's image
// one lap ahead (x_N + L), so car i reads its predecessor in column i - 1 as on
// an open road, and the breakdown checks and the observers see its spacing.
// The history is the cubic Hermite interpolant (4th order; DP5's continuous
// extension is not kept here), a delayed time never later than the newest row.
#include <algorithm>
#include <cmath>
#include <type_traits>
#include <utility>
#include <vector>

#include "ccfm/sim/history.hpp"
#include "sim/actuator_lag.hpp"
#include "sim/integrate.hpp"
#include "sim/sim_internal.hpp"
#include "sim/tableaux.hpp"

namespace ccfm::detail {

namespace {

template <class T>
class RingStepper {
 public:
  static constexpr int S = T::S;

  RingStepper(const SimContext& c, double first_step)
      : c_(c),
        n1_(c.n + 1),
        hist_(c.n + 1),
        X_(S * n1_),
        U_(S * n1_),
        A_(S * n1_),
        J_(S * n1_),
        xn_(n1_),
        un_(n1_),
        an_(n1_),
        cmd_(n1_, 0.0),
        cmd_new_(n1_, 0.0),
        hints_(c.taus.size(), 0),
        spans_(c.taus.size()) {
    // Before t = 0 every car moves at its initial speed; at t = 0 a second row
    // holds the right limit of the acceleration (the command from the delayed past).
    std::vector<double> x(n1_), zero(n1_, 0.0);
    if (c.tau_max > 0) {
      const double t0 = -(c.tau_max + first_step);
      for (std::size_t i = 0; i < n1_; ++i) x[i] = c.x_init[i] + c.u_init[i] * t0;
      hist_.push(t0, x.data(), c.u_init.data(), zero.data());
    }
    hist_.push(0.0, c.x_init.data(), c.u_init.data(), zero.data());
    std::vector<double> a(n1_, 0.0);
    c.with_law([&](const auto& acc) { commands(acc, 0.0, c.x_init.data(), c.u_init.data(), a.data()); });
    for (std::size_t i = 1; i < n1_; ++i)
      if (c.lag[i] > 0) cmd_[i] = std::exchange(a[i], c.a_init[i]);
    a[0] = a[c.n];
    hist_.push(0.0, c.x_init.data(), c.u_init.data(), a.data());
    // A law that reads v_now depends on the stage's own speed too, delayed or not.
    all_delayed_ = !c.reads_v_now && std::all_of(c.group.begin() + 1, c.group.end(), [](int g) { return g >= 0; });
  }

  double attempt(double t, double h, double tol) {
    return c_.with_law([&](const auto& acc) { return attempt_with(acc, t, h, tol); });
  }

  template <class Accel>
  double attempt_with(const Accel& acc, double t, double h, double tol) {
    const std::size_t L = hist_.size() - 1;
    const double *x = hist_.x(L), *u = hist_.u(L), *a = hist_.a(L);
    if constexpr (std::is_same_v<T, Rk4Tableau>) {
      if (all_delayed_ && !c_.any_lag) {
        // Every acceleration is known from the past (at t + h/2 and t + h): RK4
        // without its stages, as stepper_rk.cpp takes it for the open road.
        commands(acc, t + 0.5 * h, x, u, cmd_new_.data());
        commands(acc, t + h, x, u, an_.data());
        for (std::size_t i = 1; i < n1_; ++i) {
          const LagRow r = rk4_known(h, x[i], u[i], a[i], cmd_new_[i], an_[i]);
          xn_[i] = r.x;
          un_[i] = r.u;
        }
        mirror_ring_image(c_, xn_.data(), un_.data(), an_.data());
        return 0.0;
      }
    }
    // Stage 0 is the newest row: its acceleration, and with a lag its command.
    std::copy(x, x + n1_, X_.begin());
    std::copy(u, u + n1_, U_.begin());
    std::copy(a, a + n1_, A_.begin());
    for (std::size_t i = 1; i < n1_; ++i)
      if (c_.lag[i] > 0) J_[i] = (cmd_[i] - a[i]) / c_.lag[i];
    std::vector<double>& cmd = cmd_new_;  // the stage's commands, reused
    for (int k = 1; k < S; ++k) {
      double *Xk = &X_[k * n1_], *Uk = &U_[k * n1_], *Ak = &A_[k * n1_], *Jk = &J_[k * n1_];
      for (std::size_t i = 1; i < n1_; ++i) {
        double sx = 0.0, su = 0.0, sa = 0.0;
        for (int j = 0; j < k; ++j) {
          sx += T::A[k][j] * U_[j * n1_ + i];
          su += T::A[k][j] * A_[j * n1_ + i];
          sa += T::A[k][j] * J_[j * n1_ + i];
        }
        Xk[i] = x[i] + h * sx;
        Uk[i] = u[i] + h * su;
        if (c_.lag[i] > 0) Ak[i] = a[i] + h * sa;
      }
      Xk[0] = Xk[c_.n] + c_.ring_length;
      Uk[0] = Uk[c_.n];
      // With every car delayed the commands depend on the time alone: a stage
      // at the previous one's abscissa (RK4's second c = 1/2) has them already.
      if (!(all_delayed_ && k > 1 && T::c[k] == T::c[k - 1])) commands(acc, t + T::c[k] * h, Xk, Uk, cmd.data());
      for (std::size_t i = 1; i < n1_; ++i) {
        if (c_.lag[i] > 0)
          Jk[i] = (cmd[i] - Ak[i]) / c_.lag[i];
        else
          Ak[i] = cmd[i];
      }
    }
    double err = 0.0;
    for (std::size_t i = 1; i < n1_; ++i) {
      double bx = 0.0, bu = 0.0, ba = 0.0, ex = 0.0, eu = 0.0, ea = 0.0;
      for (int k = 0; k < S; ++k) {
        const std::size_t o = k * n1_ + i;
        bx += T::b[k] * U_[o];
        bu += T::b[k] * A_[o];
        ba += T::b[k] * J_[o];
        if constexpr (T::embedded) {
          ex += T::e[k] * U_[o];
          eu += T::e[k] * A_[o];
          ea += T::e[k] * J_[o];
        }
      }
      xn_[i] = x[i] + h * bx;
      un_[i] = u[i] + h * bu;
      if (c_.lag[i] > 0) an_[i] = a[i] + h * ba;
      if constexpr (T::embedded) {
        // Positions scaled by the spacing, speeds by max(1, |u|), accelerations by max(1, |a|).
        err = std::max(
            {err, std::abs(h * ex) / (tol * c_.headway[i]), std::abs(h * eu) / (tol * std::max(1.0, std::abs(u[i])))});
        if (c_.lag[i] > 0) err = std::max(err, std::abs(h * ea) / (tol * std::max(1.0, std::abs(a[i]))));
      }
    }
    mirror_ring_image(c_, xn_.data(), un_.data(), an_.data());
    // The new row's acceleration: the command at t + h (from the delayed past,
    // and for a car without delay from the new row itself).
    if (!(all_delayed_ && T::c[S - 1] == 1.0)) commands(acc, t + h, xn_.data(), un_.data(), cmd.data());
    for (std::size_t i = 1; i < n1_; ++i)
      if (!(c_.lag[i] > 0)) an_[i] = cmd[i];
    an_[0] = an_[c_.n];
    return err;
  }

  const double* new_x() const { return xn_.data(); }
  const double* new_u() const { return un_.data(); }
  const double* new_a() const { return an_.data(); }
  const double* current_x() const { return hist_.x(hist_.size() - 1); }

  void commit(double t1) {
    hist_.push(t1, xn_.data(), un_.data(), an_.data());
    cmd_.swap(cmd_new_);  // with a lag the new row's commands are the next step's stage 0
    hist_.drop_before(t1 - c_.tau_max);
  }
  void after_accept(double) {}
  StepData initial() const {
    const std::size_t L = hist_.size() - 1;
    return {0.0, 0.0, hist_.x(L), hist_.u(L), hist_.a(L), hist_.x(L), hist_.u(L), hist_.a(L), n1_, nullptr};
  }
  StepData last_step() const {
    const std::size_t L = hist_.size() - 1;
    return {hist_.time(L - 1), hist_.time(L), hist_.x(L - 1), hist_.u(L - 1), hist_.a(L - 1), hist_.x(L), hist_.u(L),
            hist_.a(L),        n1_,           nullptr};
  }
  std::size_t history_rows() const { return hist_.peak_size(); }
  void final_state(SimulationResult& r) const {
    const std::size_t L = hist_.size() - 1;
    r.final_position.assign(hist_.x(L), hist_.x(L) + n1_);
    r.final_speed.assign(hist_.u(L), hist_.u(L) + n1_);
  }

 private:
  // Every car's command at time s: from the history at s - tau_i, or for a car
  // without delay from the current states (xs, us), its predecessor in column i - 1.
  template <class Accel>
  void commands(const Accel& acc, double s, const double* xs, const double* us, double* out) {
    for (std::size_t g = 0; g < c_.taus.size(); ++g) spans_[g] = hist_.locate(s - c_.taus[g], hints_[g]);
    const History::Base hb = hist_.base();
    for (std::size_t i = 1; i < n1_; ++i) {
      const int g = c_.group[i];
      if (g < 0) {
        out[i] = acc(i, us[i], us[i - 1], xs[i], xs[i - 1]);
      } else {
        const History::Span& sp = spans_[static_cast<std::size_t>(g)];
        out[i] = acc(i, sp.u(hb, i), sp.u(hb, i - 1), sp.x(hb, i), sp.x(hb, i - 1), us[i]);
      }
    }
  }

  const SimContext& c_;
  std::size_t n1_;
  History hist_;
  std::vector<double> X_, U_, A_, J_;  // stage states, accelerations and (lag) a', stage-major
  std::vector<double> xn_, un_, an_;   // the attempted row
  std::vector<double> cmd_, cmd_new_;  // lagged cars' commands at the newest row; scratch for a stage's
  std::vector<std::size_t> hints_;     // per delay group, History::locate's
  std::vector<History::Span> spans_;
  bool all_delayed_ = false;  // every car's command depends on the delayed past alone
};

}  // namespace

SimulationResult run_ring_rk4(const SimContext& c, Observer& obs) {
  return run_fixed_grid<RingStepper<Rk4Tableau>>(c, obs);
}

SimulationResult run_ring_adaptive(const SimContext& c, Observer& obs) {
  return run_error_controlled<RingStepper<Dp5Tableau>>(c, obs);
}

}  // namespace ccfm::detail
