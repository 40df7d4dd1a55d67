#pragma once
// The simulator's settings (the `[simulation]` table of a scenario file, but
// owned here: the simulator does not know about files). Units: s, m/s, m.
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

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

/// Each enum's names, indexed by its value: the one table the parser, the
/// writer and the messages read.
const std::vector<std::string>& method_names();
const std::vector<std::string>& start_names();
const std::vector<std::string>& trajectory_format_names();

/// The trajectory file `simulate` writes: trajectory.csv (long format, the
/// default) or trajectory.nc (NetCDF4, time x vehicle).
enum class TrajectoryFormat { Csv, NetCdf };
std::string to_string(TrajectoryFormat f);

struct Perturbation {
  std::size_t vehicle = 1;    // follower index, 1-based
  double speed = 0.0;         // m/s added to its speed over the initial history
  double headway = 0.0;       // m added to its headway over the initial history
  double acceleration = 0.0;  // m/s^2: its acceleration at t = 0 (a lagged follower only; else 0)
};

struct SimulationSettings {
  double duration = 100.0;
  double step = 0.01;
  Method method = Method::Rk4;
  double tolerance = 1e-8;    // adaptive method: local error per unit time
  double sample_every = 0.1;  // output sampling period
  double epsilon = 0.01;      // settling band on |relative speed| (m/s)
  double window = 10.0;       // final window for the residual amplitude
  Start start = Start::Equilibrium;
  TrajectoryFormat output = TrajectoryFormat::Csv;
  std::optional<Perturbation> perturbation;
  bool duration_given = false;  // the scenario (or --set) named the duration; else sweeps may choose it
};

}  // namespace ccfm
