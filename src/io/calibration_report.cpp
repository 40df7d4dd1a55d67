#include "ccfm/io/calibration_report.hpp"

#include <algorithm>
#include <optional>

#include <fmt/format.h>

#include "ccfm/core/error.hpp"
#include "ccfm/io/report.hpp"
#include "ccfm/io/scenario.hpp"
#include "ccfm/version.hpp"

namespace ccfm {

namespace {
nlohmann::json interval(const Estimate& e) { return nlohmann::json::array({e.ci_low, e.ci_high}); }

nlohmann::json regime_json(const LawCalibration& c, double speed) {
  return {{"locally_stable", c.locally_stable},   {"non_oscillatory", c.non_oscillatory},
          {"string_stable", c.string_stable},     {"speed_mps", speed},
          {"headway_m", c.equilibrium_spacing_m}, {"basis", c.regime_basis}};
}

// One law's fit to one follower, as `laws.NAME` of calibration.json.
nlohmann::json law_json(const LawCalibration& c, double speed) {
  nlohmann::json parameters = nlohmann::json::object(), ci = nlohmann::json::object(), fixed = nlohmann::json::object();
  for (std::size_t k = 0; k < c.keys.size(); ++k) {
    parameters[c.keys[k]] = c.values[k].value;
    ci[c.keys[k]] = interval(c.values[k]);
  }
  for (const auto& [key, value] : c.fixed) fixed[key] = value;
  return {{"parameters", parameters},
          {"fixed", fixed},
          {"ci", ci},
          {"rmse_spacing_m", c.rmse_spacing_m},
          {"rmse_speed_mps", c.rmse_speed_mps},
          {"nrmse_spacing", c.nrmse_spacing},
          {"residual_autocorrelation", c.residual_autocorrelation},
          {"strongest_correlation", c.correlation_note},
          {"fitted_numbers", c.fitted_numbers},
          {"aic", c.aic},
          {"bic", c.bic},
          {"regime", regime_json(c, speed)},
          {"warnings", c.warnings}};
}

const LawCalibration* law_fit(const FollowerCalibration& f, const std::string& law) {
  for (const auto& c : f.laws)
    if (c.law == law) return &c;
  return nullptr;
}

// The law a fitted platoon is written under: GHR without a comparison, else the
// law of least total BIC among those that fitted every follower.
std::string platoon_law(const CalibrationResult& r) {
  if (r.vehicles.empty() || r.vehicles.front().laws.empty()) return "ghr";
  std::string best;
  double best_bic = 0;
  for (const auto& c : r.vehicles.front().laws) {
    double total = 0;
    bool everyone = true;
    for (const auto& f : r.vehicles) {
      const LawCalibration* mine = law_fit(f, c.law);
      everyone = everyone && mine;
      if (mine) total += mine->bic;
    }
    if (everyone && (best.empty() || total < best_bic)) best = c.law, best_bic = total;
  }
  if (best.empty())
    throw InputError("no one law of those compared fitted every follower, and a scenario holds one law");
  return best;
}
}  // namespace

nlohmann::json calibration_json(const CalibrationResult& r, const CalibrationProvenance& p) {
  nlohmann::json vehicles = nlohmann::json::array(), skipped = nlohmann::json::array();
  for (const FollowerCalibration& f : r.vehicles) {
    nlohmann::json v;
    if (p.format == ObservedFormat::Ngsim) {
      v["vehicle_id"] = f.follower;
      v["leader_id"] = f.leader;
    } else {
      v["index"] = f.follower;
    }
    v["label"] = f.label;
    v["alpha"] = f.alpha.value;
    v["tau"] = f.tau.value;
    nlohmann::json ci{{"alpha", interval(f.alpha)}, {"tau", interval(f.tau)}};
    if (f.actuator_lag) {
      v["actuator_lag"] = f.actuator_lag->value;
      ci["actuator_lag"] = interval(*f.actuator_lag);
    }
    v["rmse_spacing_m"] = f.rmse_spacing_m;
    v["rmse_speed_mps"] = f.rmse_speed_mps;
    v["ci"] = ci;
    v["warnings"] = f.warnings;
    v["fit_window_s"] = {f.fit_start_s, f.fit_end_s};
    v["samples"] = f.samples;
    v["measurement_noise_m"] = f.measurement_noise_m;
    v["residual_autocorrelation"] = f.residual_autocorrelation;
    v["strongest_correlation"] = f.correlation_note;
    if (!f.laws.empty()) {
      nlohmann::json laws = nlohmann::json::object();
      for (const LawCalibration& c : f.laws) laws[c.law] = law_json(c, f.mean_speed_mps);
      v["laws"] = laws;
      v["best_law"] = f.best_law;
      v["law"] = f.best_law;
    }
    if (const LawCalibration* b = law_fit(f, f.best_law); b && b->law != "ghr") {
      // The top-level keys are the selected law's.
      nlohmann::json law = law_json(*b, f.mean_speed_mps);
      for (const char* ghr_key : {"alpha", "tau", "actuator_lag"}) v.erase(ghr_key);
      for (const auto& [key, value] : law["parameters"].items()) v[key] = value;
      v["ci"] = law["ci"];
      v["rmse_spacing_m"] = b->rmse_spacing_m;
      v["rmse_speed_mps"] = b->rmse_speed_mps;
      v["warnings"] = b->warnings;
      v["residual_autocorrelation"] = b->residual_autocorrelation;
      v["strongest_correlation"] = b->correlation_note;
      v["regime"] = law["regime"];
      vehicles.push_back(std::move(v));
      continue;
    }
    v["regime"] = {{"locally_stable", f.locally_stable},
                   {"non_oscillatory", f.non_oscillatory},
                   {"string_stable", f.string_stable},
                   {"beta_tau", f.beta_tau},
                   {"speed_mps", f.mean_speed_mps},
                   {"headway_m", f.mean_spacing_m},
                   {"basis",
                    "the linear analysis at the follower's observed mean speed and spacing, taken as an "
                    "equilibrium"}};
    vehicles.push_back(std::move(v));
  }
  for (const SkippedPair& s : r.skipped) skipped.push_back({{"label", s.label}, {"reason", s.reason}});
  nlohmann::json doc{{"m", r.m}, {"l", r.l}};
  if (r.m_fit) doc["ci_m"] = interval(*r.m_fit);
  if (r.l_fit) doc["ci_l"] = interval(*r.l_fit);
  doc["vehicles"] = vehicles;
  doc["skipped"] = skipped;
  doc["warnings"] = r.warnings;
  doc["ci_method"] = kCalibrationCiMethod;
  doc["provenance"] = {{"version", version},
                       {"data", p.data},
                       {"format", to_string(p.format)},
                       {"fit", p.fit},
                       {"objective", "spacing RMSE of each follower replayed behind its observed leader"}};
  return doc;
}

std::string calibration_fit_csv(const CalibrationResult& r) {
  // With a comparison: the fitted columns are each follower's best law's, then
  // every law's own (empty where a law could not fit the follower).
  std::vector<std::string> laws;
  for (const FollowerCalibration& f : r.vehicles)
    for (const auto& c : f.laws)
      if (std::find(laws.begin(), laws.end(), c.law) == laws.end()) laws.push_back(c.law);
  std::string out = "vehicle,time_s,observed_spacing_m,fitted_spacing_m,observed_speed_mps,fitted_speed_mps";
  for (const auto& law : laws) out += ",fitted_spacing_m_" + law + ",fitted_speed_mps_" + law;
  out += "\n";
  for (const FollowerCalibration& f : r.vehicles) {
    const LawCalibration* best = law_fit(f, f.best_law);
    const std::vector<double>& fs = best ? best->fitted_spacing : f.fitted_spacing;
    const std::vector<double>& fu = best ? best->fitted_speed : f.fitted_speed;
    for (std::size_t k = 0; k < f.time.size(); ++k) {
      out += fmt::format("{},{},{},{},{},{}", f.follower, f.time[k], f.observed_spacing[k], fs[k], f.observed_speed[k],
                         fu[k]);
      for (const auto& law : laws) {
        const LawCalibration* c = law_fit(f, law);
        out += c && k < c->fitted_spacing.size() ? fmt::format(",{},{}", c->fitted_spacing[k], c->fitted_speed[k])
                                                 : std::string(",,");
      }
      out += "\n";
    }
  }
  return out;
}

FittedScenario fitted_scenario(const CalibrationResult& r, const std::vector<ObservedPair>& pairs,
                               const std::string& table_file) {
  if (r.vehicles.empty()) throw InputError("no follower was fitted: there is no scenario to write");
  const ObservedPair* first = nullptr;
  for (const auto& p : pairs)
    if (p.label == r.vehicles.front().label) first = &p;
  if (!first) throw InputError("fitted_scenario: the pair of " + r.vehicles.front().label + " is not among the pairs");
  const std::string law = platoon_law(r);
  std::vector<Vehicle> drivers;
  std::optional<OtherLaw> other = other_law_named(law);
  for (const auto& f : r.vehicles) {
    if (!other) {
      drivers.emplace_back(f.alpha.value, f.tau.value, f.mean_spacing_m, f.actuator_lag ? f.actuator_lag->value : 0.0);
      continue;
    }
    const LawCalibration& c = *law_fit(f, law);
    std::visit(
        [&](auto& lf) {
          typename std::decay_t<decltype(lf)>::law_type::Params p{};
          for (const auto& row : lf.law.parameters()) {
            for (std::size_t k = 0; k < c.keys.size(); ++k)
              if (c.keys[k] == row.key) p.*(row.member) = c.values[k].value;
            for (const auto& [key, value] : c.fixed)
              if (key == row.key) p.*(row.member) = value;
          }
          lf.params.push_back(p);
        },
        *other);
    drivers.emplace_back(1.0, c.values.back().value, f.mean_spacing_m, 0.0);  // tau is the last fitted number
  }
  SpeedTable table;
  table.file = table_file;
  FittedScenario out;
  out.leader_table_csv = "time_s,speed_mps\n";
  for (std::size_t k = 0; k < first->time.size(); ++k) {
    table.time.push_back(first->time[k] - first->time.front());
    table.speed.push_back(std::max(0.0, first->leader_speed[k]));
    out.leader_table_csv += fmt::format("{},{}\n", table.time.back(), table.speed.back());
  }
  std::optional<LeaderProfile> leader;
  try {
    leader.emplace(table);
  } catch (const ValidationError& e) {
    // Named by the record, not by the table this function writes (a reversing or stopped car is
    // clipped to 0 m/s above, and a scenario's leader must end moving).
    throw InputError(
        fmt::format("fitted.toml: {}'s leader ends at {} m/s in the record (t = {} s), and a scenario's "
                    "leader must end at a positive speed ({})",
                    r.vehicles.front().label, format_number(first->leader_speed.back()),
                    format_number(first->time.back()), e.allowed()));
  }
  Scenario s{{other ? Platoon(*other, 1.0, drivers) : Platoon(r.m, r.l, 1.0, drivers), std::move(*leader),
              SimulationSettings{}},
             "ccfm calibrate"};
  s.simulation.duration = table.time.back();
  s.simulation.duration_given = true;
  const std::string what =
      other ? "under " + law +
                  " (of the laws compared, the least total BIC over the followers): each follower's "
                  "keys and tau"
            : "each follower's alpha, tau" + std::string(r.vehicles.front().actuator_lag ? ", actuator_lag" : "");
  out.toml = "# Fitted by ccfm calibrate " + what +
             "; headway = its observed mean spacing.\n# Leader: the observed speed of " + r.vehicles.front().label +
             "'s leader (" + table_file + ").\n" + to_toml(s);
  return out;
}

}  // namespace ccfm
