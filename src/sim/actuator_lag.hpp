#pragma once
// The actuator lag as one component: the law's output is the *commanded*
// acceleration c, and a lagged follower's states (x, u, a) obey x' = u,
// u' = a, T a' = c - a. Here are its steps for each integrator (one explicit
// Runge-Kutta step for any tableau, RK4 written out, the paper's Euler update)
// and the extra state it adds to the normal form's systems. The steppers call
// these for lagged followers and keep their fast paths for the paper's model
// (a = c at once); the linear loop's lag lives in delay_loop.hpp.
#include <array>
#include <utility>
#include <vector>

#include "ccfm/numerics/normal_form.hpp"

namespace ccfm::detail {

template <class Tableau>
struct LagStep {
  static constexpr int S = Tableau::S;
  double x = 0, u = 0, a = 0;      // the new row
  double c_last = 0;               // the command at the last stage (c = 1: the new row's, FSAL)
  double ex = 0, eu = 0, ea = 0;   // embedded error estimates (0 without an embedded pair)
  double dx = 0, du = 0;           // the continuous extension's corrections of x and u
  std::array<double, S> X{}, U{};  // stage states, for a follower without delay behind
};

/// `command(k, X_k, U_k)` gives the command at stage k >= 1 (from delayed states,
/// or from the stage states when tau = 0); c0 is the command at the step's start.
template <class Tableau, class Command>
LagStep<Tableau> lag_step(double h, double T, double x, double u, double a, double c0, Command&& command) {
  constexpr int S = Tableau::S;
  LagStep<Tableau> r;
  std::array<double, S> A{}, C{}, J{};  // J_k = a' at stage k
  r.X[0] = x;
  r.U[0] = u;
  A[0] = a;
  C[0] = c0;
  J[0] = (c0 - a) / T;
  for (int k = 1; k < S; ++k) {
    double sx = 0.0, su = 0.0, sa = 0.0;
    for (int j = 0; j < k; ++j) {
      sx += Tableau::A[k][j] * r.U[j];
      su += Tableau::A[k][j] * A[j];
      sa += Tableau::A[k][j] * J[j];
    }
    r.X[k] = x + h * sx;
    r.U[k] = u + h * su;
    A[k] = a + h * sa;
    C[k] = command(k, r.X[k], r.U[k]);
    J[k] = (C[k] - A[k]) / T;
  }
  double bx = 0.0, bu = 0.0, ba = 0.0;
  for (int k = 0; k < S; ++k) {
    bx += Tableau::b[k] * r.U[k];
    bu += Tableau::b[k] * A[k];
    ba += Tableau::b[k] * J[k];
  }
  r.x = x + h * bx;
  r.u = u + h * bu;
  r.a = a + h * ba;
  r.c_last = C[S - 1];
  if constexpr (Tableau::embedded) {
    double ex = 0.0, eu = 0.0, ea = 0.0, dx = 0.0, du = 0.0;
    for (int k = 0; k < S; ++k) {
      ex += Tableau::e[k] * r.U[k];
      eu += Tableau::e[k] * A[k];
      ea += Tableau::e[k] * J[k];
      dx += Tableau::d[k] * r.U[k];
      du += Tableau::d[k] * A[k];
    }
    r.ex = h * ex;
    r.eu = h * eu;
    r.ea = h * ea;
    r.dx = h * dx;
    r.du = h * du;
  }
  return r;
}

/// Classical RK4 on a lagged follower whose commands at the step's start, middle
/// and end (c0, ch, c1) are known in advance (tau > 0): lag_step<Rk4Tableau>
/// written out, about 30 flops and no stage arrays, for the hot loop.
struct LagRow {
  double x, u, a;
};
inline LagRow lag_rk4_known(double h, double inv_T, double x, double u, double a, double c0, double ch, double c1) {
  const double j0 = inv_T * (c0 - a);
  const double a1 = a + 0.5 * h * j0, j1 = inv_T * (ch - a1);
  const double a2 = a + 0.5 * h * j1, j2 = inv_T * (ch - a2);
  const double a3 = a + h * j2, j3 = inv_T * (c1 - a3);
  return {x + h * u + h * h / 6.0 * (a + a1 + a2), u + h / 6.0 * (a + 2.0 * a1 + 2.0 * a2 + a3),
          a + h / 6.0 * (j0 + 2.0 * j1 + 2.0 * j2 + j3)};
}

/// The same step without a lag (the acceleration is the command): Simpson for
/// u, and x gains h u + h^2/6 (a0 + 2 a_half). Shared by both engines, so that
/// they agree bit for bit.
inline LagRow rk4_known(double h, double x, double u, double a0, double ah, double a1) {
  // h / 6 as h times a constant: two divisions a step were half of RK4's cost
  // over Euler's (a division's throughput is ~5 cycles; the rounding moves by an ulp).
  constexpr double sixth = 1.0 / 6.0;
  const double h6 = h * sixth;
  return {x + h * u + h * h6 * (a0 + 2.0 * ah), u + h6 * (a0 + 4.0 * ah + a1), a1};
}

/// The paper's Euler scheme extended by the lag: a[n + 1] = a[n] + Ts (c[n] - a[n]) / T.
inline double lag_euler(double Ts, double T, double a, double c) { return a + Ts * (c - a) / T; }

/// The system with its law's output for state `driven` reached through the lag:
/// one more state w with T w' = c - w, and the driven state follows w (T = 0: s).
inline DdeSystem with_actuator_lag(DdeSystem s, double T, std::size_t driven) {
  if (T == 0.0) return s;
  const std::size_t n = s.n;
  auto inner = s.rhs;
  s.n = n + 1;
  s.equilibrium.push_back(0.0);
  s.rhs = [=](const std::vector<std::vector<Dual3>>& x, std::vector<Dual3>& out) {
    std::vector<Dual3> c(n);
    inner(x, c);
    for (std::size_t k = 0; k < n; ++k) out[k] = c[k];
    out[n] = (c[driven] - x[0][n]) * Dual3(1.0 / T);
    out[driven] = x[0][n];
  };
  return s;
}

}  // namespace ccfm::detail
