#include "ccfm/platoon.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "ccfm/error.hpp"

namespace ccfm {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}

Vehicle::Vehicle(double alpha_, double tau_, double headway_)
    : alpha(alpha_), tau(tau_), headway(headway_) {
  require_range("alpha", alpha, 0.0, true, kInf, false);
  require_range("tau", tau, 0.0, false, kInf, false);
  require_range("headway", headway, 0.0, true, kInf, false);
}

Platoon::Platoon(double m, double l, double kappa, std::vector<Vehicle> followers)
    : m_(m), l_(l), kappa_(kappa), followers_(std::move(followers)) {
  require_range("m", m_, -2.0, false, 2.0, false);
  require_range("l", l_, 0.0, false, kInf, false);
  require_range("kappa", kappa_, 0.0, true, kInf, false);
  if (followers_.empty())
    throw ValidationError("vehicle", "[]", "at least one follower ([[vehicle]] table) is required");
}

const Vehicle& Platoon::follower(std::size_t i) const {
  if (i < 1 || i > followers_.size())
    throw ValidationError("vehicle", std::to_string(i),
                          "must be in [1, " + std::to_string(followers_.size()) + "]");
  return followers_[i - 1];
}

double Platoon::max_tau() const noexcept {
  double t = 0.0;
  for (const auto& v : followers_) t = std::max(t, v.tau);
  return t;
}

double Platoon::beta_star(std::size_t i, double U) const {
  const Vehicle& v = follower(i);
  return v.alpha * std::pow(U, m_) / std::pow(v.headway, l_);
}

}  // namespace ccfm
