#pragma once
// Pieces every subcommand shares: the scenario argument with --set, JSON
// helpers, and the exit codes.
#include <atomic>
#include <complex>
#include <cstdint>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "ccfm/io/report.hpp"
#include "ccfm/io/scenario.hpp"
#include "ccfm/sim/resources.hpp"

namespace ccfm::cli {

/// Exit codes (documented in the README and docs/commands/index.md).
enum Exit : int {
  kOk = 0,
  kInternal = 1,
  kUsage = 2,          // bad command line or invalid scenario
  kCollision = 3,      // simulation stopped: a headway reached zero
  kNegativeSpeed = 4,  // simulation stopped: u^m undefined for a negative speed
  kNonFinite = 5,      // simulation stopped: a value stopped being finite
};

/// NAME.json into DIR atomically, and with `plot` the figure NAME.png/.svg drawn
/// from it by the Python package (python3 -m ccfm plot-NAME DIR; a figure that
/// cannot be drawn is a warning, the JSON being the result).
void write_report(const std::string& dir, const std::string& name, const nlohmann::json& doc, bool plot);

/// calibrate's line in `ccfm --help` (ccfm lists it; ccfm-full runs it).
inline constexpr const char* kCalibrateSummary =
    "Fit each follower's alpha and tau (and optionally its actuator lag, a shared m and l) to observed trajectories";

/// `[SCENARIO]` and `--set KEY=VALUE` on a subcommand.
struct ScenarioArgs {
  std::string path;
  std::vector<std::string> sets;
  bool uses_ranges = false;  // true for `robust`; other commands say they use nominal values
  void add_to(CLI::App& app);
  Scenario load() const;
  /// load(), refusing a ring road (ValidationError "road.kind"): `command` knows open platoons only so far.
  Scenario load_open_road(const std::string& command) const;
  /// load() without the note on uncertain numbers (note_uncertain() prints it).
  Scenario load_quietly() const;
  void note_uncertain(const Scenario& s) const;
};

/// SIGINT and SIGTERM set the flag instead of ending the process, so that a
/// long command stops at its next check and publishes nothing (exit 130);
/// release_interrupts() restores the default actions.
const std::atomic<bool>& catch_interrupts();
void release_interrupts();

/// An integer flag's text, checked whole against [lo, hi]; InputError naming the flag otherwise.
std::int64_t integer_option(const std::string& flag, const std::string& text, std::int64_t lo, std::int64_t hi);

/// Rows shown of a long platoon's table: all up to 20, else the first 10 and the last 3.
inline bool row_shown(std::size_t index, std::size_t n, bool all) {
  return all || n <= 20 || index <= 10 || index + 3 > n;
}
inline std::string plural(std::size_t n, const char* word) {
  return std::to_string(n) + " " + word + (n == 1 ? "" : "s");
}
/// A subcommand `NAME [SCENARIO] [--set ...] [--json] [--all]` that computes one
/// result from the scenario and prints it as JSON (`to_json_doc`) or for people
/// (`print(scenario, result, all_rows)`).
template <class Compute, class ToJson, class Print>
void add_report_command(CLI::App& app, const std::string& name, const std::string& help, int& exit_code,
                        Compute compute, ToJson to_json_doc, Print print) {
  auto* cmd = app.add_subcommand(name, help);
  auto args = std::make_shared<ScenarioArgs>();
  auto json = std::make_shared<bool>(false), all = std::make_shared<bool>(false), force = std::make_shared<bool>(false),
       plot = std::make_shared<bool>(false);
  auto out = std::make_shared<std::string>();
  args->add_to(*cmd);
  cmd->add_flag("--json", *json, "Print the results as JSON");
  cmd->add_flag("--all", *all, "Print every row of a long platoon (default: the first and last ones)");
  cmd->add_flag("--force", *force, "Run even when the estimated time or memory exceeds this machine's");
  cmd->add_option("--out", *out, "Directory for " + name + ".json (and, with --plot, " + name + ".png/.svg)");
  cmd->add_flag("--plot", *plot, "Also draw " + name + ".png/.svg into --out (an open road)");
  cmd->callback([name, args, json, all, force, plot, out, &exit_code, compute, to_json_doc, print] {
    const Scenario s = args->load();  // analyze and hopf know rings
    if (*plot && out->empty()) throw InputError("--plot draws " + name + ".png into --out DIR: give --out");
    if (*plot && s.road.ring())
      throw InputError("--plot: " + name +
                       "'s figure is drawn for open roads so far (a ring's: `ccfm simulate --plot`)");
    for (const std::string& w : plausibility_warnings(s)) std::cerr << "ccfm: warning: " << w << "\n";
    if (!*force)
      check_study(name + " of " + plural(s.platoon.size(), "follower"), estimate_platoon_report(s.platoon.size()),
                  "use fewer followers", "pass --force");
    const auto r = compute(s);
    nlohmann::json doc = to_json_doc(r);
    doc["provenance"] = provenance_json(s);
    if (!out->empty()) write_report(*out, name, doc, *plot);
    if (*json)
      std::cout << doc.dump(2) << "\n";
    else
      print(s, r, *all);
    exit_code = kOk;
  });
}

}  // namespace ccfm::cli
