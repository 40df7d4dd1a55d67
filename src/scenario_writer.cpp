// Scenario -> TOML, the inverse of the parser: what a run's provenance records,
// so that the resolved scenario (overrides applied) can be run again as it was.
#include <variant>

#include <fmt/format.h>

#include "ccfm/error.hpp"
#include "ccfm/scenario.hpp"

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
  out += fmt::format("m = {}\nl = {}\nkappa = {}\n\n[leader]\nprofile = \"{}\"\n", num(p.m()), num(p.l()),
                     num(p.kappa()), s.leader.name());
  std::visit(
      overloaded{
          [&](const ConstantSpeed& k) { out += "speed = " + num(k.speed) + "\n"; },
          [&](const ExponentialApproach& k) { out += "speed = " + num(k.speed) + "\nrate = " + num(k.rate) + "\n"; },
          [&](const SpeedStep& k) {
            out += "speed = " + num(k.speed) + "\ninitial_speed = " + num(k.initial_speed) + "\ntime = " + num(k.time) +
                   "\n";
          },
          [&](const SpeedDip& k) {
            out += "speed = " + num(k.speed) + "\ndepth = " + num(k.depth) + "\ntime = " + num(k.time) +
                   "\nduration = " + num(k.duration) + "\n";
          },
          [&](const SineSpeed& k) {
            out +=
                "speed = " + num(k.speed) + "\namplitude = " + num(k.amplitude) + "\nperiod = " + num(k.period) + "\n";
          },
          [&](const SpeedTable& k) { out += "file = " + quoted(k.file) + "\n"; },
      },
      s.leader.kind());
  const auto& vs = p.followers();
  for (std::size_t j = 0; j < vs.size();) {
    std::size_t run = 1;
    while (j + run < vs.size() && vs[j + run] == vs[j]) ++run;
    out += "\n[[vehicle]]\n";
    if (run > 1) out += "count = " + std::to_string(run) + "\n";
    out += "alpha = " + num(vs[j].alpha) + "\ntau = " + num(vs[j].tau) + "\nheadway = " + num(vs[j].headway) + "\n";
    if (vs[j].actuator_lag > 0) out += "actuator_lag = " + num(vs[j].actuator_lag) + "\n";
    j += run;
  }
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
  return out;
}

}  // namespace ccfm
