#include <algorithm>
#include <cmath>

#include "ccfm/core/error.hpp"
#include "ccfm/core/ranges.hpp"
#include "ccfm/model/laws/custom.hpp"

namespace ccfm::laws {

namespace {
constexpr std::array<double Custom::Params::*, Custom::kMaxParameters> kMembers{
    &Custom::Params::p0,  &Custom::Params::p1,  &Custom::Params::p2,  &Custom::Params::p3,
    &Custom::Params::p4,  &Custom::Params::p5,  &Custom::Params::p6,  &Custom::Params::p7,
    &Custom::Params::p8,  &Custom::Params::p9,  &Custom::Params::p10, &Custom::Params::p11,
    &Custom::Params::p12, &Custom::Params::p13, &Custom::Params::p14, &Custom::Params::p15};
const std::vector<std::string> kInputs{"s", "v", "dv", "v_now"};
}  // namespace

Custom::Custom() : Custom("0", {}) {}

Custom::Custom(std::string_view acceleration, std::vector<CustomParameter> parameters) {
  auto sh = std::make_shared<Shared>();
  if (parameters.size() > kMaxParameters)
    throw InputError("model.parameters: at most " + std::to_string(kMaxParameters) + " parameters, got " +
                     std::to_string(parameters.size()));
  std::vector<std::string> names = kInputs;
  for (const CustomParameter& p : parameters) {
    const std::string field = "model.parameters." + p.name;
    if (std::find(names.begin(), names.end(), p.name) != names.end())
      throw InputError(field + ": the name is taken (by an input s, v, dv, v_now or another parameter)");
    for (const char* key :
         {"tau", "headway", "actuator_lag", "count", "tanh", "exp", "log", "sqrt", "abs", "min", "max", "pow"})
      if (p.name == key) throw InputError(field + ": the name is taken (by a [[vehicle]] key or a function)");
    if (!(p.min <= p.max)) throw InputError(field + ": min must not exceed max");
    require_range(field + ".default", p.default_value, p.min, false, p.max, false);
    names.push_back(p.name);
  }
  sh->declared = std::move(parameters);
  for (std::size_t k = 0; k < sh->declared.size(); ++k) {
    const CustomParameter& p = sh->declared[k];
    sh->table.push_back({p.name, "", p.min, p.max, false, false, p.default_value, kMembers[k]});
  }
  sh->expression = Expression(acceleration, names);
  shared_ = std::move(sh);
}

EquilibriumSpacing Custom::equilibrium(const Params& p, double v) const {
  const auto f = [&](double s) { return acceleration(p, LawInputs<double>{s, v, 0.0, v}); };
  // A log grid over ccfm's spacings, 400 points: the first sign change from below.
  constexpr int kPoints = 400;
  const double lo = std::log(ranges::kHeadwayMin), hi = std::log(ranges::kHeadwayMax);
  double s0 = ranges::kHeadwayMin, f0 = f(s0);
  if (f0 == 0.0) return EquilibriumSpacing::at(s0);
  for (int k = 1; k < kPoints; ++k) {
    const double s1 = std::exp(lo + (hi - lo) * k / (kPoints - 1)), f1 = f(s1);
    if (f1 == 0.0) return EquilibriumSpacing::at(s1);
    if ((f0 < 0) != (f1 < 0) && std::isfinite(f0) && std::isfinite(f1)) {
      double a = s0, b = s1, fa = f0;
      for (int it = 0; it < 200 && b - a > 1e-15 * b; ++it) {
        const double m = 0.5 * (a + b), fm = f(m);
        if ((fm < 0) == (fa < 0))
          a = m, fa = fm;
        else
          b = m;
      }
      return EquilibriumSpacing::at(0.5 * (a + b));
    }
    s0 = s1, f0 = f1;
  }
  return EquilibriumSpacing::none();
}

}  // namespace ccfm::laws
