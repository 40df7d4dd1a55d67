#pragma once
// What `ccfm calibrate` writes: calibration.json, the fit's samples (fit.csv,
// for figures) and the fitted scenario (fitted.toml and its leader's speed
// table), which `analyze` and `simulate` read as they are.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ccfm/io/observed.hpp"
#include "ccfm/studies/calibration.hpp"

namespace ccfm {

struct CalibrationProvenance {
  std::string data;  // the file read ("<arrays>" from Python)
  ObservedFormat format = ObservedFormat::Auto;
  std::vector<std::string> fit;  // the numbers fitted: alpha, tau[, actuator_lag][, m, l]
};

/// The pinned document: m, l, vehicles (index or vehicle_id/leader_id, alpha,
/// tau[, actuator_lag], rmse_spacing_m, rmse_speed_mps, ci, warnings, regime),
/// skipped, ci_method, provenance.
nlohmann::json calibration_json(const CalibrationResult& r, const CalibrationProvenance& p);

/// One row per fitted sample: vehicle, time_s, observed/fitted spacing (m) and speed (m/s).
std::string calibration_fit_csv(const CalibrationResult& r);

struct FittedScenario {
  std::string toml;              // a platoon of the fitted drivers, in order
  std::string leader_table_csv;  // time_s,speed_mps of the first pair's observed leader, from t = 0
};
/// The fitted drivers as a scenario: m, l as fitted, each follower's headway its
/// observed mean spacing, the leader the first fitted pair's observed speed as a
/// table in `table_file` (a path relative to the TOML's directory).
FittedScenario fitted_scenario(const CalibrationResult& r, const std::vector<ObservedPair>& pairs,
                               const std::string& table_file);

}  // namespace ccfm
