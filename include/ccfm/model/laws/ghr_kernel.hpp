#pragma once
// The CCFM right-hand side, written once and generic in its number type so that
// the simulator evaluates it on doubles and the normal-form engine on dual
// numbers. With every term delayed by the follower's own tau:
//   a = kappa alpha u_self^m (u_lead - u_self) / (x_lead - x_self)^l
#include <cmath>

namespace ccfm {

/// x^e with the exponents the paper uses (integers in [-2, 2]) done by
/// multiplication: exact, and several times faster than pow in the hot loop.
class Power {
 public:
  explicit Power(double e) : e_(e) {
    if (e == 0)
      kind_ = Kind::Zero;
    else if (e == 1)
      kind_ = Kind::One;
    else if (e == 2)
      kind_ = Kind::Two;
    else if (e == -1)
      kind_ = Kind::MinusOne;
    else if (e == -2)
      kind_ = Kind::MinusTwo;
    else
      kind_ = Kind::General;
  }
  double exponent() const { return e_; }
  enum class Kind { Zero, One, Two, MinusOne, MinusTwo, General };
  Kind kind() const { return kind_; }

  template <class T>
  T operator()(const T& x) const {
    using std::pow;
    switch (kind_) {
      case Kind::Zero: return T(1.0);
      case Kind::One: return x;
      case Kind::Two: return x * x;
      case Kind::MinusOne: return T(1.0) / x;
      case Kind::MinusTwo: return T(1.0) / (x * x);
      case Kind::General: break;
    }
    return pow(x, e_);
  }

 private:
  double e_;
  Kind kind_;
};

/// Compile-time exponents for the hot loops: `with_power` calls f with one of
/// these, so that the power costs nothing in the common cases m, l in {0, 1, 2}.
namespace powers {
struct Zero {
  template <class T>
  T operator()(const T&) const {
    return T(1.0);
  }
};
struct One {
  template <class T>
  T operator()(const T& x) const {
    return x;
  }
};
struct Two {
  template <class T>
  T operator()(const T& x) const {
    return x * x;
  }
};
struct Any {
  Power p;
  template <class T>
  T operator()(const T& x) const {
    return p(x);
  }
};
}  // namespace powers

template <class F>
decltype(auto) with_power(const Power& p, F&& f) {
  switch (p.kind()) {
    case Power::Kind::Zero: return f(powers::Zero{});
    case Power::Kind::One: return f(powers::One{});
    case Power::Kind::Two: return f(powers::Two{});
    default: return f(powers::Any{p});
  }
}

/// The follower's acceleration from the (delayed) states of itself and its leader.
/// `gain` is kappa * alpha.
template <class T, class PM = Power, class PL = Power>
T ccfm_acceleration(double gain, const PM& m, const PL& l, const T& u_self, const T& u_lead, const T& x_self,
                    const T& x_lead) {
  return gain * m(u_self) * (u_lead - u_self) / l(x_lead - x_self);
}

/// G(h) with G'(h) = h^-l (log h for l = 1): for m = 0 the law is
/// a = kappa alpha d/dt G(h(t - tau)), so u - kappa alpha G(h(t - tau)) is
/// conserved. Generic like the law: the normal form evaluates it on Dual3.
template <class T>
T headway_potential(double l, const T& h) {
  using std::log;
  using std::pow;
  return l == 1.0 ? log(h) : pow(h, 1.0 - l) * T(1.0 / (1.0 - l));
}

}  // namespace ccfm
