#pragma once
// The paper's matrices for the platoon (Secs. 3-4): apart from linear.hpp so that
// what reads the per-vehicle results does not bring in Eigen.
#include <Eigen/Dense>

#include "ccfm/model/platoon.hpp"

namespace ccfm {

/// Sec. 4's Taylor-linearised system B V' = A_s V (with kappa beta* as the gain).
struct SmallDelaySystem {
  Eigen::MatrixXd A_s, B;
  Eigen::MatrixXd dynamics() const;  // B^{-1} A_s
};
SmallDelaySystem small_delay_system(const Platoon& platoon, double U);
/// Sec. 3's no-delay dynamics matrix A (lower bidiagonal).
Eigen::MatrixXd no_delay_matrix(const Platoon& platoon, double U);

}  // namespace ccfm
