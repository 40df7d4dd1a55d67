#pragma once
// Butcher tableaux of the explicit Runge-Kutta steppers: classical RK4 and
// Dormand-Prince 5(4) with its embedded error weights and Hairer's 4th-order
// continuous extension. A new explicit method is one more struct here.
#include <array>

namespace ccfm::detail {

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
  static constexpr std::array<double, S> d{-12715105075.0 / 11282082432,  0,
                                           87487479700.0 / 32700410799,   -10690763975.0 / 1880347072,
                                           701980252875.0 / 199316789632, -1453857185.0 / 822651844,
                                           69997945.0 / 29380423};
  static constexpr std::array<double, S> e{35.0 / 384 - 5179.0 / 57600,
                                           0,
                                           500.0 / 1113 - 7571.0 / 16695,
                                           125.0 / 192 - 393.0 / 640,
                                           -2187.0 / 6784 + 92097.0 / 339200,
                                           11.0 / 84 - 187.0 / 2100,
                                           -1.0 / 40};
};

}  // namespace ccfm::detail
