#pragma once
// A delay differential equation x'(t) = F(x(t - tau_0), ..., x(t - tau_{J-1})) at
// an equilibrium, its right-hand side on Dual3 numbers so that the normal form
// (normal_form.hpp) takes its exact derivatives. Apart from the normal form so
// that the systems' builders (boundary.hpp) do not bring in Eigen.
#include <cstddef>
#include <functional>
#include <vector>

#include "ccfm/core/dual.hpp"

namespace ccfm {

struct DdeSystem {
  std::size_t n = 0;                // states
  std::vector<double> delays;       // tau_j >= 0 (tau_0 = 0 for the current state)
  std::vector<double> equilibrium;  // x*
  /// out[s] = F_s given x[j][s] = state s at t - tau_j.
  std::function<void(const std::vector<std::vector<Dual3>>& x, std::vector<Dual3>& out)> rhs;
};

}  // namespace ccfm
