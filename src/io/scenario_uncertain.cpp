// Uncertain numbers in a scenario file: before the scenario is read, each
// `KEY = { ... }` that describes an interval or a distribution is parsed (with
// located errors), recorded, and replaced by its nominal value, so that every
// reader after this one sees plain numbers.
#include "ccfm/core/error.hpp"
#include "io/scenario_internal.hpp"

namespace ccfm::detail {

namespace {
using Field = UncertainParameter::Field;

UncertainValue read_spec(const toml::table& t, const std::string& key, ParseContext& ctx, const toml::table* origin) {
  TableReader r(t, key + ".", key + " (an interval or a distribution)", ctx, origin);
  r.allow({"distribution", "min", "max", "mean", "sd", "median", "sigma"});
  UncertainValue v;
  const toml::node* d = t.get("distribution");
  const std::string kind =
      d ? r.choice("distribution", {"uniform", "normal", "lognormal", "truncated_normal"}) : std::string("interval");
  auto need = [&](const char* k) {
    const auto x = r.maybe_number(k);
    if (!x)
      throw InputError(r.where_of("distribution") + key + "." + k + ": missing (required for " + kind +
                       (kind == "interval" ? ": { min = ..., max = ... }" : "") + ")");
    return *x;
  };
  auto forbid = [&](std::initializer_list<const char*> ks) {
    for (const char* k : ks)
      if (t.get(k))
        throw InputError(r.where_of(k) + key + "." + k + ": not a parameter of " + kind +
                         " (interval and uniform take min, max; normal mean, sd; lognormal median, sigma; "
                         "truncated_normal mean, sd, min, max)");
  };
  if (kind == "interval" || kind == "uniform") {
    forbid({"mean", "sd", "median", "sigma"});
    v = {kind == "interval" ? UncertainKind::Interval : UncertainKind::Uniform, need("min"), need("max")};
  } else if (kind == "normal") {
    forbid({"min", "max", "median", "sigma"});
    v = {UncertainKind::Normal, need("mean"), need("sd")};
  } else if (kind == "lognormal") {
    forbid({"min", "max", "mean", "sd"});
    v = {UncertainKind::LogNormal, need("median"), need("sigma")};
  } else {
    forbid({"median", "sigma"});
    v = {UncertainKind::TruncatedNormal, need("mean"), need("sd"), need("min"), need("max")};
  }
  try {
    v.validate();
  } catch (const ValidationError& e) {
    ctx.fail(e.under(key + "."));
  }
  return v;
}

// The key's own range check, at both ends of the range the analysis covers.
void check_support(const UncertainParameter& p, const UncertainValue& v, const std::string& key,
                   const std::string& where) {
  for (const double x : {v.lower(), v.upper()}) {
    try {
      require_valid(p, x);
    } catch (const ValidationError& e) {
      throw InputError(where + key + " = " + v.describe() + ": its " +
                       (v.bounded() ? "support" : "0.1%-99.9% quantile range") + " [" + format_number(v.lower()) +
                       ", " + format_number(v.upper()) + "] leaves the allowed range (" + e.allowed() + ")");
    }
  }
}

// If t[name] is an uncertain spec: record it as `proto` (for each vehicle in
// `vehicles`, or once with vehicle 0) and put its nominal value in its place.
void take(toml::table& t, const std::string& name, UncertainParameter proto, const std::string& key_prefix,
          const std::vector<std::size_t>& vehicles, ParseContext& ctx, const toml::table* origin,
          std::vector<UncertainParameter>& out) {
  toml::node* n = t.get(name);
  if (!n || !n->is_table()) return;
  const std::size_t first = vehicles.empty() ? 0 : vehicles.front();
  // The key as --set names it: "m", "leader.speed", "vehicle.3.tau".
  const std::string key = vehicles.empty() ? key_prefix + name : key_prefix + std::to_string(first) + "." + name;
  const std::string where = ctx.overridden.count(key) ? "--set: " : location(n->source());
  const UncertainValue v = read_spec(*n->as_table(), key, ctx, origin);
  check_support(proto, v, key, where);
  proto.value = v;
  if (vehicles.empty())
    out.push_back(proto);
  else
    for (std::size_t k : vehicles) {
      proto.vehicle = k;
      out.push_back(proto);
    }
  t.insert_or_assign(name, v.nominal());
}

UncertainParameter field(Field f) { return {f, 0, {}, {}, 0, 0, false, false}; }
}  // namespace

std::vector<UncertainParameter> extract_uncertain(toml::table& root, ParseContext& ctx, const OtherLaw* law) {
  std::vector<UncertainParameter> out;
  take(root, "m", field(Field::M), "", {}, ctx, nullptr, out);
  take(root, "l", field(Field::L), "", {}, ctx, nullptr, out);
  if (toml::table* lt = root.get_as<toml::table>("leader"))
    take(*lt, "speed", field(Field::LeaderSpeed), "leader.", {}, ctx, nullptr, out);
  if (toml::table* rt = root.get_as<toml::table>("road"))
    take(*rt, "length", field(Field::RoadLength), "road.", {}, ctx, nullptr, out);
  // The law's own keys, by its table (GHR's alpha is a field of its own).
  std::vector<UncertainParameter> law_keys;
  if (law)
    std::visit(
        [&](const auto& lf) {
          for (const auto& p : lf.law.parameters())
            law_keys.push_back({Field::LawKey, 0, {}, std::string(p.key), p.lo, p.hi, p.lo_open, p.hi_open});
        },
        *law);
  else
    law_keys.push_back(field(Field::Alpha));
  // Followers sharing one table (a `count` run) share a spec but draw independently.
  for (std::size_t j = 0; j < ctx.vehicle_src.size();) {
    std::size_t e = j + 1;
    while (e < ctx.vehicle_src.size() && ctx.vehicle_src[e] == ctx.vehicle_src[j]) ++e;
    std::vector<std::size_t> ks;
    for (std::size_t k = j; k < e; ++k) ks.push_back(k + 1);
    auto* t = const_cast<toml::table*>(ctx.vehicle_src[j]);  // points into this parse's own document
    for (const UncertainParameter& p : law_keys)
      take(*t, p.field == Field::LawKey ? p.name : "alpha", p, "vehicle.", ks, ctx, ctx.vehicle_orig[j], out);
    take(*t, "tau", field(Field::Tau), "vehicle.", ks, ctx, ctx.vehicle_orig[j], out);
    take(*t, "headway", field(Field::Headway), "vehicle.", ks, ctx, ctx.vehicle_orig[j], out);
    take(*t, "actuator_lag", field(Field::ActuatorLag), "vehicle.", ks, ctx, ctx.vehicle_orig[j], out);
    j = e;
  }
  // Platoon-wide first, then by vehicle and field: a stable order for the draws.
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.vehicle < b.vehicle; });
  return out;
}

}  // namespace ccfm::detail
