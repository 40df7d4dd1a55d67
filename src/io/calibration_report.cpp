#include "ccfm/io/calibration_report.hpp"

#include <optional>

#include <fmt/format.h>

#include "ccfm/core/error.hpp"
#include "ccfm/io/report.hpp"
#include "ccfm/io/scenario.hpp"
#include "ccfm/version.hpp"

namespace ccfm {

namespace {
nlohmann::json interval(const Estimate& e) { return nlohmann::json::array({e.ci_low, e.ci_high}); }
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
  std::string out = "vehicle,time_s,observed_spacing_m,fitted_spacing_m,observed_speed_mps,fitted_speed_mps\n";
  for (const FollowerCalibration& f : r.vehicles)
    for (std::size_t k = 0; k < f.time.size(); ++k)
      out += fmt::format("{},{},{},{},{},{}\n", f.follower, f.time[k], f.observed_spacing[k], f.fitted_spacing[k],
                         f.observed_speed[k], f.fitted_speed[k]);
  return out;
}

FittedScenario fitted_scenario(const CalibrationResult& r, const std::vector<ObservedPair>& pairs,
                               const std::string& table_file) {
  if (r.vehicles.empty()) throw InputError("no follower was fitted: there is no scenario to write");
  const ObservedPair* first = nullptr;
  for (const auto& p : pairs)
    if (p.label == r.vehicles.front().label) first = &p;
  if (!first) throw InputError("fitted_scenario: the pair of " + r.vehicles.front().label + " is not among the pairs");
  std::vector<Vehicle> drivers;
  for (const auto& f : r.vehicles)
    drivers.emplace_back(f.alpha.value, f.tau.value, f.mean_spacing_m, f.actuator_lag ? f.actuator_lag->value : 0.0);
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
  Scenario s{{Platoon(r.m, r.l, 1.0, drivers), std::move(*leader), SimulationSettings{}}, "ccfm calibrate"};
  s.simulation.duration = table.time.back();
  s.simulation.duration_given = true;
  out.toml = "# Fitted by ccfm calibrate: each follower's alpha, tau" +
             std::string(r.vehicles.front().actuator_lag ? ", actuator_lag" : "") +
             "; headway = its observed mean spacing.\n# Leader: the observed speed of " + r.vehicles.front().label +
             "'s leader (" + table_file + ").\n" + to_toml(s);
  return out;
}

}  // namespace ccfm
