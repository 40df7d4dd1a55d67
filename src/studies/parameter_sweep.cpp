#include "ccfm/studies/parameter_sweep.hpp"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "ccfm/core/error.hpp"
#include "ccfm/linear/law_analysis.hpp"
#include "ccfm/linear/linear.hpp"
#include "ccfm/linear/ring_analysis.hpp"
#include "ccfm/nonlinear/operating_range.hpp"
#include "ccfm/nonlinear/sweep.hpp"
#include "ccfm/sim/metrics.hpp"
#include "ccfm/sim/resources.hpp"
#include "core/json_optional.hpp"

namespace ccfm {

SweepAxis parse_sweep_axis(const std::string& spec, bool log) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size())
    throw InputError("--vary " + echo(spec) + ": expected KEY=FROM:TO:COUNT or KEY=V1,V2,...");
  SweepAxis a{spec.substr(0, eq), {}, log};
  const std::string rhs = spec.substr(eq + 1);
  if (rhs.find(':') != std::string::npos) {
    std::vector<double> v;
    try {
      v = parse_range(rhs, "--vary " + a.key);
    } catch (const ValidationError& e) {
      throw InputError(e.what());
    }
    if (log) {
      if (!(v.front() > 0))
        throw InputError("--log " + a.key + ": FROM = " + format_number(v.front()) +
                         " must be > 0 for geometric spacing");
      const std::size_t n = v.size();
      const double lo = std::log(v.front()), hi = std::log(v.back());
      for (std::size_t k = 0; k < n; ++k)
        v[k] = n == 1       ? v.front()
               : k + 1 == n ? v.back()
                            : std::exp(lo + (hi - lo) * static_cast<double>(k) / static_cast<double>(n - 1));
    }
    for (double x : v) a.values.push_back(format_number(x));
  } else {
    if (log) throw InputError("--log " + a.key + ": applies to a FROM:TO:COUNT axis, not a list of values");
    std::size_t from = 0;
    for (std::size_t comma; (comma = rhs.find(',', from)) != std::string::npos; from = comma + 1)
      a.values.push_back(rhs.substr(from, comma - from));
    a.values.push_back(rhs.substr(from));
    for (const auto& v : a.values)
      if (v.empty()) throw InputError("--vary " + echo(spec) + ": an empty value in the list");
  }
  return a;
}

std::size_t sweep_size(const std::vector<SweepAxis>& axes) {
  std::size_t n = 1;
  for (const auto& a : axes) {
    if (a.values.empty() || n > 10000000 / a.values.size())
      throw InputError("--vary: the grid has more than 1e7 points (split the study)");
    n *= a.values.size();
  }
  return n;
}

std::vector<std::string> sweep_point_values(const std::vector<SweepAxis>& axes, std::size_t j) {
  std::vector<std::string> v(axes.size());
  for (std::size_t a = axes.size(); a-- > 0;) {
    v[a] = axes[a].values[j % axes[a].values.size()];
    j /= axes[a].values.size();
  }
  return v;
}

void check_sweep_keys(const StudyCase& base, const std::vector<SweepAxis>& axes) {
  // Which keys a scenario has depends on another key's value only through
  // leader.profile (each profile its own keys): a key is tried under each
  // profile the grid visits, and refused only if none takes it.
  std::vector<std::vector<Assignment>> profiles{{}};
  for (const SweepAxis& a : axes)
    if (a.key == "leader.profile") {
      profiles.clear();
      for (const std::string& v : a.values) profiles.push_back({{a.key, v}});
    }
  for (const SweepAxis& a : axes) {
    if (a.key == "leader.profile" || a.values.empty()) continue;
    std::optional<std::string> refused;
    for (const std::vector<Assignment>& profile : profiles) {
      std::vector<Assignment> ov = profile;
      ov.push_back({a.key, a.values.front()});
      try {
        (void)base.build(ov, false);
      } catch (const KeyError& e) {
        refused = e.what();
        continue;
      } catch (const InputError&) {
        // The key has a place; only this value (or the profile's) is refused: a point's error.
      }
      refused.reset();
      break;
    }
    if (refused) {
      std::string why = *refused;
      if (why.rfind("--set: ", 0) == 0) why.erase(0, 7);
      if (why.rfind("--set ", 0) == 0) why.erase(0, 6);
      throw InputError("--vary " + echo(a.key) + ": no point of the grid can take this key: " + why);
    }
  }
}

StudyEstimate estimate_sweep(const StudyCase& base, const std::vector<SweepAxis>& axes, const SweepOptions& opt,
                             unsigned workers) {
  const double n = static_cast<double>(sweep_size(axes));
  const double followers = static_cast<double>(base.platoon.size());
  StudyEstimate e(workers);
  // The analysis of a point: about 2 us a follower (bench/microbench's sweep
  // rows), and its row kept until the files are written (CSV and JSON text, the result).
  e.cpu_seconds = n * (2e-5 + 2e-6 * followers);
  e.kept_bytes = n * 1500.0;
  if (!opt.simulate) return e;
  // A run's cost depends on the point only through [simulation] and the
  // delays (the history's length): the other axes repeat the same runs.
  std::vector<std::size_t> cost_axes;
  double combos = 1;
  for (std::size_t a = 0; a < axes.size(); ++a)
    if (axes[a].key.rfind("simulation.", 0) == 0 ||
        (axes[a].key.size() > 4 && axes[a].key.compare(axes[a].key.size() - 4, 4, ".tau") == 0)) {
      cost_axes.push_back(a);
      combos *= static_cast<double>(axes[a].values.size());
    }
  // Beyond 4096 combinations only their corners (each axis's first and last
  // value), the dearest of them standing for every point: an upper bound.
  const bool corners = combos > 4096;
  const std::size_t count =
      corners ? std::size_t{1} << std::min<std::size_t>(cost_axes.size(), 12) : static_cast<std::size_t>(combos);
  ResourceEstimate dearest = estimate_resources(base);
  bool any = false;
  for (std::size_t c = 0; c < count; ++c) {
    std::vector<Assignment> ov;
    std::size_t rest = c;
    for (std::size_t k = cost_axes.size(); k-- > 0;) {
      const SweepAxis& axis = axes[cost_axes[k]];
      const std::size_t size = corners ? 2 : axis.values.size();
      const std::size_t at = rest % size;
      rest /= size;
      ov.push_back({axis.key, corners && at == 1 ? axis.values.back() : axis.values[corners ? 0 : at]});
    }
    ResourceEstimate r;
    try {
      const SimulationCase point = ov.empty() ? SimulationCase(base) : base.build(ov, false);
      validate_simulation(point);
      r = estimate_resources(point);
    } catch (const InputError&) {
      continue;  // those points will be invalid rows: no run
    }
    if (corners) {
      if (!any || r.seconds > dearest.seconds) dearest.seconds = r.seconds, dearest.vehicle_steps = r.vehicle_steps;
      if (!any || r.history_bytes > dearest.history_bytes) dearest.history_bytes = r.history_bytes;
    } else {
      e.add_simulations(r, n / combos, false);
    }
    any = true;
  }
  if (corners) e.add_simulations(dearest, n, false);
  return e;
}

using detail::opt_from;
using detail::opt_json;

std::string sweep_result_text(const SweepResult& r) {
  return nlohmann::json::array({r.status, r.message, opt_json(r.regime), opt_json(r.beta_tau_max),
                                opt_json(r.locally_stable), opt_json(r.non_oscillatory), opt_json(r.string_stable),
                                opt_json(r.convergence_rate), opt_json(r.critical_vehicle), opt_json(r.peak_gain),
                                opt_json(r.settling_time), opt_json(r.peak_relative_speed), opt_json(r.min_headway),
                                opt_json(r.final_headway), opt_json(r.summary_vehicle), opt_json(r.platoon_min_headway),
                                opt_json(r.worst_speed), opt_json(r.worst_spacing), opt_json(r.needs_simulation)})
      .dump();
}

SweepResult sweep_result_from_text(const std::string& text) {
  const nlohmann::json j = nlohmann::json::parse(text);
  SweepResult r;
  r.status = j.at(0).get<std::string>();
  r.message = j.at(1).get<std::string>();
  r.regime = opt_from<std::string>(j.at(2));
  r.beta_tau_max = opt_from<double>(j.at(3));
  r.locally_stable = opt_from<bool>(j.at(4));
  r.non_oscillatory = opt_from<bool>(j.at(5));
  r.string_stable = opt_from<bool>(j.at(6));
  r.convergence_rate = opt_from<double>(j.at(7));
  r.critical_vehicle = opt_from<std::size_t>(j.at(8));
  r.peak_gain = opt_from<double>(j.at(9));
  r.settling_time = opt_from<double>(j.at(10));
  r.peak_relative_speed = opt_from<double>(j.at(11));
  r.min_headway = opt_from<double>(j.at(12));
  r.final_headway = opt_from<double>(j.at(13));
  r.summary_vehicle = opt_from<std::size_t>(j.at(14));
  r.platoon_min_headway = opt_from<double>(j.at(15));
  r.worst_speed = opt_from<double>(j.at(16));
  r.worst_spacing = opt_from<double>(j.at(17));
  r.needs_simulation = opt_from<bool>(j.at(18));
  return r;
}

namespace {
// GHR: the verdicts over the run, at the worst equilibrium it passes through.
std::optional<std::size_t> ghr_verdicts(const SimulationCase& s, SweepResult& r) {
  // The sweep reports the platoon's verdicts over the run (at the worst equilibrium
  // it passes through): the leader-amplification scan is not among them.
  PlatoonLinear lin;
  const OperatingRange range = analyze_operating_range(s, {.linear = LinearOptions{false}, .at_worst = &lin});
  r.status = "ok";
  r.worst_speed = range.worst_speed;
  r.needs_simulation = range.needs_simulation;
  r.locally_stable = range.locally_stable;
  r.non_oscillatory = range.non_oscillatory;
  r.string_stable = range.string_stable;
  r.critical_vehicle = range.critical_vehicle;
  // No equilibrium on the way (an m = 0 spacing that would close, u^m at rest for m < 0): no numbers there.
  const bool has_point = !range.spacing_at_worst.empty();
  if (!has_point) r.regime = "no equilibrium";
  if (has_point) r.worst_spacing = range.worst_spacing;
  Regime worst = Regime::NonOscillatory;
  double bt = 0, pg = 1;
  bool all_stable = has_point;
  for (const auto& v : lin.vehicles) {
    worst = std::max(worst, v.regime);
    bt = std::max(bt, v.beta_tau);
    if (v.peak_gain)
      pg = std::max(pg, *v.peak_gain);
    else
      all_stable = false;
  }
  if (has_point) {
    r.regime = describe(worst);
    r.beta_tau_max = bt;
    r.convergence_rate = lin.convergence_rate;
  }
  if (all_stable) r.peak_gain = pg;
  return range.critical_vehicle;
}

// Another law: the verdicts over the run (analyze_law_operating_range: every
// steady flow the leader's profile visits, each follower at its s*(v)), the
// regime and rates at the leader's final speed U.
std::optional<std::size_t> law_verdicts(const SimulationCase& s, SweepResult& r) {
  const double U = s.leader.final_speed();
  const PlatoonLawLinear lin = analyze_law_linear(s.platoon, U);
  const OperatingRange range = analyze_law_operating_range(s);
  r.status = "ok";
  r.worst_speed = range.worst_speed;
  r.needs_simulation = range.needs_simulation;
  r.locally_stable = range.locally_stable;
  r.non_oscillatory = range.non_oscillatory;
  r.string_stable = range.string_stable;
  r.critical_vehicle = lin.critical_vehicle;
  r.convergence_rate = lin.convergence_rate;
  if (std::isfinite(range.worst_spacing)) r.worst_spacing = range.worst_spacing;
  // The regime in words is the run's, as the verdicts; the peak gain the steady flow's at U.
  LoopAnalysis over_run;
  over_run.locally_stable = range.locally_stable;
  over_run.non_oscillatory = range.non_oscillatory;
  over_run.string_stable = range.string_stable;
  r.regime = range.spacing_at_worst.empty() ? std::string("no equilibrium") : describe(over_run);
  double pg = 1;
  bool all_stable = true;
  for (const VehicleLawLinear& v : lin.vehicles) {
    if (v.loop.peak)
      pg = std::max(pg, v.loop.peak->gain);
    else
      all_stable = false;
  }
  if (all_stable) r.peak_gain = pg;
  return lin.critical_vehicle ? lin.critical_vehicle : std::optional<std::size_t>(lin.slowest_vehicle);
}

// A ring: the closed loop's verdict at its uniform flow (ring_analysis.hpp).
// A ring has no leader to amplify: string stability and the peak gain stay empty.
std::optional<std::size_t> ring_verdicts(const SimulationCase& s, SweepResult& r) {
  const RingAnalysis a = analyze_ring(s.platoon, s.road);
  r.status = "ok";
  r.worst_speed = a.speed;
  double mean = 0.0;
  for (double x : a.spacing) mean += x / static_cast<double>(a.spacing.size());
  r.worst_spacing = mean;
  r.needs_simulation = false;
  r.locally_stable = a.locally_stable;
  r.non_oscillatory =
      a.locally_stable && std::abs(a.omega) <= kRealRootTolerance * std::max(1.0, std::abs(a.rightmost_root));
  r.convergence_rate = a.convergence_rate;
  r.regime = !a.locally_stable ? "unstable" : *r.non_oscillatory ? "stable, non-oscillatory" : "stable, oscillatory";
  return std::nullopt;
}

}  // namespace

SweepResult sweep_point(const StudyCase& base, const std::vector<SweepAxis>& axes, std::size_t j,
                        const SweepOptions& opt) {
  SweepResult r;
  if (opt.cancel && opt.cancel->load(std::memory_order_relaxed)) {
    r.status = to_string(StopCause::Interrupted);
    return r;
  }
  std::vector<Assignment> ov;
  const std::vector<std::string> values = sweep_point_values(axes, j);
  for (std::size_t a = 0; a < axes.size(); ++a) ov.push_back({axes[a].key, values[a]});
  std::optional<SimulationCase> s;
  try {
    s.emplace(base.build(ov, opt.simulate));
  } catch (const InputError& e) {
    r.status = "invalid";
    r.message = e.what();
    return r;
  }
  std::optional<std::size_t> critical;
  try {
    critical = s->road.ring()           ? ring_verdicts(*s, r)
               : s->platoon.other_law() ? law_verdicts(*s, r)
                                        : ghr_verdicts(*s, r);
  } catch (const InputError& e) {  // another law without a steady flow at this point's U
    r = SweepResult{};
    r.status = "invalid";
    r.message = e.what();
    return r;
  }
  if (opt.simulate) {
    const SimulationSettings& sim = s->simulation;
    MetricsObserver m(s->platoon.size(), sim.epsilon, sim.duration, sim.window);
    const SimulationResult res = simulate(*s, m, opt.cancel);
    r.status = to_string(res.stop.cause);
    r.message = res.stop.message;
    // A run that stopped at a vehicle (a collision) is summarised at that vehicle, not at the
    // linearly critical one, whose headway may never have come near zero.
    const std::size_t k =
        res.stop.cause != StopCause::Completed && res.stop.vehicle > 0 ? res.stop.vehicle : critical.value_or(1);
    const VehicleMetrics& v = m.result().vehicles[k - 1];
    r.summary_vehicle = k;
    double lowest = v.min_headway;
    for (const VehicleMetrics& w : m.result().vehicles) lowest = std::min(lowest, w.min_headway);
    r.platoon_min_headway = lowest;
    r.settling_time = v.settling_time;
    r.peak_relative_speed = v.peak_relative_speed;
    r.min_headway = v.min_headway;
    r.final_headway = v.final_headway;
  }
  return r;
}

std::vector<SweepResult> run_sweep(const StudyCase& base, const std::vector<SweepAxis>& axes, const SweepOptions& opt,
                                   PointExecutor& executor, const Progress& progress) {
  const std::size_t n = sweep_size(axes);
  std::vector<SweepResult> out(n);
  executor.run(
      n, [&](std::size_t j) { out[j] = sweep_point(base, axes, j, opt); },
      [&](std::size_t j) { return sweep_result_text(out[j]); },
      [&](std::size_t j, const std::string& text) { out[j] = sweep_result_from_text(text); }, progress);
  return out;
}

}  // namespace ccfm
