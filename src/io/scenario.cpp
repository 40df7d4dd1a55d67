#include "ccfm/io/scenario.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "ccfm/core/error.hpp"
#include "ccfm/core/expression.hpp"
#include "ccfm/core/ranges.hpp"
#include "io/input_file.hpp"
#include "io/scenario_internal.hpp"

namespace ccfm {

namespace fs = std::filesystem;

using namespace detail;

// The embedded default is examples/paper_platoon.toml, copied in at build time.
const std::string& default_scenario_toml() {
  static const std::string text =
#include "default_scenario.inc"
      ;
  return text;
}

namespace {

LeaderProfile read_leader(TableReader& r, const fs::path& base_dir, const ParseContext& ctx) {
  const std::string kind = r.choice("profile", {"constant", "exponential", "step", "dip", "sine", "table"});
  const auto& keys = profile_keys().at(kind);
  for (const char* k : keys) r.node(k);
  r.reject_unknown();
  auto build = [&](LeaderProfile::Kind k) {
    try {
      return LeaderProfile(std::move(k));
    } catch (const ValidationError& e) {
      ctx.fail(e);
    }
  };
  if (kind == "table") {
    const std::string expected = "the path of a CSV of time_s,speed_mps";
    const auto file = r.maybe_string("file", expected);
    if (!file)
      throw InputError(r.where_of("profile") + "leader.file: missing (required for profile \"table\": " + expected +
                       ")");
    if (file->empty())
      throw InputError(r.where_of("file") + "leader.file = \"\": must not be empty (" + expected + ")");
    if (holds_defused(*file))
      throw InputError(
          "leader.file: this build's TOML parser (toml++ 3.3) cannot read some non-ASCII characters "
          "in strings; rename the file or use a path without them");
    fs::path p(*file);
    if (p.is_relative()) p = base_dir / p;
    LeaderProfile profile = build(read_speed_table(p));
    const double last = profile.final_speed();
    // A speed written with another table (a resolved scenario's, then --set leader.file=...) is
    // that table's: only a speed given beside this file must agree with it.
    const bool other_table = ctx.overridden.count("leader.file") && !ctx.overridden.count("leader.speed");
    if (auto U = r.maybe_number("speed"); U && *U != last && !other_table)
      ctx.fail(ValidationError("leader.speed", format_number(*U),
                               "must equal the table's last speed " + format_number(last) +
                                   " m/s, or be omitted: a table profile's final speed is its last row (edit the "
                                   "table to change it)"));
    return profile;
  }
  const double U = r.required_number("speed");
  if (kind == "constant") return build(ConstantSpeed{U});
  if (kind == "exponential") return build(ExponentialApproach{U, r.number("rate", 10.0)});
  if (kind == "step") return build(SpeedStep{U, r.required_number("initial_speed"), r.number("time", 0.0)});
  if (kind == "dip")
    return build(SpeedDip{U, r.required_number("depth"), r.number("time", 10.0), r.number("duration", 5.0)});
  return build(SineSpeed{U, r.required_number("amplitude"), r.required_number("period")});
}

SimulationSettings read_simulation(TableReader& r, ParseContext& ctx, std::size_t followers) {
  using namespace ranges;
  SimulationSettings s;
  r.allow({"duration", "step", "method", "tolerance", "sample_every", "epsilon", "window", "start", "output",
           "perturbation"});
  auto read = [&](const char* key, double& field, double lo, bool lo_open, double hi) {
    field = r.number(key, field);
    try {
      require_range(std::string("simulation.") + key, field, lo, lo_open, hi, false);
    } catch (const ValidationError& e) {
      ctx.fail(e);
    }
  };
  s.duration_given = r.node("duration") != nullptr;
  read("duration", s.duration, 0, true, kTimeMax);
  read("step", s.step, 0, true, kTimeMax);
  read("tolerance", s.tolerance, kToleranceMin, false, kToleranceMax);
  // Unless given, the trajectory is sampled every 0.1 s, or every step if steps are longer.
  s.sample_every = std::max(s.sample_every, s.step);
  read("sample_every", s.sample_every, 0, true, kTimeMax);
  read("epsilon", s.epsilon, 0, true, kSpeedMax);
  read("window", s.window, 0, true, kTimeMax);
  s.method = static_cast<Method>(r.choice_index("method", method_names()));
  s.start = static_cast<Start>(r.choice_index("start", start_names()));
  s.output = static_cast<TrajectoryFormat>(r.choice_index("output", trajectory_format_names()));
  if (const toml::table* pt = r.subtable("perturbation")) {
    TableReader pr(*pt, "simulation.perturbation.", "[simulation.perturbation]", ctx);
    pr.allow({"vehicle", "speed", "headway", "acceleration"});
    Perturbation p;
    p.vehicle = static_cast<std::size_t>(pr.maybe_integer("vehicle", 1, static_cast<int64_t>(followers)).value_or(1));
    p.speed = pr.number("speed", 0.0);
    p.headway = pr.number("headway", 0.0);
    p.acceleration = pr.number("acceleration", 0.0);
    try {
      require_range("simulation.perturbation.speed", p.speed, -kSpeedMax, false, kSpeedMax, false);
      require_range("simulation.perturbation.headway", p.headway, -kHeadwayMax, false, kHeadwayMax, false);
      require_range("simulation.perturbation.acceleration", p.acceleration, -kAccelerationMax, false, kAccelerationMax,
                    false);
    } catch (const ValidationError& e) {
      ctx.fail(e);
    }
    s.perturbation = p;
  }
  return s;
}

// A law's parameters from one [[vehicle]] table, as its table lists them: each
// checked against its range, a missing one taking its default or reported.
template <Law L>
typename L::Params read_law_parameters(const L& law, TableReader& vr, const std::string& prefix,
                                       const ParseContext& ctx) {
  for (const auto& p : law.parameters()) vr.node(std::string(p.key));
  vr.allow({"tau", "headway", "actuator_lag", "count"});
  typename L::Params q{};
  for (const auto& p : law.parameters()) {
    const std::string key(p.key);
    const double x = p.default_value ? vr.number(key, *p.default_value) : vr.required_number(key);
    try {
      require_range(prefix + key, x, p.lo, p.lo_open, p.hi, p.hi_open);
    } catch (const ValidationError& e) {
      ctx.fail(e);
    }
    q.*p.member = x;
  }
  return q;
}

// [model] acceleration and [model.parameters] of a custom law; errors in the
// expression point at their column in the file.
laws::Custom read_custom_law(TableReader& mr, ParseContext& ctx) {
  const std::string expected =
      "an expression in s, v, dv, v_now and the [model.parameters], such as "
      "\"k1*(s - s0 - th*v) + k2*dv\"";
  const std::optional<std::string> text = mr.maybe_string("acceleration", expected);
  if (!text)
    throw InputError(mr.where_of("law") + "model.acceleration: missing (required for law = \"custom\": " + expected +
                     ")");
  std::vector<laws::CustomParameter> declared;
  if (const toml::table* pt = mr.subtable("parameters")) {
    TableReader pr(*pt, "model.parameters.", "[model.parameters]", ctx);
    for (auto&& [k, v] : *pt) {
      const std::string name(k.str());
      laws::CustomParameter p{name, 0.0};
      if (const toml::table* spec = v.as_table()) {
        pr.node(name);
        TableReader sr(*spec, "model.parameters." + name + ".", "model.parameters." + name, ctx);
        sr.allow({"default", "min", "max"});
        p.default_value = sr.required_number("default");
        p.min = sr.number("min", p.min);
        p.max = sr.number("max", p.max);
      } else {
        p.default_value = pr.required_number(name);
      }
      declared.push_back(p);
    }
  }
  try {
    return laws::Custom(*text, std::move(declared));
  } catch (const ExpressionError& e) {
    // The expression's column in the file: after the opening quote (exact for a string without escapes).
    const toml::node* n = mr.node("acceleration");
    toml::source_region at = n->source();
    if (at.begin.line > 0) at.begin.column += static_cast<toml::source_index>(e.column());
    throw InputError(location(at) + "model.acceleration = " + echo(*text, 200) + ": " + e.detail() + " (column " +
                     std::to_string(e.column()) + " of the expression)");
  } catch (const ValidationError& e) {
    ctx.fail(e);
  }
}

// Followers without a headway start at their law's equilibrium spacing at the
// platoon's start speed, so that the run starts in steady flow.
void place_at_equilibrium(const OtherLaw& law, const std::vector<std::size_t>& which, double speed,
                          std::vector<Vehicle>& followers, const ParseContext& ctx) {
  std::visit(
      [&](const auto& lf) {
        for (const std::size_t j : which) {
          const EquilibriumSpacing e = lf.law.equilibrium(lf.params[j], speed);
          const std::string field = "vehicle." + std::to_string(j + 1);
          const std::string why = std::string("no headway is given, and the ") + std::string(lf.law.kName) +
                                  " law's equilibrium spacing at the start speed " + format_number(speed) + " m/s ";
          if (e.kind != EquilibriumSpacing::Kind::Spacing)
            ctx.fail(ValidationError(field, "(no headway)",
                                     why + "does not exist (the speed is beyond what its "
                                           "parameters allow); give a headway"));
          if (!(e.spacing >= ranges::kHeadwayMin && e.spacing <= ranges::kHeadwayMax))
            ctx.fail(ValidationError(field, "(no headway)",
                                     why + "is " + format_number(e.spacing) + " m, not a spacing in [" +
                                         format_number(ranges::kHeadwayMin) + ", " +
                                         format_number(ranges::kHeadwayMax) + "] m; give a headway"));
          Vehicle& v = followers[j];
          v = Vehicle(v.alpha, v.tau, e.spacing, v.actuator_lag);
        }
      },
      law);
}

// [road]: kind = "open" (default) or "ring" with its length (m) and, under
// GHR only, the flow's speed (m/s).
struct RoadSpec {
  Road road;
  std::optional<double> speed;
};
RoadSpec read_road(TableReader& top, ParseContext& ctx) {
  RoadSpec r;
  const toml::table* t = top.subtable("road");
  if (!t) return r;
  TableReader rr(*t, "road.", "[road]", ctx);
  rr.allow({"kind", "length", "speed"});
  if (rr.choice("kind", {"open", "ring"}) == "open") {
    for (const char* k : {"length", "speed"})
      if (rr.node(k))
        throw InputError(rr.where_of(k) + "road." + k +
                         ": a ring's key; this road's kind is \"open\" (set kind = "
                         "\"ring\", or remove it)");
    return r;
  }
  r.road.kind = RoadKind::Ring;
  r.road.length = rr.required_number("length");
  if (!(r.road.length > 0)) ctx.fail(ValidationError("road.length", format_number(r.road.length), "must be > 0"));
  r.speed = rr.maybe_number("speed");
  if (r.speed && !(*r.speed >= ranges::kSpeedMin && *r.speed <= ranges::kSpeedMax))
    ctx.fail(ValidationError(
        "road.speed", format_number(*r.speed),
        "must be in [" + format_number(ranges::kSpeedMin) + ", " + format_number(ranges::kSpeedMax) + "]"));
  return r;
}

}  // namespace

namespace {
// toml++ reads floats with std::from_chars (src/io/toml.hpp), which refuses a
// literal below the smallest double; the stream it used before read it as 0,
// and the scenario reader then names such a value by its key, as written
// (TableReader::maybe_number). The literal's bytes, if this error is one, in
// `text`: the error points just past it.
// The literal of a "not representable" error, if this error is one.
std::optional<std::string> unrepresentable_literal(const toml::parse_error& e) {
  const std::string_view d = e.description(), head = "Error while parsing floating-point: '",
                         tail = "' is not representable in 64 bits";
  if (d.size() <= head.size() + tail.size() || d.substr(0, head.size()) != head ||
      d.substr(d.size() - tail.size()) != tail)
    return std::nullopt;
  return std::string(d.substr(head.size(), d.size() - head.size() - tail.size()));
}

std::optional<std::pair<std::size_t, std::size_t>> underflowing_literal(const std::string& text,
                                                                        const toml::parse_error& e) {
  const std::optional<std::string> found = unrepresentable_literal(e);
  if (!found) return std::nullopt;
  const std::string& literal = *found;
  errno = 0;
  const double v = std::strtod(literal.c_str(), nullptr);
  if (errno != ERANGE || std::abs(v) >= 1.0 || literal.size() < 3) return std::nullopt;  // overflow stays an error
  const std::size_t end = byte_of_position(text, e.source().begin);
  if (end == std::string::npos || end < literal.size() ||
      text.compare(end - literal.size(), literal.size(), literal) != 0)
    return std::nullopt;
  return std::pair{end - literal.size(), literal.size()};
}

// Such literals parse as "0.000" of their own length, so every column stays.
toml::table parse_toml(std::string text, const std::string& source) {
  if (auto halves = parse_toml_halves(text, source)) return std::move(*halves);
  for (;;) {
    try {
      return toml::parse(text, source);
    } catch (const toml::parse_error& e) {
      const auto at = underflowing_literal(text, e);
      if (!at) {
        // A number beyond the largest double is out of range, as docs/ranges.md says, not a syntax error.
        if (const auto literal = unrepresentable_literal(e))
          throw InputError(location(e.source()) + echo(*literal) + ": out of range: larger than the largest double");
        throw InputError(location(e.source()) + "TOML syntax error: " + echo(e.description(), 200));
      }
      text.replace(at->first, at->second, "0." + std::string(at->second - 2, '0'));
    }
  }
}
}  // namespace

Scenario parse_scenario(const std::string& text, const std::string& source, const std::vector<Override>& overrides,
                        const fs::path& base_dir) {
  toml::table root = parse_toml(defuse_toml_parser_trap(text), source);
  ParseContext ctx;
  ctx.source = source;
  for (std::size_t from = 0; from <= text.size();) {
    const std::size_t nl = std::min(text.find('\n', from), text.size());
    std::string_view line(text.data() + from, nl - from);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    ctx.lines.push_back(line);
    from = nl + 1;
  }
  for (const auto& o : overrides)
    if (o.key == "count") apply_count_override(root, o, ctx);
  expand_counts(root, ctx);
  for (const auto& o : overrides)
    if (o.key != "count") apply_override(root, o, ctx);
  drop_replaced_profile_keys(root, ctx);

  TableReader top(root, "", "the scenario's top level", ctx);
  top.allow({"m", "l", "kappa", "model", "road", "vehicle", "leader", "simulation", "uncertainty"});
  // The law first: its table says which of a vehicle's keys may be uncertain.
  std::optional<OtherLaw> law;
  if (const toml::table* mt = top.subtable("model")) {
    TableReader mr(*mt, "model.", "[model]", ctx);
    const std::string name = mr.choice("law", law_names());
    if (name == laws::Custom::kName) {
      mr.allow({"law", "acceleration", "parameters"});
      law = LawFollowers<laws::Custom>{read_custom_law(mr, ctx), {}};
    } else {
      mr.allow({"law"});
      law = other_law_named(name);
    }
  }
  std::vector<UncertainParameter> uncertain = extract_uncertain(root, ctx, law ? &*law : nullptr);
  const RoadSpec road = read_road(top, ctx);
  for (const UncertainParameter& u : uncertain)
    if (u.field == UncertainParameter::Field::Headway && (law || road.road.ring())) {
      const std::string key = u.key(), w = ctx.where_of(key);
      throw InputError((w.empty() ? echo(source, 200) + ": " : w) + key + " = " + u.value.describe() + ": " +
                       (road.road.ring() ? "a ring's spacings are its uniform flow's, L / N shared by the law"
                                         : "under [model] law = \"" + law_name(*law) +
                                               "\" the verdicts are at the law's own spacing s*(U), which an "
                                               "uncertain initial headway does not move") +
                       ": give a number");
    }
  if (law)
    for (const char* k : {"m", "l"})
      if (top.node(k))
        throw InputError(top.where_of(k) + k +
                         ": a parameter of the \"ghr\" law only; this scenario's [model] law = \"" + law_name(*law) +
                         "\" (remove it, or set law = \"ghr\")");
  const double m = top.number("m", 2.0), l = top.number("l", 1.0), kappa = top.number("kappa", 1.0);

  std::vector<Vehicle> followers;
  std::vector<std::size_t> at_equilibrium;  // followers whose headway is the law's s* (their index - 1)
  top.node("vehicle");                      // read through ctx.vehicle_src
  followers.reserve(ctx.vehicle_src.size());
  const toml::table* last = nullptr;
  for (std::size_t j = 0; j < ctx.vehicle_src.size(); ++j) {
    const toml::table* vt = ctx.vehicle_src[j];
    if (vt == last) {  // a `count` repeat: the same validated vehicle
      followers.push_back(followers.back());
      if (law) std::visit([](auto& lf) { lf.params.push_back(lf.params.back()); }, *law);
      if (!at_equilibrium.empty() && at_equilibrium.back() == j - 1) at_equilibrium.push_back(j);
      continue;
    }
    const std::string prefix = "vehicle." + std::to_string(j + 1) + ".";
    TableReader vr(*vt, prefix, "[[vehicle]] " + std::to_string(j + 1), ctx, ctx.vehicle_orig[j]);
    double a = 1.0;  // GHR's alpha; another law's parameters are its own
    if (law) {
      std::visit([&](auto& lf) { lf.params.push_back(read_law_parameters(lf.law, vr, prefix, ctx)); }, *law);
    } else {
      vr.allow({"alpha", "tau", "headway", "actuator_lag", "count"});
      a = vr.required_number("alpha");
    }
    const double t = vr.required_number("tau");
    // Under a law with a spacing policy the headway may be left to the law: set below, at s* of the start speed.
    const std::optional<double> given = vr.maybe_number("headway");
    if (given && road.road.ring())
      throw InputError(
          vr.where_of("headway") + prefix +
          "headway: not on a ring, where every car's spacing is the "
          "uniform flow's (the laws' equilibrium spacings summing to road.length; under GHR, road.length / "
          "N); remove it, and kick a car with [simulation.perturbation] headway");
    const double b = given ? *given : (law || road.road.ring()) ? 1.0 : vr.required_number("headway");
    if (!given && law) at_equilibrium.push_back(j);
    const double lag = vr.number("actuator_lag", 0.0);
    try {
      followers.emplace_back(a, t, b, lag);
    } catch (const ValidationError& e) {
      ctx.fail(e.under(prefix));
    }
    last = vt;
  }
  const toml::table* lt = top.subtable("leader");
  if (road.road.ring() && lt)
    throw InputError(top.where_of("leader") +
                     "[leader]: not on a ring, where every car follows the one ahead and car 1 follows car N "
                     "(there is no leader to prescribe); remove it, and give the flow by [road] length (and, under "
                     "GHR, speed)");
  if (!lt && !road.road.ring())
    throw InputError(echo(source, 200) + ": missing [leader] table (with at least `speed`)");
  const toml::table* st = top.subtable("simulation");

  // GHR's platoon is checked before the leader is read, as it always was; another
  // law's needs the start speed for the headways it sets.
  std::optional<Platoon> platoon;
  auto make_platoon = [&] {
    try {
      if (law)
        platoon.emplace(*law, kappa, std::move(followers));
      else
        platoon.emplace(m, l, kappa, std::move(followers));
    } catch (const ValidationError& e) {
      ctx.fail(e);
    }
  };
  if (!law) make_platoon();
  std::optional<LeaderProfile> leader;
  if (lt) {
    TableReader lr(*lt, "leader.", "[leader]", ctx);
    leader.emplace(read_leader(lr, base_dir, ctx));
  }

  SimulationSettings sim;
  if (st) {
    TableReader sr(*st, "simulation.", "[simulation]", ctx);
    sim = read_simulation(sr, ctx, ctx.vehicle_src.size());
  }
  Road road_out = road.road;
  if (road.road.ring()) {
    if (sim.start != Start::Equilibrium)
      throw InputError(ctx.where_of("simulation.start") + "simulation.start = \"" + to_string(sim.start) +
                       "\": a ring starts in its uniform flow (\"equilibrium\"); kick it with "
                       "[simulation.perturbation]");
    if (law) make_platoon();
    // The flow from the laws (or GHR's given speed); then each car at its spacing.
    try {
      const RingFlow flow = ring_flow(*platoon, road.road.length, road.speed);
      std::vector<Vehicle> cars = platoon->followers();
      for (std::size_t i = 0; i < cars.size(); ++i)
        cars[i] = Vehicle(cars[i].alpha, cars[i].tau, flow.spacing[i], cars[i].actuator_lag);
      platoon.emplace(platoon->other_law() ? Platoon(*platoon->other_law(), kappa, std::move(cars))
                                           : Platoon(m, l, kappa, std::move(cars)));
      road_out.speed = flow.speed;
      leader.emplace(ConstantSpeed{flow.speed});
    } catch (const ValidationError& e) {
      ctx.fail(e);
    }
    at_equilibrium.clear();
  } else if (law) {
    place_at_equilibrium(*law, at_equilibrium, start_speed(sim.start, *leader), followers, ctx);
    make_platoon();
  }
  UncertaintySettings unc;
  if (const toml::table* ut = top.subtable("uncertainty")) {
    TableReader ur(*ut, "uncertainty.", "[uncertainty]", ctx);
    ur.allow({"samples", "seed"});
    unc.samples = static_cast<std::size_t>(
        ur.maybe_integer("samples", UncertaintySettings::kMinSamples, UncertaintySettings::kMaxSamples)
            .value_or(10000));
    unc.seed = static_cast<std::uint64_t>(ur.maybe_integer("seed", 0, UncertaintySettings::kMaxSeed).value_or(1));
  }
  std::vector<std::string> applied;
  for (const auto& o : overrides) applied.push_back(o.key + "=" + o.value);
  std::map<std::string, std::string> origins;
  if (st)
    for (auto&& [k, v] : *st) {
      const std::string key = "simulation." + std::string(k.str());
      origins[key] = ctx.where_of(key);
      if (const toml::table* sub = v.as_table())  // simulation.perturbation.*
        for (auto&& [k2, v2] : *sub)
          origins[key + "." + std::string(k2.str())] = ctx.where_of(key + "." + std::string(k2.str()));
    }
  for (std::size_t& j : at_equilibrium) ++j;  // 1-based, as followers are named
  return Scenario{{std::move(*platoon), std::move(*leader), sim, road_out},
                  source,
                  std::move(applied),
                  std::move(uncertain),
                  unc,
                  std::move(origins),
                  std::move(at_equilibrium)};
}

void validate_scenario_simulation(const Scenario& s) {
  try {
    validate_simulation(s);
  } catch (const ValidationError& e) {
    const auto it = s.simulation_origins.find(e.field());
    if (it == s.simulation_origins.end() || it->second.empty()) throw;
    throw ValidationError(e.field(), e.value(), e.allowed(), it->second);
  }
}

Scenario load_scenario(const fs::path& path, const std::vector<Override>& overrides) {
  // 64 MiB: a million followers fit in a few lines with `count`.
  const std::string text = detail::read_input_file(path, "scenario file", 64ull << 20);
  return parse_scenario(text, path.string(), overrides, path.parent_path().empty() ? "." : path.parent_path());
}

Scenario default_scenario(const std::vector<Override>& overrides) {
  return parse_scenario(default_scenario_toml(), "<default>", overrides);
}

}  // namespace ccfm
