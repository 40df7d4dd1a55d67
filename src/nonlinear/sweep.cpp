#include "ccfm/nonlinear/sweep.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>

#include <nlohmann/json.hpp>

#include "ccfm/core/error.hpp"
#include "ccfm/core/parallel.hpp"
#include "ccfm/core/ranges.hpp"
#include "ccfm/sim/equilibrium.hpp"
#include "ccfm/sim/metrics.hpp"
#include "ccfm/sim/resources.hpp"
#include "core/json_optional.hpp"

namespace ccfm {

void validate_bifurcation_options(const BifurcationOptions& opt, double U) {
  require_range("perturbation", opt.perturbation, -U, false, ranges::kSpeedMax, false);
  if (opt.perturbation == 0.0)
    throw ValidationError("perturbation", "0", "must be non-zero: an unperturbed platoon at equilibrium never moves");
}

std::vector<double> parse_range(const std::string& text, const std::string& field) {
  const std::string shown = echo(text);
  auto bad = [&](const std::string& why) {
    return ValidationError(field, shown, "must be FROM:TO:COUNT (" + why + ")");
  };
  std::vector<std::string> parts;
  std::size_t from = 0;
  for (std::size_t colon; (colon = text.find(':', from)) != std::string::npos; from = colon + 1)
    parts.push_back(text.substr(from, colon - from));
  parts.push_back(text.substr(from));
  if (parts.size() != 3) throw bad("three parts separated by ':', got " + std::to_string(parts.size()));
  auto number = [&](const std::string& p, const char* name) {
    // strtod, not stod: stod refuses a subnormal such as 1e-320 as "out of range".
    errno = 0;
    char* end = nullptr;
    const double x = p.empty() || std::isspace(static_cast<unsigned char>(p[0])) ? 0.0 : std::strtod(p.c_str(), &end);
    if (p.empty() || end != p.c_str() + p.size()) throw bad(std::string(name) + " '" + echo(p) + "' is not a number");
    if (errno == ERANGE && std::abs(x) > 1) throw bad(std::string(name) + " '" + echo(p) + "' is out of range");
    if (!std::isfinite(x)) throw bad(std::string(name) + " must be finite");
    return x;
  };
  const double lo = number(parts[0], "FROM"), hi = number(parts[1], "TO");
  if (lo > hi) throw bad("FROM must be <= TO");
  long count = 0;
  std::size_t used = 0;
  try {
    count = std::stol(parts[2], &used);
  } catch (const std::logic_error&) {
    used = 0;
  }
  if (parts[2].empty() || used != parts[2].size() || count < 1 || count > 100000)
    throw bad("COUNT '" + echo(parts[2]) + "' must be an integer in [1, 100000]");
  std::vector<double> v;
  // TO - FROM overflows for ends near +-DBL_MAX: then the weighted mean of the
  // two ends, whose terms stay finite (the first form kept where it is finite,
  // so that existing grids keep their exact values).
  const bool wide = !std::isfinite(hi - lo);
  for (long k = 0; k < count; ++k) {
    const double t = count == 1 ? 0.0 : static_cast<double>(k) / static_cast<double>(count - 1);
    v.push_back(count == 1 ? lo
                : wide     ? (k + 1 == count ? hi : lo * (1 - t) + hi * t)
                           : lo + (hi - lo) * static_cast<double>(k) / static_cast<double>(count - 1));
  }
  return v;
}

SimulationCase bifurcation_case(const SimulationCase& s, std::size_t critical, double perturbation, bool paper) {
  // A ring's cars start in its uniform flow (its leader is not driven).
  SimulationCase r{s.platoon, LeaderProfile(ConstantSpeed{flow_speed(s)}), s.simulation, s.road};
  r.simulation.start = Start::Equilibrium;
  r.simulation.perturbation = Perturbation{critical, perturbation, 0.0};
  if (paper) {
    r.simulation.method = Method::Euler;
    r.simulation.step = 0.01;
  }
  return r;
}

double bifurcation_duration(const BoundaryAnalysis& ba, double kappa) {
  const double rate = ba.alpha_prime * std::abs(kappa - ba.kappa_cr);
  const double floor = std::max(60.0, 20.0 * ba.period);
  if (!(rate > 0)) return 2e4;
  return std::clamp(25.0 / rate, floor, 2e4);
}

double flow_speed(const SimulationCase& s) { return s.road.ring() ? s.road.speed : s.leader.final_speed(); }

std::vector<BifurcationPoint> bifurcation_sweep(const SimulationCase& s, const std::vector<double>& kappas,
                                                const BifurcationOptions& opt,
                                                const std::function<void(std::size_t, std::size_t)>& progress) {
  return bifurcation_sweep(
      s, s.road.ring() ? analyze_ring_boundary(s.platoon, s.road) : analyze_boundary(s.platoon, s.leader.final_speed()),
      kappas, opt, progress);
}

using detail::opt_json;

std::string bifurcation_point_text(const BifurcationPoint& p) {
  nlohmann::json peaks = nlohmann::json::array();
  for (const auto& [v, a] : p.critical_peaks) peaks.push_back({v, a});
  return nlohmann::json::array({p.kappa, p.peak_relative_speed, opt_json(p.window_amplitude), p.final_headway,
                                p.headway_shift, p.settled, p.duration, static_cast<int>(p.stop),
                                opt_json(p.predicted_amplitude), opt_json(p.predicted_peak),
                                opt_json(p.predicted_shift), peaks})
      .dump();
}

BifurcationPoint bifurcation_point_from_text(const std::string& text) {
  const nlohmann::json j = nlohmann::json::parse(text);
  BifurcationPoint p;
  p.kappa = j.at(0).get<double>();
  p.peak_relative_speed = j.at(1).get<double>();
  p.window_amplitude = detail::opt_from<double>(j.at(2));
  p.final_headway = j.at(3).get<double>();
  p.headway_shift = j.at(4).get<double>();
  p.settled = j.at(5).get<bool>();
  p.duration = j.at(6).get<double>();
  p.stop = static_cast<StopCause>(j.at(7).get<int>());
  p.predicted_amplitude = detail::opt_from<double>(j.at(8));
  p.predicted_peak = detail::opt_from<double>(j.at(9));
  p.predicted_shift = detail::opt_from<double>(j.at(10));
  for (const auto& e : j.at(11)) p.critical_peaks.emplace_back(e.at(0).get<std::size_t>(), e.at(1).get<double>());
  return p;
}

StudyEstimate estimate_bifurcation(const SimulationCase& s, const BoundaryAnalysis& ba,
                                   const std::vector<double>& kappas, const BifurcationOptions& opt) {
  StudyEstimate e(study_workers(opt.threads));
  SimulationCase sc = bifurcation_case(s, ba.critical_vehicle, opt.perturbation, opt.paper);
  for (const double kappa : kappas) {
    if (!s.simulation.duration_given) sc.simulation.duration = bifurcation_duration(ba, kappa);
    e.add_simulations(estimate_resources(sc), 1, false);
  }
  e.kept_bytes += static_cast<double>(kappas.size()) * 600.0;  // a point's row and JSON
  return e;
}

std::vector<BifurcationPoint> bifurcation_sweep(const SimulationCase& s, const BoundaryAnalysis& ba,
                                                const std::vector<double>& kappas, const BifurcationOptions& opt,
                                                const std::function<void(std::size_t, std::size_t)>& progress,
                                                PointExecutor* executor) {
  validate_bifurcation_options(opt, flow_speed(s));
  const std::size_t k = ba.critical_vehicle;
  // On a ring the normal form's amplitude is car 1's spacing's (ring_boundary.cpp);
  // the points measure its relative speed, the spacing's rate: omega0 times it to
  // the normal form's order.
  const double to_relative_speed = s.road.ring() ? ba.omega0 : 1.0;
  const SimulationCase base = bifurcation_case(s, k, opt.perturbation, opt.paper);
  validate_simulation(base);
  const double b = s.platoon.follower(k).headway;

  std::vector<BifurcationPoint> out(kappas.size());
  auto run_one = [&](std::size_t j) {
    SimulationCase sc{base.platoon.with_kappa(kappas[j]), base.leader, base.simulation, base.road};
    if (!s.simulation.duration_given) sc.simulation.duration = bifurcation_duration(ba, kappas[j]);
    if (s.platoon.m() == 0.0 && !s.platoon.other_law() && !s.road.ring()) {
      // With m = 0, v + kappa alpha G(headway(t - tau)) is conserved (G' = h^-l): choose the initial
      // headway so that the perturbed history lies on the level set of headway b exactly, not on
      // that of a nearby spacing with another kappa_cr.
      const Vehicle& veh = sc.platoon.follower(k);
      const double l = s.platoon.l(), v0 = -opt.perturbation;  // the relative speed over the history
      if (const auto h_at_minus_tau =
              headway_from_potential(l, headway_potential(l, veh.headway) - v0 / (kappas[j] * veh.alpha)))
        sc.simulation.perturbation->headway = *h_at_minus_tau + v0 * veh.tau - veh.headway;
    }
    MetricsObserver m(sc.platoon.size(), sc.simulation.epsilon, sc.simulation.duration, sc.simulation.window);
    const SimulationResult res = simulate(sc, m, opt.cancel);
    const VehicleMetrics& v = m.result().vehicles[k - 1];
    BifurcationPoint p;
    p.kappa = kappas[j];
    p.peak_relative_speed = v.peak_relative_speed;
    p.window_amplitude = v.window_amplitude;
    p.final_headway = v.final_headway;
    p.headway_shift = v.final_headway - b;
    p.settled = v.window_amplitude && *v.window_amplitude <= 0.01 * v.peak_relative_speed;
    p.stop = res.stop.cause;
    p.duration = sc.simulation.duration;
    if (ba.critical_vehicles.size() > 1)
      for (std::size_t c : ba.critical_vehicles)
        p.critical_peaks.emplace_back(c, m.result().vehicles[c - 1].peak_relative_speed);
    const double eps = kappas[j] - ba.kappa_cr;
    // Beyond its range the normal form predicts nothing meaningful (boundary.hpp): none is given.
    const bool in_range = ba.prediction_range && std::abs(eps) <= *ba.prediction_range;
    if (in_range && ba.amplitude_coefficient && ((ba.limit_cycle_side == "above") == (eps > 0)) && eps != 0)
      p.predicted_amplitude = to_relative_speed * *ba.amplitude_coefficient * std::sqrt(std::abs(eps));
    if (in_range && ba.peak_amplitude_slope && eps > 0) {
      p.predicted_peak = *ba.peak_amplitude_slope * eps;
      p.predicted_shift = *ba.headway_shift_slope * eps;
    }
    out[j] = p;
  };

  ThreadExecutor threads(opt.threads);
  (executor ? *executor : threads)
      .run(
          kappas.size(), run_one, [&](std::size_t j) { return bifurcation_point_text(out[j]); },
          [&](std::size_t j, const std::string& t) { out[j] = bifurcation_point_from_text(t); }, progress);
  return out;
}

}  // namespace ccfm
