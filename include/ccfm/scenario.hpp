#pragma once
// Scenario files (TOML) <-> the model. Parsing and validation happen here, at
// the edge; everything downstream takes validated value types.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "ccfm/leader.hpp"
#include "ccfm/platoon.hpp"

namespace ccfm {

enum class Method { Rk4, Adaptive, Euler };
std::string to_string(Method m);

/// How the followers' history on [-max tau, 0] is set.
enum class Start {
  Equilibrium,  // at the leader's initial speed, spaced by their headways (default)
  Cruise,       // at the leader's final speed U, spaced by their headways
  Rest,         // at rest, spaced by their headways
};
std::string to_string(Start s);

struct Perturbation {
  std::size_t vehicle = 1;  // follower index, 1-based
  double speed = 0.0;       // m/s added to its speed over the initial history
  double headway = 0.0;     // m added to its headway over the initial history
};

/// The `[simulation]` table. Units: seconds, m/s.
struct SimulationSettings {
  double duration = 100.0;
  double step = 0.01;
  Method method = Method::Rk4;
  double tolerance = 1e-8;     // adaptive method: local error per unit time
  double sample_every = 0.1;   // output sampling period
  double epsilon = 0.01;       // settling band on |relative speed| (m/s)
  double window = 10.0;        // final window for the residual amplitude
  Start start = Start::Equilibrium;
  std::optional<Perturbation> perturbation;
  bool duration_given = false;  // the scenario (or --set) named the duration; else sweeps may choose it
};

struct Override;

struct Scenario {
  Platoon platoon;
  LeaderProfile leader;
  SimulationSettings simulation;
  std::string source;  // file name or "<default>", for messages
  std::vector<std::string> overrides = {};  // the --set texts applied, KEY=VALUE, for provenance
};

/// The scenario as TOML that parse_scenario reads back to the same values
/// (numbers in shortest round-trip form; runs of identical vehicles as `count`).
std::string to_toml(const Scenario& s);

/// A `--set KEY=VALUE` override: KEY is a dotted path ("vehicle.3.tau", "l",
/// "leader.speed", "simulation.perturbation.speed"); vehicle indices are
/// 1-based after `count` expansion.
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
                        const std::vector<Override>& overrides = {},
                        const std::filesystem::path& base_dir = ".");
/// Reads and parses a file; a missing or unreadable file is an InputError.
Scenario load_scenario(const std::filesystem::path& path, const std::vector<Override>& overrides = {});
/// The embedded default, with overrides.
Scenario default_scenario(const std::vector<Override>& overrides = {});

/// Reads a (time, speed) CSV table: optional header line, two numeric columns.
SpeedTable read_speed_table(const std::filesystem::path& path);

}  // namespace ccfm
