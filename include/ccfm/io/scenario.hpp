#pragma once
// Scenario files (TOML) <-> the model. Parsing and validation happen here, at
// the edge; everything downstream takes validated value types.
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "ccfm/io/speed_table.hpp"
#include "ccfm/model/leader.hpp"
#include "ccfm/model/platoon.hpp"
#include "ccfm/sim/simulate.hpp"
#include "ccfm/studies/study_case.hpp"
#include "ccfm/studies/uncertainty.hpp"

namespace ccfm {

struct Override;

/// A simulation case as read from a file: the pieces every computation takes
/// (SimulationCase), plus where they came from.
struct Scenario : SimulationCase {
  std::string source;                       // file name or "<default>", for messages
  std::vector<std::string> overrides = {};  // the --set texts applied, KEY=VALUE, for provenance
  /// Numbers given as intervals or distributions (the platoon holds their
  /// nominal values), and [uncertainty]: what `ccfm robust` samples.
  std::vector<UncertainParameter> uncertain = {};
  UncertaintySettings uncertainty = {};
  /// Where each [simulation] key was given ("file:line:col: ", "--set: "):
  /// the checks across keys (the step against the delays and the duration)
  /// come after the parse and locate their message by it.
  std::map<std::string, std::string> simulation_origins = {};
  /// Under a law with a spacing policy, the followers (1-based) given no
  /// headway: they start at the law's equilibrium spacing at the start speed.
  std::vector<std::size_t> headway_at_equilibrium = {};
};

/// validate_simulation(s), its message located like the parser's (the file,
/// line and column, or `--set:`, of the [simulation] key it names).
void validate_scenario_simulation(const Scenario& s);

/// The scenario as TOML that parse_scenario reads back to the same values
/// (numbers in shortest round-trip form; runs of identical vehicles as `count`).
std::string to_toml(const Scenario& s);

/// A `--set KEY=VALUE` override: KEY is a dotted path ("vehicle.3.tau", "l",
/// "leader.speed", "simulation.perturbation.speed"); vehicle indices are
/// 1-based after `count` expansion, and "vehicle.*.KEY" sets KEY on every follower.
struct Override {
  std::string key, value;
  /// Parses "KEY=VALUE"; throws InputError naming the text otherwise.
  static Override parse(const std::string& text);
};

/// The paper's four-vehicle platoon (Sec. 9), vehicle 3 at its critical delay pi/7.
const std::string& default_scenario_toml();

/// Parses TOML text; `source` names it in messages ("file:line:col: ...").
/// Relative paths inside (a leader speed table) resolve against `base_dir`.
Scenario parse_scenario(const std::string& toml_text, const std::string& source,
                        const std::vector<Override>& overrides = {}, const std::filesystem::path& base_dir = ".");
/// Reads and parses a file; a missing or unreadable file is an InputError.
Scenario load_scenario(const std::filesystem::path& path, const std::vector<Override>& overrides = {});
/// The embedded default, with overrides.
Scenario default_scenario(const std::vector<Override>& overrides = {});

/// `base` with more overrides on top of its own, as parse_scenario would give
/// them (same values, same errors): for a GHR platoon, numbers for a vehicle's alpha, tau, headway
/// or actuator_lag (one vehicle or `vehicle.*`), m, l and kappa are set on the
/// model directly and validated by its constructors (microseconds, for sweeps);
/// any other key parses the scenario's TOML again with them, relative paths
/// inside resolving against `base_dir`.
Scenario apply_overrides(const Scenario& base, const std::vector<Override>& overrides,
                         const std::filesystem::path& base_dir = ".");

/// The number a --set key holds in the scenario ("kappa", "m", "l", "road.length"
/// on a ring, "vehicle.K.alpha", "vehicle.K.tau", a law's "vehicle.K.KEY"), if
/// it is one of those.
std::optional<double> scenario_number(const Scenario& s, const std::string& key);

/// The scenario as a study's starting point: its case, its uncertain numbers,
/// its source, and a builder that applies a point's assignments as --set does
/// (apply_overrides, paths relative to `base_dir`; for a run, errors located by
/// validate_scenario_simulation).
StudyCase study_case(const Scenario& s, const std::filesystem::path& base_dir = ".");

}  // namespace ccfm
