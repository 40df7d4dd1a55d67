#include "ccfm/platoon.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "ccfm/error.hpp"
#include "ccfm/ranges.hpp"

namespace ccfm {

using namespace ranges;

Vehicle::Vehicle(double alpha_, double tau_, double headway_) : alpha(alpha_), tau(tau_), headway(headway_) {
  require_range("alpha", alpha, kAlphaMin, false, kAlphaMax, false);
  if (tau != 0.0) {
    try {
      require_range("tau", tau, kTauMinPositive, false, kTauMax, false);
    } catch (const ValidationError&) {
      throw ValidationError(
          "tau", format_number(tau),
          "must be 0 (no delay) or in [" + format_number(kTauMinPositive) + ", " + format_number(kTauMax) + "] s");
    }
  }
  require_range("headway", headway, kHeadwayMin, false, kHeadwayMax, false);
}

Platoon::Platoon(double m, double l, double kappa, std::vector<Vehicle> followers)
    : m_(m), l_(l), kappa_(kappa), followers_(std::move(followers)) {
  require_range("m", m_, kMMin, false, kMMax, false);
  require_range("l", l_, kLMin, false, kLMax, false);
  require_range("kappa", kappa_, 0.0, true, kKappaMax, false);
  if (followers_.empty())
    throw ValidationError("vehicle", "[]", "at least one follower ([[vehicle]] table) is required");
}

const Vehicle& Platoon::follower(std::size_t i) const {
  if (i < 1 || i > followers_.size())
    throw ValidationError("vehicle", std::to_string(i), "must be in [1, " + std::to_string(followers_.size()) + "]");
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
