#pragma once
// `ccfm orbits`'s files: orbits.csv (one row per point) and orbits.json (the
// same with every multiplier and where the branch starts). Columns and units:
// docs/orbits.md.
#include <string>

#include <nlohmann/json.hpp>

#include "ccfm/io/scenario.hpp"
#include "ccfm/nonlinear/orbits.hpp"

namespace ccfm {

/// The rows: the Hopf point first (amplitude 0, special "hopf"), then each orbit.
std::string orbits_csv(const OrbitBranch& b);
nlohmann::json orbits_json(const Scenario& s, const OrbitBranch& b);

}  // namespace ccfm
