#pragma once
// `ccfm orbits` from a scenario: the branch it asks for, and its files,
// orbits.csv (one row per point) and orbits.json (the same with every multiplier
// and where the branch starts). Columns and units: docs/orbits.md.
#include <string>

#include <nlohmann/json.hpp>

#include "ccfm/io/scenario.hpp"
#include "ccfm/nonlinear/orbits.hpp"

namespace ccfm {

/// The scenario's branch in `parameter`: kappa on its road (continue_ring_branch
/// or continue_hopf_branch), or a --set key it holds (continue_parameter_branch,
/// each value's case built as --set does). ValidationError ("--parameter") for a
/// key the scenario holds no number under.
OrbitBranch scenario_branch(const Scenario& s, const std::string& parameter, const OrbitOptions& options);

/// The rows: the Hopf point first (amplitude 0, special "hopf"), then each orbit.
std::string orbits_csv(const OrbitBranch& b);
nlohmann::json orbits_json(const Scenario& s, const OrbitBranch& b);
/// orbit_profiles.csv: each orbit over one period, `samples` points of it: the
/// point's row in orbits.csv (1 = the first orbit), kappa, the scaled time s in
/// [0, 1), t = s T (s), and the critical vehicle's relative speed (m/s) and headway (m).
std::string orbit_profiles_csv(const OrbitBranch& b, std::size_t samples = 100);

}  // namespace ccfm
