// Scenario -> TOML, the inverse of the parser: what a run's provenance records,
// so that the resolved scenario (overrides applied) can be run again as it was.
#include <array>
#include <cmath>
#include <functional>
#include <unordered_map>
#include <variant>

#include <fmt/format.h>

#include "ccfm/core/error.hpp"
#include "ccfm/io/scenario.hpp"

namespace ccfm {

namespace {
std::string num(double x) { return format_number(x); }
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

// An uncertain number as the inline table the parser reads.
std::string spec_text(const UncertainValue& v) {
  switch (v.kind) {
    case UncertainKind::Interval: return "{ min = " + num(v.p1) + ", max = " + num(v.p2) + " }";
    case UncertainKind::Uniform:
      return "{ distribution = \"uniform\", min = " + num(v.p1) + ", max = " + num(v.p2) + " }";
    case UncertainKind::Normal:
      return "{ distribution = \"normal\", mean = " + num(v.p1) + ", sd = " + num(v.p2) + " }";
    case UncertainKind::LogNormal:
      return "{ distribution = \"lognormal\", median = " + num(v.p1) + ", sigma = " + num(v.p2) + " }";
    case UncertainKind::TruncatedNormal:
      return "{ distribution = \"truncated_normal\", mean = " + num(v.p1) + ", sd = " + num(v.p2) +
             ", min = " + num(v.p3) + ", max = " + num(v.p4) + " }";
  }
  return "?";
}

bool same(const UncertainValue* a, const UncertainValue* b) {
  if (!a || !b) return a == b;
  return a->kind == b->kind && a->p1 == b->p1 && a->p2 == b->p2 && a->p3 == b->p3 && a->p4 == b->p4;
}

using Field = UncertainParameter::Field;
using SpecOf = std::function<const UncertainValue*(Field, std::size_t)>;

void write_ghr_vehicles(std::string& out, const std::vector<Vehicle>& vs, const SpecOf& spec, bool headways) {
  auto val = [&](Field f, std::size_t vehicle, double x) {
    const UncertainValue* u = spec(f, vehicle);
    return u ? spec_text(*u) : num(x);
  };
  for (std::size_t j = 0; j < vs.size();) {
    std::size_t run = 1;
    // A run shares the values and the uncertain specs (then each still draws independently).
    auto same_specs = [&](std::size_t a, std::size_t b) {
      for (Field f : {Field::Alpha, Field::Tau, Field::Headway, Field::ActuatorLag})
        if (!same(spec(f, a + 1), spec(f, b + 1))) return false;
      return true;
    };
    while (j + run < vs.size() && vs[j + run] == vs[j] && same_specs(j, j + run)) ++run;
    out += "\n[[vehicle]]\n";
    if (run > 1) out += "count = " + std::to_string(run) + "\n";
    const std::size_t k = j + 1;
    out += "alpha = " + val(Field::Alpha, k, vs[j].alpha) + "\ntau = " + val(Field::Tau, k, vs[j].tau) + "\n";
    if (headways) out += "headway = " + val(Field::Headway, k, vs[j].headway) + "\n";
    if (vs[j].actuator_lag > 0 || spec(Field::ActuatorLag, k))
      out += "actuator_lag = " + val(Field::ActuatorLag, k, vs[j].actuator_lag) + "\n";
    j += run;
  }
}

// A custom law's expression and declared parameters, as the reader takes them.
void write_custom_law(std::string& out, const laws::Custom& law) {
  out += "acceleration = " + quoted(law.acceleration_text()) + "\n";
  if (law.declared().empty()) return;
  out += "\n[model.parameters]\n";
  for (const laws::CustomParameter& p : law.declared()) {
    out += p.name + " = { default = " + num(p.default_value);
    if (std::isfinite(p.min)) out += ", min = " + num(p.min);
    if (std::isfinite(p.max)) out += ", max = " + num(p.max);
    out += " }\n";
  }
}

// Another law's followers: its parameters by its table, then the delay, the
// headway (unless the law set it) and the lag, each as its uncertain spec where
// it has one. Runs of equal text share a table.
void write_law_vehicles(std::string& out, const Scenario& s, const OtherLaw& law, const SpecOf& spec,
                        const std::function<const UncertainValue*(const std::string&)>& key_spec) {
  const std::vector<Vehicle>& vs = s.platoon.followers();
  std::vector<bool> at_equilibrium(vs.size() + 1, false);
  for (const std::size_t k : s.headway_at_equilibrium) at_equilibrium.at(k) = true;
  std::visit(
      [&](const auto& lf) {
        auto body = [&](std::size_t j) {
          std::string b;
          auto val = [&](const UncertainValue* u, double x) { return u ? spec_text(*u) : num(x); };
          for (const auto& p : lf.law.parameters()) {
            const std::string key(p.key);
            b += key + " = " + val(key_spec("vehicle." + std::to_string(j + 1) + "." + key), lf.params[j].*p.member) +
                 "\n";
          }
          b += "tau = " + val(spec(Field::Tau, j + 1), vs[j].tau) + "\n";
          if (!at_equilibrium[j + 1] && !s.road.ring()) b += "headway = " + num(vs[j].headway) + "\n";
          if (vs[j].actuator_lag > 0 || spec(Field::ActuatorLag, j + 1))
            b += "actuator_lag = " + val(spec(Field::ActuatorLag, j + 1), vs[j].actuator_lag) + "\n";
          return b;
        };
        for (std::size_t j = 0; j < vs.size();) {
          const std::string text = body(j);
          std::size_t run = 1;
          while (j + run < vs.size() && body(j + run) == text) ++run;
          out += "\n[[vehicle]]\n";
          if (run > 1) out += "count = " + std::to_string(run) + "\n";
          out += text;
          j += run;
        }
      },
      law);
}

template <class... Ts>
struct overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
overloaded(Ts...) -> overloaded<Ts...>;
}  // namespace

std::string to_toml(const Scenario& s) {
  std::string out;
  const Platoon& p = s.platoon;
  // Uncertain numbers are written as their specs, others as values.
  // Each number's spec looked up by (vehicle, field), not by a scan of the list:
  // a platoon of 10^5 uncertain followers took 70 s here, quadratically.
  // A law's keys (by name, not a field) are looked up by their dotted key.
  constexpr std::size_t kFields = static_cast<std::size_t>(Field::RoadLength) + 1;
  std::vector<std::array<const UncertainValue*, kFields>> specs(p.size() + 1);
  std::unordered_map<std::string, const UncertainValue*> law_specs;
  for (const auto& u : s.uncertain) {
    const UncertainValue*& slot =
        u.field == Field::LawKey ? law_specs[u.key()] : specs.at(u.vehicle)[static_cast<std::size_t>(u.field)];
    if (!slot) slot = &u.value;  // the first, as a scan would find it
  }
  auto key_spec = [&](const std::string& key) -> const UncertainValue* {
    const auto it = law_specs.find(key);
    return it == law_specs.end() ? nullptr : it->second;
  };
  auto spec = [&](Field f, std::size_t vehicle) -> const UncertainValue* {
    return specs[vehicle][static_cast<std::size_t>(f)];
  };
  auto val = [&](Field f, std::size_t vehicle, double x) {
    const UncertainValue* u = spec(f, vehicle);
    return u ? spec_text(*u) : num(x);
  };
  auto speed = [&](double x) { return val(Field::LeaderSpeed, 0, x); };
  if (const OtherLaw* law = p.other_law()) {
    out += fmt::format("kappa = {}\n\n[model]\nlaw = {}\n", num(p.kappa()), quoted(law_name(*law)));
    if (const auto* custom = std::get_if<LawFollowers<laws::Custom>>(law)) write_custom_law(out, custom->law);
  } else
    out +=
        fmt::format("m = {}\nl = {}\nkappa = {}\n", val(Field::M, 0, p.m()), val(Field::L, 0, p.l()), num(p.kappa()));
  if (s.road.ring()) {
    // The ring's flow is solved again on reading; only GHR's speed is given.
    out += fmt::format("\n[road]\nkind = \"ring\"\nlength = {}\n", val(Field::RoadLength, 0, s.road.length));
    if (!p.other_law()) out += "speed = " + num(s.road.speed) + "\n";
  } else {
    out += fmt::format("\n[leader]\nprofile = \"{}\"\n", s.leader.name());
  }
  if (!s.road.ring())
    std::visit(overloaded{
                   [&](const ConstantSpeed& k) { out += "speed = " + speed(k.speed) + "\n"; },
                   [&](const ExponentialApproach& k) {
                     out += "speed = " + speed(k.speed) + "\nrate = " + num(k.rate) + "\n";
                   },
                   [&](const SpeedStep& k) {
                     out += "speed = " + speed(k.speed) + "\ninitial_speed = " + num(k.initial_speed) +
                            "\ntime = " + num(k.time) + "\n";
                   },
                   [&](const SpeedDip& k) {
                     out += "speed = " + speed(k.speed) + "\ndepth = " + num(k.depth) + "\ntime = " + num(k.time) +
                            "\nduration = " + num(k.duration) + "\n";
                   },
                   [&](const SineSpeed& k) {
                     out += "speed = " + speed(k.speed) + "\namplitude = " + num(k.amplitude) +
                            "\nperiod = " + num(k.period) + "\n";
                   },
                   // The final speed too (it equals the table's last row): a profile switched by
                   // --set on the written scenario needs it (it was lost, "leader.speed: missing").
                   [&](const SpeedTable& k) {
                     out += "file = " + quoted(k.file) + "\nspeed = " + speed(k.speed.back()) + "\n";
                   },
               },
               s.leader.kind());
  if (const OtherLaw* law = p.other_law())
    write_law_vehicles(out, s, *law, spec, key_spec);
  else
    write_ghr_vehicles(out, p.followers(), spec, !s.road.ring());
  const SimulationSettings& sim = s.simulation;
  out += fmt::format(
      "\n[simulation]\nduration = {}\nstep = {}\nmethod = \"{}\"\ntolerance = {}\nsample_every = {}\nepsilon = {}\n"
      "window = {}\nstart = \"{}\"\n",
      num(sim.duration), num(sim.step), to_string(sim.method), num(sim.tolerance), num(sim.sample_every),
      num(sim.epsilon), num(sim.window), to_string(sim.start));
  if (sim.output != TrajectoryFormat::Csv) out += "output = \"" + to_string(sim.output) + "\"\n";
  if (sim.perturbation) {
    out += fmt::format("\n[simulation.perturbation]\nvehicle = {}\nspeed = {}\nheadway = {}\n",
                       sim.perturbation->vehicle, num(sim.perturbation->speed), num(sim.perturbation->headway));
    if (sim.perturbation->acceleration != 0.0) out += "acceleration = " + num(sim.perturbation->acceleration) + "\n";
  }
  if (!s.uncertain.empty() || s.uncertainty.samples != UncertaintySettings{}.samples ||
      s.uncertainty.seed != UncertaintySettings{}.seed)
    out += fmt::format("\n[uncertainty]\nsamples = {}\nseed = {}\n", s.uncertainty.samples, s.uncertainty.seed);
  return out;
}

}  // namespace ccfm
