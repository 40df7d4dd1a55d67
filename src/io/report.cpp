#include "ccfm/io/report.hpp"

#include <array>
#include <charconv>
#include <cmath>

#include <fmt/format.h>

#include "ccfm/core/error.hpp"
#include "ccfm/sim/equilibrium.hpp"
#include "ccfm/version.hpp"
#include "core/charconv.hpp"

namespace ccfm {

nlohmann::json to_json(std::optional<double> x) {
  if (!x || !std::isfinite(*x)) return nullptr;
  return *x;
}

nlohmann::json to_json(std::complex<double> z) { return {{"re", z.real()}, {"im", z.imag()}}; }

nlohmann::json provenance_json(const Scenario& s) {
  return {{"version", version}, {"scenario", to_toml(s)}, {"overrides", s.overrides}};
}

std::vector<std::pair<std::string, std::string>> provenance_attributes(const Scenario& s) {
  std::string overrides;
  for (const auto& o : s.overrides) overrides += (overrides.empty() ? "" : "\n") + o;
  return {{"Conventions", "CF-1.8"}, {"title", "ccfm trajectory (classical car-following model with reaction delays)"},
          {"ccfm_version", version}, {"source", s.source},
          {"scenario", to_toml(s)},  {"overrides", overrides}};
}

nlohmann::json vehicle_json(const VehicleLinear& v) {
  return {
      {"index", v.index},
      {"alpha", v.alpha},
      {"tau", v.tau},
      {"headway", v.headway},
      {"actuator_lag", v.actuator_lag},
      {"beta_star", v.beta_star},
      {"beta_tau", v.beta_tau},
      {"regime", describe(v.regime)},
      {"locally_stable", v.locally_stable},
      {"on_hopf_boundary", v.on_boundary},
      {"non_oscillatory", v.non_oscillatory},
      {"string_stable", v.string_stable},
      {"small_delay_stable", v.small_delay_stable},
      {"no_delay_eigenvalue", v.no_delay_eigenvalue},
      {"small_delay_eigenvalue", to_json(v.small_delay_eigenvalue)},
      {"kappa_cr", to_json(v.kappa_cr)},
      {"tau_cr", to_json(v.tau_cr_s)},
      {"alpha_cr", to_json(v.alpha_cr)},
      {"omega0", to_json(v.omega0_rad_s)},
      {"hopf_transversality", to_json(v.hopf_transversality)},
      {"paper_condition", {{"lhs", v.paper_condition_lhs}, {"rhs", to_json(v.paper_condition_rhs)}}},
      {"rightmost_root", to_json(v.rightmost_root)},
      {"convergence_rate", v.convergence_rate},
      {"tau_star", to_json(v.tau_star_s)},
      {"peak_gain", to_json(v.peak_gain)},
      {"peak_frequency", to_json(v.peak_frequency)},
      {"leader_amplification", to_json(v.leader_amplification)},
  };
}

nlohmann::json linear_json(const PlatoonLinear& r) {
  nlohmann::json vs = nlohmann::json::array();
  for (const auto& v : r.vehicles) vs.push_back(vehicle_json(v));
  return {
      {"vehicles", vs},
      {"platoon",
       {{"critical_vehicle", r.critical_vehicle},
        {"slowest_vehicle", r.slowest_vehicle},
        {"convergence_rate", r.convergence_rate},
        {"locally_stable", r.locally_stable},
        {"non_oscillatory", r.non_oscillatory},
        {"string_stable", r.string_stable}}},
  };
}

nlohmann::json linear_json(const PlatoonLinear& r, const OperatingRange& o) {
  nlohmann::json doc = linear_json(r);
  // The per-vehicle table is at the nominal equilibrium; the range at the ones the run visits.
  doc["platoon"]["equilibrium"] = "nominal";
  doc["platoon"]["operating_range"] = operating_range_json(o);
  return doc;
}

nlohmann::json operating_range_json(const OperatingRange& o) {
  nlohmann::json final_spacing = nullptr;
  if (!o.final_spacing.empty()) {
    final_spacing = nlohmann::json::array();
    for (const auto& h : o.final_spacing) final_spacing.push_back(to_json(h));
  }
  return {{"min_speed", o.min_speed},
          {"max_speed", o.max_speed},
          {"worst_point", {{"speed", o.worst_speed}, {"spacing", to_json(std::optional<double>(o.worst_spacing))}}},
          {"worst_rule", o.worst_rule},
          {"spacing_basis", to_string(o.basis)},
          {"final_spacing", final_spacing},
          {"critical_vehicle", o.critical_vehicle},
          {"worst_beta_tau", to_json(std::optional<double>(o.worst_beta_tau))},
          {"locally_stable", o.locally_stable},
          {"non_oscillatory", o.non_oscillatory},
          {"string_stable", o.string_stable},
          {"transient", o.transient},
          {"needs_simulation", o.needs_simulation},
          {"note", o.note}};
}

nlohmann::json ring_json(const RingAnalysis& r) {
  return {{"speed_mps", r.speed},
          {"spacing_m", r.spacing},
          {"locally_stable", r.locally_stable},
          {"critical_mode", r.critical_mode},
          {"rightmost_root", to_json(r.rightmost_root)},
          {"convergence_rate", r.convergence_rate},
          {"omega", r.omega},
          {"wave_speed_mps", to_json(r.wave_speed)},
          {"method", r.method},
          {"neutral_roots", r.neutral_roots}};
}

void add_ring(nlohmann::json& analysis, const RingAnalysis& r) {
  analysis["ring"] = ring_json(r);
  analysis["platoon"]["locally_stable"] = r.locally_stable;
}

nlohmann::json law_linear_json(const Platoon& p, const PlatoonLawLinear& r) {
  nlohmann::json vs = nlohmann::json::array();
  for (const VehicleLawLinear& v : r.vehicles) {
    nlohmann::json params = nlohmann::json::object();
    std::visit(
        [&](const auto& lf) {
          for (const auto& k : lf.law.parameters()) params[std::string(k.key)] = lf.params[v.index - 1].*k.member;
        },
        *p.other_law());
    const LoopAnalysis& l = v.loop;
    vs.push_back({
        {"index", v.index},
        {"parameters", params},
        {"tau", v.tau},
        {"actuator_lag", v.actuator_lag},
        {"headway", p.follower(v.index).headway},
        {"equilibrium_spacing", v.equilibrium_spacing},
        {"partials",
         {{"f_s", v.partials.s}, {"f_v", v.partials.v}, {"f_dv", v.partials.dv}, {"f_v_now", v.partials.v_now}}},
        {"rightmost_root", to_json(l.rightmost_root)},
        {"convergence_rate", l.convergence_rate},
        {"locally_stable", l.locally_stable},
        {"non_oscillatory", l.non_oscillatory},
        {"string_stable", l.string_stable},
        {"peak_gain", to_json(l.peak ? std::optional<double>(l.peak->gain) : std::nullopt)},
        {"peak_frequency", to_json(l.peak ? std::optional<double>(l.peak->frequency) : std::nullopt)},
        {"leader_amplification", to_json(v.leader_amplification)},
        {"kappa_cr", to_json(v.kappa_cr)},
        {"tau_cr", to_json(v.tau_cr)},
        {"omega0", to_json(v.omega0)},
        {"beta_star", nullptr},
        {"beta_tau", nullptr},
    });
  }
  return {
      {"law", r.law},
      {"vehicles", vs},
      {"platoon",
       {{"speed", r.speed},
        {"equilibrium", "law"},
        {"slowest_vehicle", r.slowest_vehicle},
        {"critical_vehicle", r.critical_vehicle ? nlohmann::json(*r.critical_vehicle) : nlohmann::json(nullptr)},
        {"convergence_rate", r.convergence_rate},
        {"locally_stable", r.locally_stable},
        {"non_oscillatory", r.non_oscillatory},
        {"string_stable", r.string_stable}}},
  };
}

nlohmann::json parameter_design_json(const ParameterDesign& r) {
  const auto intervals = [](const std::vector<std::pair<double, double>>& v) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& [a, b] : v) out.push_back({a, b});
    return out;
  };
  return {{"vehicle", r.vehicle},
          {"value", r.value},
          {"from", r.from},
          {"to", r.to},
          {"locally_stable", intervals(r.locally_stable)},
          {"non_oscillatory", intervals(r.non_oscillatory)},
          {"string_stable", intervals(r.string_stable)},
          {"fastest", to_json(r.fastest)},
          {"fastest_rate", to_json(r.fastest_rate)}};
}

namespace {
nlohmann::json boundary_keys(const BoundaryAnalysis& r) {
  nlohmann::json forced = nlohmann::json::array();
  for (const auto& f : r.forced_response) forced.push_back(to_json(f));
  return {
      {"equilibrium", "nominal"},
      {"critical_vehicle", r.critical_vehicle},
      {"kappa_cr", r.kappa_cr},
      {"omega0", r.omega0},
      {"period", r.period},
      {"c1", {{"re", r.c1.real()}, {"im", r.c1.imag()}}},
      {"c1_headway_convention", r.c1_convention},
      {"alpha_prime", r.alpha_prime},
      {"mu2", r.mu2},
      {"beta2", r.beta2},
      {"classification", to_string(r.classification)},
      {"headway_drift_coefficient", r.headway_drift_coefficient},
      {"mean_relative_speed_coefficient", r.mean_relative_speed_coefficient},
      {"g", r.g},
      {"headway_drifts", r.headway_drifts},
      {"amplitude_coefficient", to_json(r.amplitude_coefficient)},
      {"limit_cycle_side", r.limit_cycle_side.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.limit_cycle_side)},
      {"peak_amplitude_slope", to_json(r.peak_amplitude_slope)},
      {"headway_shift_slope", to_json(r.headway_shift_slope)},
      {"prediction_range", to_json(r.prediction_range)},
      {"critical_vehicles", r.critical_vehicles},
      {"forced_response", forced},
      {"resonant_vehicles", r.resonant_vehicles},
      {"explanation", r.explanation}};
}
}  // namespace

nlohmann::json boundary_json(const BoundaryAnalysis& r) {
  nlohmann::json doc = boundary_keys(r);
  if (r.ring_mode) {
    doc["road"] = "ring";
    doc["ring_mode"] = *r.ring_mode;
    doc["wave_speed_mps"] = to_json(r.wave_speed);
  }
  if (r.law != "ghr") {
    // Another law: its isolated equilibrium, and no continuum to drift along.
    doc["law"] = r.law;
    doc["equilibrium"] = "law";
    doc["critical_spacing"] = r.critical_spacing;
  }
  return doc;
}

nlohmann::json design_json(const DesignQuery& q, const SensitivityRanges& r) {
  return {{"tau", q.tau},
          {"speed", q.speed},
          {"headway", q.headway},
          {"m", q.m},
          {"l", q.l},
          {"kappa", q.kappa},
          {"actuator_lag", q.lag},
          {"non_oscillatory_alpha_max", r.non_oscillatory_max},
          {"string_stable_alpha_max", r.string_stable_max},
          {"stable_alpha_max", r.stable_max},
          {"fastest_alpha", r.fastest_alpha},
          {"fastest_rate", r.fastest_rate}};
}

namespace {
// One vehicle's entry of summary.json, in the sorted order of nlohmann's objects.
using VehicleFields = std::array<std::pair<const char*, nlohmann::json>, 9>;
VehicleFields vehicle_fields(const VehicleMetrics& v, std::optional<double> predicted) {
  return {{{"final_headway", v.final_headway},
           {"final_relative_speed", v.final_relative_speed},
           {"index", v.index},
           {"invariant_final_headway", to_json(predicted)},
           {"max_headway", v.max_headway},
           {"min_headway", v.min_headway},
           {"peak_relative_speed", v.peak_relative_speed},
           {"settling_time", to_json(v.settling_time)},
           {"window_amplitude", to_json(v.window_amplitude)}}};
}

// A number or null as nlohmann's serializer writes it (finite doubles by its
// own to_chars), without the serializer's cost per value (two thirds of it).
void append_scalar(std::string& out, const nlohmann::json& v) {
  char buf[64];
  if (v.is_number_float() && std::isfinite(v.get<double>()))
    out.append(buf, nlohmann::detail::to_chars(buf, buf + sizeof buf, v.get<double>()));
  else if (v.is_number_unsigned())
    out.append(buf, std::to_chars(buf, buf + sizeof buf, v.get<std::uint64_t>()).ptr);
  else
    out += v.dump();
}

// Everything but the vehicles (an empty array here) and the provenance (null).
nlohmann::json summary_of_run(const Scenario& s, const SimulationResult& r, const RunMetrics& m,
                              const std::vector<std::string>& warnings, double wall,
                              const std::vector<PlausibilityFlag>& flags) {
  std::vector<std::string> all = warnings;
  nlohmann::json fl = nlohmann::json::array();
  for (const PlausibilityFlag& f : flags) {
    all.push_back(f.message);
    fl.push_back({{"kind", to_string(f.kind)}, {"time", f.time}, {"vehicle", f.vehicle}, {"value", f.value}});
  }
  const auto& sim = s.simulation;
  nlohmann::json stop = nullptr;
  if (r.stop.cause != StopCause::Completed)
    stop = {{"cause", to_string(r.stop.cause)},
            {"time", r.stop.time},
            {"vehicle", r.stop.vehicle},
            {"message", r.stop.message}};
  return {{"scenario", s.source},
          {"method", to_string(sim.method)},
          {"step", sim.step},
          {"tolerance", sim.method == Method::Adaptive ? nlohmann::json(sim.tolerance) : nlohmann::json(nullptr)},
          {"duration", sim.duration},
          {"epsilon", sim.epsilon},
          {"window", sim.window},
          {"status", to_string(r.stop.cause)},
          {"stop", stop},
          {"final_time", r.final_time},
          {"steps", r.steps},
          {"rejected_steps", r.rejected_steps},
          {"history_rows", r.history_rows},
          {"wall_time_s", wall},
          {"vehicles", nlohmann::json::array()},
          {"platoon", {{"settling_time", to_json(m.platoon_settling_time)}}},
          {"warnings", all},
          {"flags", fl},
          {"provenance", nullptr}};
}
}  // namespace

nlohmann::json summary_json(const Scenario& s, const SimulationResult& r, const RunMetrics& m,
                            const std::vector<std::string>& warnings, double wall,
                            const std::vector<PlausibilityFlag>& flags) {
  nlohmann::json doc = summary_of_run(s, r, m, warnings, wall, flags);
  doc["provenance"] = provenance_json(s);
  nlohmann::json& vs = doc["vehicles"];
  const auto predicted = invariant_final_headways(s);
  for (const auto& v : m.vehicles) {
    nlohmann::json o = nlohmann::json::object();
    for (auto& [key, value] : vehicle_fields(v, predicted[v.index - 1])) o[key] = std::move(value);
    vs.push_back(std::move(o));
  }
  return doc;
}

SummaryPreamble summary_preamble(const Scenario& s) {
  std::string provenance = provenance_json(s).dump(2);
  // One level in: every newline of dump(2) is its own (strings escape theirs).
  std::string indented;
  indented.reserve(provenance.size() + provenance.size() / 16);
  for (const char c : provenance) {
    indented += c;
    if (c == '\n') indented += "  ";
  }
  return {std::move(indented), invariant_final_headways(s)};
}

std::string summary_text(const Scenario& s, const SummaryPreamble& pre, const SimulationResult& r, const RunMetrics& m,
                         const std::vector<std::string>& warnings, double wall,
                         const std::vector<PlausibilityFlag>& flags, const RingMetrics* ring) {
  nlohmann::json run = summary_of_run(s, r, m, warnings, wall, flags);
  if (ring) run["ring"] = ring_metrics_json(*ring);
  const std::string doc = run.dump(2);
  // The top level's own keys (nested ones are indented further; strings escape
  // newlines): its null provenance becomes the prepared one, its "[]" the array
  // of vehicles as dump(2) writes it one level in.
  const std::string pslot = "\n  \"provenance\": null", vslot = "\n  \"vehicles\": []";
  const std::size_t p_at = doc.find(pslot) + pslot.size() - 4, v_at = doc.find(vslot) + vslot.size() - 2;
  std::string text(doc, 0, p_at);
  text.reserve(doc.size() + pre.provenance.size() + 400 * m.vehicles.size());
  text.append(pre.provenance).append(doc, p_at + 4, v_at - p_at - 4);
  if (m.vehicles.empty()) return text.append(doc, v_at).append("\n");
  text += "[\n";
  const auto& predicted = pre.invariant_final_headways;
  for (std::size_t j = 0; j < m.vehicles.size(); ++j) {
    const VehicleMetrics& v = m.vehicles[j];
    text += j ? ",\n    {\n" : "    {\n";
    bool first = true;
    for (const auto& [key, value] : vehicle_fields(v, predicted[v.index - 1])) {
      text.append(first ? "      \"" : ",\n      \"").append(key).append("\": ");
      append_scalar(text, value);
      first = false;
    }
    text += "\n    }";
  }
  text += "\n  ]";
  text.append(doc, v_at + 2).append("\n");
  return text;
}

nlohmann::json ring_metrics_json(const RingMetrics& m) {
  nlohmann::json cars = nlohmann::json::array();
  for (const RingCarMetrics& c : m.cars)
    cars.push_back({{"index", c.index},
                    {"min_speed_mps", to_json(std::optional(c.min_speed))},
                    {"max_speed_mps", to_json(std::optional(c.max_speed))},
                    {"stops", c.stops}});
  return {{"window_start_s", m.window_start},
          {"samples", m.samples},
          {"jam", m.jam},
          {"speed_amplitude_mps", m.speed_amplitude},
          {"spacing_amplitude_m", m.spacing_amplitude},
          {"wave_speed_mps", to_json(m.wave_speed)},
          {"cars", cars}};
}

nlohmann::json bifurcation_point_json(const BifurcationPoint& p) {
  nlohmann::json peaks = nlohmann::json::array();
  for (const auto& [vehicle, peak] : p.critical_peaks)
    peaks.push_back({{"vehicle", vehicle}, {"peak_relative_speed", peak}});
  return {{"critical_peaks", peaks},
          {"kappa", p.kappa},
          {"peak_relative_speed", p.peak_relative_speed},
          {"window_amplitude", to_json(p.window_amplitude)},
          {"final_headway", p.final_headway},
          {"headway_shift", p.headway_shift},
          {"settled", p.settled},
          {"duration", p.duration},
          {"status", to_string(p.stop)},
          {"predicted_amplitude", to_json(p.predicted_amplitude)},
          {"predicted_peak", to_json(p.predicted_peak)},
          {"predicted_shift", to_json(p.predicted_shift)}};
}

nlohmann::json bifurcation_json(const Scenario& s, const BoundaryAnalysis& ba, const BifurcationOptions& opt,
                                const std::vector<BifurcationPoint>& points) {
  nlohmann::json arr = nlohmann::json::array();
  for (const auto& p : points) arr.push_back(bifurcation_point_json(p));
  return {{"scenario", s.source},
          {"critical_vehicle", ba.critical_vehicle},
          {"critical_vehicles", ba.critical_vehicles},
          {"kappa_cr", ba.kappa_cr},
          {"classification", to_string(ba.classification)},
          {"paper_procedure", opt.paper},
          {"perturbation", opt.perturbation},
          {"duration", s.simulation.duration_given ? nlohmann::json(s.simulation.duration) : nlohmann::json(nullptr)},
          {"points", arr},
          {"provenance", provenance_json(s)}};
}

namespace {
// A value as given on the command line: a JSON number when it is one, else a string.
nlohmann::json given_value(const std::string& text) {
  const char* b = text.data();
  const char* e = b + text.size();
  double x = 0;
  const auto [ptr, ec] = detail::parse_double(b, e, x);
  return ptr == e && ec == std::errc() && std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(text);
}

// One CSV field, quoted (RFC 4180) when it holds a comma, a quote or a line break.
std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// The results as (column, JSON value) pairs, in sweep_columns' order.
std::vector<std::pair<std::string, nlohmann::json>> sweep_cells(const SweepResult& r, const SweepOptions& opt) {
  auto o = [](const auto& x) { return x ? nlohmann::json(*x) : nlohmann::json(nullptr); };
  std::vector<std::pair<std::string, nlohmann::json>> c{
      {"status", r.status},
      {"message", r.message},
      {"regime", o(r.regime)},
      {"beta_tau_max", o(r.beta_tau_max)},
      {"locally_stable", o(r.locally_stable)},
      {"non_oscillatory", o(r.non_oscillatory)},
      {"string_stable", o(r.string_stable)},
      {"convergence_rate", o(r.convergence_rate)},
      {"critical_vehicle", o(r.critical_vehicle)},
      {"peak_gain", o(r.peak_gain)},
      {"worst_speed", o(r.worst_speed)},
      {"worst_spacing", o(r.worst_spacing)},
      {"needs_simulation", o(r.needs_simulation)},
  };
  if (opt.simulate) {
    c.emplace_back("summary_vehicle", o(r.summary_vehicle));
    c.emplace_back("settling_time", o(r.settling_time));
    c.emplace_back("peak_relative_speed", o(r.peak_relative_speed));
    c.emplace_back("min_headway", o(r.min_headway));
    c.emplace_back("final_headway", o(r.final_headway));
    c.emplace_back("platoon_min_headway", o(r.platoon_min_headway));
  }
  return c;
}
}  // namespace

namespace {
nlohmann::json probability_json(const Probability& p) {
  return {{"estimate", p.estimate}, {"ci_low", p.ci_low}, {"ci_high", p.ci_high}, {"failures", p.failures}};
}
// The failure each criterion's probability is of.
const char* failure_name(int c) {
  static const char* names[] = {"locally_unstable", "oscillatory", "string_unstable"};
  return names[c];
}
}  // namespace

nlohmann::json robust_json(const Scenario& s, const RobustResult& r) {
  // The provenance records the samples and seed the run used (a --samples or
  // --seed flag, not only the file's [uncertainty]), so that it runs again alike.
  Scenario ran = s;
  ran.uncertainty.samples = r.samples;
  ran.uncertainty.seed = r.seed;
  const WorstCase& w = r.worst;
  nlohmann::json margin = nlohmann::json::object(), prob = nlohmann::json::object(), sens = nlohmann::json::object(),
                 per = nlohmann::json::array();
  for (int c = 0; c < 3; ++c) {
    margin[to_string(kCriteria[c])] = to_json(std::optional<double>(w.margin[c]));
    if (c == 2 && !r.string_judged) {  // a ring's: not judged (robust.hpp)
      prob[failure_name(c)] = nullptr;
      sens[failure_name(c)] = nullptr;
      continue;
    }
    prob[failure_name(c)] = probability_json(r.failure[c]);
    nlohmann::json byp = nlohmann::json::object();
    for (std::size_t p = 0; p < r.parameters.size(); ++p) {
      const SobolIndex& si = r.sensitivity[static_cast<std::size_t>(c)][p];
      byp[r.parameters[p]] = {{"index", si.index},
                              {"stderr", si.standard_error},
                              {"estimate", si.estimate},
                              {"informative", si.informative}};
    }
    sens[failure_name(c)] = byp;
  }
  prob["collision"] = r.collision ? probability_json(*r.collision) : nlohmann::json(nullptr);
  if (r.collision) {
    nlohmann::json byp = nlohmann::json::object();
    for (std::size_t p = 0; p < r.collision_sensitivity.size(); ++p) {
      const SobolIndex& si = r.collision_sensitivity[p];
      byp[r.parameters[p]] = {{"index", si.index},
                              {"stderr", si.standard_error},
                              {"estimate", si.estimate},
                              {"informative", si.informative},
                              {"estimator", "given data (binned)"}};
    }
    sens["collision"] = byp;
  }
  for (std::size_t i = 0; i < r.per_vehicle.size(); ++i) {
    nlohmann::json v{{"index", i + 1}};
    for (int c = 0; c < 3; ++c) v[failure_name(c)] = probability_json(r.per_vehicle[i][static_cast<std::size_t>(c)]);
    per.push_back(v);
  }
  nlohmann::json worst{{"locally_stable", w.locally_stable},
                       {"non_oscillatory", w.non_oscillatory},
                       {"string_stable", r.string_judged ? nlohmann::json(w.string_stable) : nlohmann::json(nullptr)},
                       {"beta_tau_max", to_json(std::optional<double>(w.beta_tau_max))},
                       {"critical_vehicle", w.critical_vehicle > 0 ? nlohmann::json(w.critical_vehicle) : nullptr},
                       {"parameters", w.parameters},
                       {"margin", margin},
                       {"exact", w.exact}};
  if (r.route == "sampled") {
    worst["rightmost_re"] = to_json(w.rightmost_re);
    worst["corners_searched"] = w.corners_searched;
  }
  nlohmann::json q = nlohmann::json::object();
  for (const auto& [name, x] : r.quantiles)
    q[name] = {{"p05", to_json(std::optional<double>(x.p05))},
               {"p50", to_json(std::optional<double>(x.p50))},
               {"p95", to_json(std::optional<double>(x.p95))}};
  return {{"samples", r.samples},
          {"seed", r.seed},
          {"parameters", r.parameters},
          {"route", r.route},
          {"sensitivity_estimator", r.sensitivity_estimator},
          {"worst_case", worst},
          {"probability", prob},
          {"per_vehicle", per},
          {"sensitivity", sens},
          {"quantiles", q},
          {"quantile_runs", r.collision ? nlohmann::json(r.quantile_runs) : nlohmann::json(nullptr)},
          {"provenance", provenance_json(ran)}};
}

std::string robust_samples_csv(const RobustResult& r, bool simulated) {
  std::string csv = "sample";
  // Appended, not concatenated: GCC 12 warns falsely (-Wrestrict, bug 105329) on "," + std::string.
  for (const auto& p : r.parameters) csv.append(",").append(csv_field(p));
  csv += ",locally_unstable,oscillatory,string_unstable";
  if (simulated) csv += ",status,settling_time_s,peak_relative_speed_mps,min_headway_m,amplification";
  csv += "\n";
  for (std::size_t j = 0; j < r.drawn.size(); ++j) {
    csv += std::to_string(j);
    for (double x : r.drawn[j]) csv.append(",").append(format_number(x));
    for (bool f : r.fails[j]) csv += f ? ",1" : ",0";
    if (simulated) {
      csv.append(",").append(r.status[j]);
      for (double x : r.metrics[j]) csv.append(",").append(std::isfinite(x) ? format_number(x) : std::string());
    }
    csv += "\n";
  }
  return csv;
}

std::vector<std::string> sweep_columns(const SweepOptions& opt) {
  std::vector<std::string> names;
  for (const auto& [name, value] : sweep_cells(SweepResult{}, opt)) names.push_back(name);
  return names;
}

std::string sweep_csv(const std::vector<SweepAxis>& axes, const SweepOptions& opt,
                      const std::vector<SweepResult>& results) {
  std::string csv;
  for (const auto& a : axes) csv += csv_field(a.key) + ",";
  csv += fmt::format("{}\n", fmt::join(sweep_columns(opt), ","));
  for (std::size_t j = 0; j < results.size(); ++j) {
    for (const std::string& v : sweep_point_values(axes, j)) csv += csv_field(v) + ",";
    bool first = true;
    for (const auto& [name, value] : sweep_cells(results[j], opt)) {
      if (!first) csv += ",";
      first = false;
      if (value.is_string())
        csv += csv_field(value.get<std::string>());
      else if (value.is_boolean())
        csv += value.get<bool>() ? "true" : "false";
      else if (!value.is_null())
        csv += value.dump();  // shortest round-trip digits
    }
    csv += "\n";
  }
  return csv;
}

std::string sweep_json(const Scenario& base, const std::vector<SweepAxis>& axes, const SweepOptions& opt,
                       const std::vector<SweepResult>& results) {
  nlohmann::json ax = nlohmann::json::array();
  for (const auto& a : axes) {
    nlohmann::json vs = nlohmann::json::array();
    for (const auto& v : a.values) vs.push_back(given_value(v));
    ax.push_back({{"key", a.key}, {"values", vs}, {"log", a.log}});
  }
  std::vector<std::string> keys;  // the points' keys, JSON-quoted once
  for (const auto& a : axes) keys.push_back(nlohmann::json(a.key).dump());
  std::string out =
      "{\n  \"axes\": " + ax.dump() + ",\n  \"simulate\": " + (opt.simulate ? "true" : "false") + ",\n  \"points\": [";
  for (std::size_t j = 0; j < results.size(); ++j) {
    out += j ? ",\n    {" : "\n    {";
    const auto values = sweep_point_values(axes, j);
    for (std::size_t a = 0; a < axes.size(); ++a) out += keys[a] + ": " + given_value(values[a]).dump() + ", ";
    bool first = true;
    for (auto& [name, value] : sweep_cells(results[j], opt)) {
      out += (first ? "\"" : ", \"") + name + "\": " + value.dump();
      first = false;
    }
    out += "}";
  }
  out += (results.empty() ? "],\n" : "\n  ],\n");
  out += "  \"provenance\": " + provenance_json(base).dump() + "\n}\n";
  return out;
}

std::string bifurcation_csv(const std::vector<BifurcationPoint>& points) {
  auto opt = [](std::optional<double> x) { return x ? fmt::format("{:.10g}", *x) : std::string(); };
  std::string csv =
      "kappa,peak_relative_speed_mps,window_amplitude_mps,final_headway_m,headway_shift_m,settled,status,"
      "predicted_amplitude_mps,predicted_peak_mps,predicted_shift_m,critical_peak_max_mps,critical_peak_vehicle,"
      "duration_s\n";
  for (const auto& p : points) {
    // With several critical vehicles: the largest peak among them, and whose.
    std::optional<double> peak_max;
    std::string peak_vehicle;
    for (const auto& [vehicle, peak] : p.critical_peaks)
      if (!peak_max || peak > *peak_max) peak_max = peak, peak_vehicle = std::to_string(vehicle);
    csv += fmt::format("{:.10g},{:.10g},{},{:.10g},{:.10g},{},{},{},{},{},{},{},{:.10g}\n", p.kappa,
                       p.peak_relative_speed, opt(p.window_amplitude), p.final_headway, p.headway_shift,
                       p.settled ? 1 : 0, to_string(p.stop), opt(p.predicted_amplitude), opt(p.predicted_peak),
                       opt(p.predicted_shift), opt(peak_max), peak_vehicle, p.duration);
  }
  return csv;
}

}  // namespace ccfm
