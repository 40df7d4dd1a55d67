#include "ccfm/model/platoon.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "ccfm/core/error.hpp"
#include "ccfm/core/ranges.hpp"
#include "ccfm/model/laws/ghr.hpp"

namespace ccfm {

using namespace ranges;

namespace {
// 0, or within [lo, hi]: the two ways a delay-like time is given.
void require_zero_or_range(const char* field, double v, double lo, double hi, const char* meaning) {
  if (v == 0.0) return;
  try {
    require_range(field, v, lo, false, hi, false);
  } catch (const ValidationError&) {
    throw ValidationError(
        field, format_number(v),
        std::string("must be 0 (") + meaning + ") or in [" + format_number(lo) + ", " + format_number(hi) + "] s");
  }
}
}  // namespace

Vehicle::Vehicle(double alpha_, double tau_, double headway_, double lag_)
    : alpha(alpha_), tau(tau_), headway(headway_), actuator_lag(lag_) {
  require_range("alpha", alpha, kAlphaMin, false, kAlphaMax, false);
  require_zero_or_range("tau", tau, kTauMinPositive, kTauMax, "no delay");
  require_range("headway", headway, kHeadwayMin, false, kHeadwayMax, false);
  require_zero_or_range("actuator_lag", actuator_lag, kLagMinPositive, kLagMax, "no lag");
}

Platoon::Platoon(double m, double l, double kappa, std::vector<Vehicle> followers)
    : m_(m), l_(l), kappa_(kappa), followers_(std::move(followers)) {
  require_range("m", m_, kMMin, false, kMMax, false);
  require_range("l", l_, kLMin, false, kLMax, false);
  require_range("kappa", kappa_, kKappaMin, false, kKappaMax, false);
  if (followers_.empty())
    throw ValidationError("vehicle", "[]", "at least one follower ([[vehicle]] table) is required");
}

Platoon::Platoon(OtherLaw law, double kappa, std::vector<Vehicle> followers)
    : Platoon(0.0, 0.0, kappa, std::move(followers)) {
  std::visit(
      [&](const auto& lf) {
        if (lf.params.size() != followers_.size())
          throw ValidationError("vehicle", std::to_string(lf.params.size()),
                                "the law's parameters are given for " + std::to_string(lf.params.size()) +
                                    " followers, the platoon has " + std::to_string(followers_.size()));
        for (std::size_t i = 0; i < lf.params.size(); ++i)
          for (const auto& p : lf.law.parameters())
            require_range("vehicle." + std::to_string(i + 1) + "." + std::string(p.key), lf.params[i].*p.member, p.lo,
                          p.lo_open, p.hi, p.hi_open);
      },
      law);
  law_ = std::move(law);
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

bool Platoon::has_lag() const noexcept {
  return std::any_of(followers_.begin(), followers_.end(), [](const Vehicle& v) { return v.actuator_lag > 0; });
}

EquilibriumSpacing Platoon::equilibrium(std::size_t i, double U) const {
  static_cast<void>(follower(i));  // range-checks i
  if (!law_) return EquilibriumSpacing::continuum();
  return std::visit([&](const auto& lf) { return lf.law.equilibrium(lf.params[i - 1], U); }, *law_);
}

double Platoon::equilibrium_spacing(std::size_t i, double U) const {
  if (!law_) return follower(i).headway;
  const EquilibriumSpacing e = equilibrium(i, U);
  if (e.kind != EquilibriumSpacing::Kind::Spacing || !(e.spacing > 0))
    throw ValidationError("leader.speed", format_number(U),
                          "must be a speed at which vehicle " + std::to_string(i) + "'s " + law_name() +
                              " law has a positive equilibrium spacing (steady flow needs one)");
  return e.spacing;
}

void Platoon::require_ghr(const std::string& what) const {
  if (law_)
    throw ValidationError("model.law", "\"" + law_name() + "\"",
                          "must be \"ghr\" for " + what +
                              ", which is written on the GHR law's closed forms and "
                              "knows no other law yet");
}

double Platoon::beta_star(std::size_t i, double U) const {
  const Vehicle& v = follower(i);
  return laws::ghr_beta_star(v.alpha, m_, l_, U, v.headway);
}

}  // namespace ccfm
