#pragma once
// Pieces every subcommand shares: the scenario argument with --set, JSON
// helpers, and the exit codes.
#include <complex>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "ccfm/scenario.hpp"

namespace ccfm::cli {

/// Exit codes (documented in the README).
enum Exit : int {
  kOk = 0,
  kInternal = 1,
  kUsage = 2,        // bad command line or invalid scenario
  kCollision = 3,    // simulation stopped: a headway reached zero
  kNegativeSpeed = 4,  // simulation stopped: u^m undefined for a negative speed
  kNonFinite = 5,    // simulation stopped: a value stopped being finite
};

/// `[SCENARIO]` and `--set KEY=VALUE` on a subcommand.
struct ScenarioArgs {
  std::string path;
  std::vector<std::string> sets;
  void add_to(CLI::App& app);
  Scenario load() const;
};


}  // namespace ccfm::cli
