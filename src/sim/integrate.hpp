#pragma once
// The row-by-row steppers under the one run loop (drive.hpp), in the way
// Boost.Odeint separates system, stepper, step-size control and observer:
// `integrate` runs one attempted step per unit of drive(), which owns
// cancellation and the end of the run; a Schedule decides where each step ends
// (a fixed grid, error control, the paper's Ts); a Stepper computes one step.
// A new method is a new Stepper or Schedule.
//
// Stepper: initial(), attempt(t, h, tol) -> error estimate (0 if none),
//   new_x/new_u/new_a() (the attempted row), current_x() (the last accepted
//   row), commit(t1), last_step(), after_accept(t1), history_rows(),
//   final_state(result).
// Schedule: more(t), next_end(t) -> end of the next step (nullopt: the step
//   size underflowed), accept(error, t1) -> false to retry, tolerance().
#include <algorithm>
#include <optional>
#include <string>
#include <vector>

#include "sim/drive.hpp"
#include "sim/sim_internal.hpp"

namespace ccfm::detail {

/// The times where some vehicle's solution is non-smooth: the leader's
/// breakpoints and the jumps at t = 0, carried down the platoon (round a ring) along the
/// coupling (vehicle v's jump at t reappears in v at t + tau_v and in v + 1 at
/// t + tau_{v+1}, one derivative higher), up to a jump in x^(5).
std::vector<double> discontinuities(const SimContext& c, double T);

/// A fixed step h on the grid k h, each grid step cut where it straddles a
/// discontinuity: across a kink neither RK4 nor the Hermite history keeps its
/// order (a delay of pi/7 s on a 0.01 s grid otherwise errs by 3% at the first
/// peak). With no discontinuities given it is the plain grid (the paper's Ts).
class FixedGrid {
 public:
  FixedGrid(double duration, double step, std::vector<double> cuts = {});
  bool more(double) const { return k_ <= steps_; }
  std::optional<double> next_end(double t);
  bool accept(double, double t1);
  double tolerance() const { return 0.0; }
  /// The last cut (-1 without any): past it the steps are the plain grid's.
  double last_cut() const { return cuts_.empty() ? -1.0 : cuts_.back(); }

 private:
  double T_, h_;
  std::size_t steps_, k_ = 1;  // grid points 1..steps_; k_ is the next one
  std::vector<double> cuts_;
  std::size_t next_cut_ = 0;
  double grid_end_ = 0.0;
};

/// Steps chosen by the embedded error estimate (the classical controller,
/// factor 0.9 err^-1/5 within [0.2, 5]), never longer than h_max, landing on
/// every discontinuity and on the duration.
class ErrorControl {
 public:
  ErrorControl(double duration, double h0, double h_max, double tol, std::vector<double> breakpoints);
  bool more(double t) const { return t < T_; }
  std::optional<double> next_end(double t);
  bool accept(double err, double t1);
  double tolerance() const { return tol_; }

 private:
  double T_, h_, h_max_, tol_;
  std::vector<double> bps_;
  std::size_t next_bp_ = 0;
};

/// drive()'s unit for the row-by-row steppers: one attempted step. The
/// Schedule says where it ends and whether it is accepted; an accepted row is
/// checked, then shown, a non-finite one not shown, a collision's shown and last.
template <class Stepper, class Schedule>
class StepByStep {
 public:
  StepByStep(const SimContext& c, Stepper& st, Schedule& sched, Observer& obs)
      : c_(c), st_(st), sched_(sched), obs_(obs) {}
  void start() { obs_.start(st_.initial()); }
  bool more() const { return sched_.more(t_); }
  bool advance(SimulationResult& res) {
    const std::optional<double> end = sched_.next_end(t_);
    if (!end) {
      res.stop = {StopCause::NonFinite, t_, 0, "step size underflow at t = " + std::to_string(t_) + " s"};
      return false;
    }
    const double t1 = *end;
    const double* x_prev = st_.current_x();
    const double err = st_.attempt(t_, t1 - t_, sched_.tolerance());
    if (!sched_.accept(err, t1)) {
      ++res.rejected_steps;
      return true;
    }
    const StopEvent ev = c_.check(t_, x_prev, t1, st_.new_x(), st_.new_u(), st_.new_a());
    if (ev.cause == StopCause::NonFinite) {
      res.stop = ev;
      return false;
    }
    st_.commit(t1);
    obs_.step(st_.last_step());
    st_.after_accept(t1);
    ++res.steps;
    res.final_time = t_ = t1;
    if (ev.cause == StopCause::Completed) return true;
    res.stop = ev;
    return false;
  }
  void interrupt(SimulationResult&) {}
  void finish(SimulationResult& res) {
    res.history_rows = st_.history_rows();
    st_.final_state(res);
  }

 private:
  const SimContext& c_;
  Stepper& st_;
  Schedule& sched_;
  Observer& obs_;
  double t_ = 0.0;
};

template <class Stepper, class Schedule>
SimulationResult integrate(const SimContext& c, Stepper& st, Schedule& sched, Observer& obs) {
  StepByStep<Stepper, Schedule> steps(c, st, sched, obs);
  return drive(c, steps, obs);
}

/// The fixed-step rk4 run and the adaptive (error-controlled) run of a
/// Runge-Kutta stepper built as Stepper(context, first step): the open road's
/// and the ring's take the same schedules.
template <class Stepper>
SimulationResult run_fixed_grid(const SimContext& c, Observer& obs) {
  Stepper st(c, c.settings.step);
  FixedGrid grid(c.settings.duration, c.settings.step, discontinuities(c, c.settings.duration));
  return integrate(c, st, grid, obs);
}

template <class Stepper>
SimulationResult run_error_controlled(const SimContext& c, Observer& obs) {
  const SimulationSettings& sim = c.settings;
  // A step no longer than the smallest delay keeps every delayed state in the past.
  const double h_max = c.tau_min_positive > 0 ? c.tau_min_positive : sim.duration;
  const double h0 = std::min(sim.step, h_max);
  Stepper st(c, h0);
  ErrorControl ctl(sim.duration, h0, h_max, sim.tolerance, discontinuities(c, sim.duration));
  return integrate(c, st, ctl, obs);
}

}  // namespace ccfm::detail
