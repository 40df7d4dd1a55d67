#pragma once
// The platoon behind a leader: by default under the classical
// (Gazis-Herman-Rothery) law,
//   a_i(t) = kappa alpha_i u_i(t-tau_i)^m (u_{i-1} - u_i)(t-tau_i) / (x_{i-1} - x_i)(t-tau_i)^l,
// or under another law of the registry (model/laws/registry.hpp), kappa scaling it.
// Value types that validate themselves on construction.
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "ccfm/model/laws/registry.hpp"

namespace ccfm {

/// One follower: sensitivity alpha (s^-1 m^(l-m) ... model units), reaction
/// delay tau (s), equilibrium headway b (m) and actuator lag T (s): the car
/// reaches the commanded acceleration through T a' = a_cmd - a (T = 0: at once,
/// the paper's model).
struct Vehicle {
  double alpha;
  double tau;
  double headway;
  double actuator_lag = 0.0;
  /// Throws ValidationError (fields "alpha", "tau", "headway", "actuator_lag")
  /// unless alpha > 0, tau >= 0, headway > 0, actuator_lag >= 0, all finite.
  Vehicle(double alpha, double tau, double headway, double actuator_lag = 0.0);
  bool operator==(const Vehicle&) const = default;
};

class Platoon {
 public:
  /// m in [-2, 2], l >= 0, kappa > 0, at least one follower. Errors name the
  /// field ("m", "l", "kappa", "vehicle").
  Platoon(double m, double l, double kappa, std::vector<Vehicle> followers);
  /// A platoon under another law: `law` holds each follower's parameters (one
  /// per follower, each in its table's range: errors name "vehicle.I.KEY"),
  /// kappa scales the law's acceleration, and `followers` give the delays, the
  /// initial spacings (headway) and the lags (their alpha is not read). m = l = 0.
  Platoon(OtherLaw law, double kappa, std::vector<Vehicle> followers);
  /// The law when it is not GHR, else null.
  const OtherLaw* other_law() const noexcept { return law_ ? &*law_ : nullptr; }
  /// "ghr", or the other law's name.
  std::string law_name() const { return law_ ? ccfm::law_name(*law_) : std::string("ghr"); }
  /// Throws ValidationError (field "model.law") unless the law is GHR: `what`
  /// is written on the paper's closed forms and knows no other law yet.
  void require_ghr(const std::string& what) const;

  double m() const noexcept { return m_; }
  double l() const noexcept { return l_; }
  double kappa() const noexcept { return kappa_; }
  std::size_t size() const noexcept { return followers_.size(); }
  /// Follower i, 1-based as in the paper (vehicle 0 is the leader).
  const Vehicle& follower(std::size_t i) const;
  const std::vector<Vehicle>& followers() const noexcept { return followers_; }
  double max_tau() const noexcept;
  /// Whether any follower has an actuator lag (T > 0).
  bool has_lag() const noexcept;

  /// The spacing follower i holds in steady flow at speed U (m): its law's
  /// s*(U), or for GHR (a continuum of equilibria) its headway b. ValidationError
  /// (field "leader.speed") when the law has no positive one at U.
  double equilibrium_spacing(std::size_t i, double U) const;
  /// The same without throwing: the law's answer (Continuum for GHR).
  EquilibriumSpacing equilibrium(std::size_t i, double U) const;

  /// beta_i* = alpha_i U^m / b_i^l, the equilibrium coefficient at leader speed U.
  double beta_star(std::size_t i, double U) const;

  Platoon with_kappa(double kappa) const {
    return law_ ? Platoon(*law_, kappa, followers_) : Platoon(m_, l_, kappa, followers_);
  }

 private:
  double m_, l_, kappa_;
  std::vector<Vehicle> followers_;
  std::optional<OtherLaw> law_;
};

}  // namespace ccfm
