// apply_overrides: the sweep's way to a point's scenario. The fast path covers
// the keys studies vary most (a GHR platoon's numbers); everything else goes
// through the parser, which is the definition of what an override means.
#include <charconv>
#include <cmath>
#include <memory>
#include <optional>
#include <variant>

#include "ccfm/core/error.hpp"
#include "ccfm/io/scenario.hpp"
#include "core/charconv.hpp"

namespace ccfm {

namespace {
std::optional<double> plain_number(const std::string& v) {
  if (v.empty()) return std::nullopt;
  const char* b = v.data();
  const char* e = b + v.size();
  if (*b == '+') ++b;
  double x = 0;
  const auto [ptr, ec] = detail::parse_double(b, e, x);
  if (ptr != e || ec != std::errc() || !std::isfinite(x)) return std::nullopt;
  return x;
}

// The vehicle index (0 for "*") and field of "vehicle.K.FIELD", if it is one the fast path sets.
struct VehicleKey {
  std::size_t index;
  double Vehicle::*field;
};
std::optional<VehicleKey> vehicle_key(const std::string& key, std::size_t n) {
  if (key.rfind("vehicle.", 0) != 0) return std::nullopt;
  const auto dot = key.find('.', 8);
  if (dot == std::string::npos) return std::nullopt;
  const std::string idx = key.substr(8, dot - 8), field = key.substr(dot + 1);
  std::size_t k = 0;
  if (idx != "*") {
    const auto [ptr, ec] = std::from_chars(idx.data(), idx.data() + idx.size(), k);
    if (ec != std::errc() || ptr != idx.data() + idx.size() || k < 1 || k > n || idx[0] == '0') return std::nullopt;
  }
  if (field == "alpha") return VehicleKey{k, &Vehicle::alpha};
  if (field == "tau") return VehicleKey{k, &Vehicle::tau};
  if (field == "headway") return VehicleKey{k, &Vehicle::headway};
  if (field == "actuator_lag") return VehicleKey{k, &Vehicle::actuator_lag};
  return std::nullopt;
}
}  // namespace

Scenario apply_overrides(const Scenario& base, const std::vector<Override>& overrides,
                         const std::filesystem::path& base_dir) {
  std::vector<Vehicle> vs = base.platoon.followers();
  double m = base.platoon.m(), l = base.platoon.l(), kappa = base.platoon.kappa();
  // Another law's keys come from its table, which the parser reads.
  // A ring re-solves its flow from the laws: the parse path.
  bool fast = base.platoon.other_law() == nullptr && !base.road.ring();
  for (const Override& o : overrides) {
    if (!fast) break;
    const std::optional<double> x = plain_number(o.value);
    const std::optional<VehicleKey> vk = vehicle_key(o.key, vs.size());
    if (!x || (!vk && o.key != "m" && o.key != "l" && o.key != "kappa")) {
      fast = false;
      break;
    }
    if (o.key == "m") m = *x;
    if (o.key == "l") l = *x;
    if (o.key == "kappa") kappa = *x;
    if (vk)
      for (std::size_t k = vk->index ? vk->index : 1; k <= (vk->index ? vk->index : vs.size()); ++k) {
        Vehicle v = vs[k - 1];
        v.*(vk->field) = *x;
        try {
          vs[k - 1] = Vehicle(v.alpha, v.tau, v.headway, v.actuator_lag);
        } catch (const ValidationError& e) {
          // Worded as the parser words an override's error: the key, the text given, the range.
          throw InputError("--set: vehicle." + std::to_string(k) + "." + e.field() + " = " + o.value + ": " +
                           e.allowed());
        }
      }
  }
  if (!fast) {
    // The base's own overrides are already in its TOML.
    Scenario s = parse_scenario(to_toml(base), base.source, overrides, base_dir);
    s.overrides = base.overrides;
    for (const Override& o : overrides) s.overrides.push_back(o.key + "=" + o.value);
    return s;
  }
  Scenario s = base;
  try {
    s.platoon = Platoon(m, l, kappa, std::move(vs));
  } catch (const ValidationError& e) {
    for (const Override& o : overrides)
      if (o.key == e.field()) throw InputError("--set: " + o.key + " = " + o.value + ": " + e.allowed());
    throw;
  }
  for (const Override& o : overrides) s.overrides.push_back(o.key + "=" + o.value);
  return s;
}

std::optional<double> scenario_number(const Scenario& s, const std::string& key) {
  const Platoon& p = s.platoon;
  if (key == "kappa") return p.kappa();
  if (key == "m") return p.m();
  if (key == "l") return p.l();
  if (key == "road.length" && s.road.ring()) return s.road.length;
  if (key.rfind("vehicle.", 0) != 0 || key.rfind("vehicle.*", 0) == 0) return std::nullopt;
  if (const std::optional<VehicleKey> vk = vehicle_key(key, p.size())) return p.follower(vk->index).*(vk->field);
  // A law's key: vehicle.K.KEY from the law's table.
  const auto dot = key.find('.', 8);
  std::size_t k = 0;
  const std::string idx = key.substr(8, dot == std::string::npos ? 0 : dot - 8);
  const auto [ptr, ec] = std::from_chars(idx.data(), idx.data() + idx.size(), k);
  const OtherLaw* law = p.other_law();
  if (!law || dot == std::string::npos || ec != std::errc() || ptr != idx.data() + idx.size() || k < 1 || k > p.size())
    return std::nullopt;
  const std::string field = key.substr(dot + 1);
  return std::visit(
      [&](const auto& lf) -> std::optional<double> {
        for (const auto& entry : lf.law.parameters())
          if (entry.key == field) return lf.params[k - 1].*(entry.member);
        return std::nullopt;
      },
      *law);
}

StudyCase study_case(const Scenario& s, const std::filesystem::path& base_dir) {
  StudyCase c{SimulationCase(s), s.uncertain, s.source, {}};
  // One copy of the scenario behind the builder, shared by its copies (a study's threads).
  auto base = std::make_shared<const Scenario>(s);
  c.build = [base, base_dir](const std::vector<Assignment>& assignments, bool for_simulation) {
    std::vector<Override> ov;
    ov.reserve(assignments.size());
    for (const Assignment& a : assignments) ov.push_back({a.key, a.value});
    Scenario point = apply_overrides(*base, ov, base_dir);
    if (for_simulation) validate_scenario_simulation(point);
    return SimulationCase(std::move(point));
  };
  return c;
}

}  // namespace ccfm
