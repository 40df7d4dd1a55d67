#pragma once
// A law the user writes: [model] acceleration = "k1*(s - s0 - th*v) + k2*dv",
// an expression (core/expression.hpp) in s, v, dv, v_now and the parameters
// declared in [model.parameters], each set per vehicle in [[vehicle]]. The
// analyses evaluate it on dual numbers, so it is differentiated exactly. Its
// equilibrium is the first spacing s > 0 (from 1 mm up) where
// f(s, v, 0, v) changes sign, refined by bisection: the law's spacing policy.
#include <array>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "ccfm/core/expression.hpp"
#include "ccfm/model/law.hpp"

namespace ccfm::laws {

/// One declared parameter: its name, default and allowed range (inclusive; infinite when not given).
struct CustomParameter {
  std::string name;
  double default_value;
  double min = -std::numeric_limits<double>::infinity(), max = std::numeric_limits<double>::infinity();
};

class Custom {
 public:
  static constexpr std::string_view kName = "custom";
  static constexpr std::size_t kMaxParameters = 16;
  /// Up to 16 values, in the order of `declared()` (sorted by name, as the scenario's table is read).
  struct Params {
    double p0, p1, p2, p3, p4, p5, p6, p7, p8, p9, p10, p11, p12, p13, p14, p15;
  };
  /// The law "a = 0" with no parameters (what the registry starts from).
  Custom();
  /// ExpressionError for the expression; InputError for a bad parameter list
  /// (more than 16, a name used twice or taken by an input or a vehicle key,
  /// a default outside its range).
  Custom(std::string_view acceleration, std::vector<CustomParameter> parameters);

  std::span<const LawParameter<Params>> parameters() const { return shared_->table; }
  const std::vector<CustomParameter>& declared() const { return shared_->declared; }
  const std::string& acceleration_text() const { return shared_->expression.text(); }
  /// Whether the expression reads v_now (the own speed at t, undelayed).
  bool uses_v_now() const { return shared_->expression.uses(3); }

  template <class T>
  T acceleration(const Params& p, const LawInputs<T>& x) const {
    std::array<T, 4 + kMaxParameters> in;
    in[0] = x.s, in[1] = x.v, in[2] = x.dv, in[3] = x.v_now;
    const auto& table = shared_->table;
    for (std::size_t k = 0; k < table.size(); ++k) in[4 + k] = T(p.*(table[k].member));
    return shared_->expression.evaluate(in.data());
  }
  EquilibriumSpacing equilibrium(const Params& p, double v) const;
  /// The simulator's: one follower's acceleration, and at many points at once
  /// (Expression::evaluate_many, for the wavefront engine's chunks of steps: the
  /// interpreter's dispatch paid once per block). Both give acceleration's bits.
  struct Kernel {
    const Custom* law;
    Params params;
    std::array<double, kMaxParameters> values{};  // the parameters in the expression's order
    Kernel(const Custom& l, const Params& p) : law(&l), params(p) {
      const auto& table = l.shared_->table;
      for (std::size_t k = 0; k < table.size(); ++k) values[k] = p.*(table[k].member);
    }
    double operator()(const LawInputs<double>& x) const { return law->acceleration(params, x); }
    void many(std::size_t n, const double* s, const double* v, const double* dv, const double* v_now,
              double* out) const {
      const double* columns[4] = {s, v, dv, v_now};
      law->shared_->expression.evaluate_many(n, columns, values.data(), out);
    }
  };

 private:
  struct Shared {
    std::vector<CustomParameter> declared;
    std::vector<LawParameter<Params>> table;  // keys view `declared`'s names
    Expression expression;
  };
  std::shared_ptr<const Shared> shared_;
};

static_assert(Law<Custom>);

}  // namespace ccfm::laws
