#pragma once
// Simulation of the nonlinear CCFM platoon as delay differential equations, in
// original coordinates (position x_i, speed u_i; vehicle 0 is the leader, which
// follows its profile exactly). Steppers (rk4, adaptive, euler) feed accepted
// steps to an Observer, which samples, measures or writes them.
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <string>
#include <vector>

#include "ccfm/model/leader.hpp"
#include "ccfm/model/platoon.hpp"
#include "ccfm/model/road.hpp"
#include "ccfm/sim/block_observer.hpp"
#include "ccfm/sim/observer.hpp"
#include "ccfm/sim/simulation_settings.hpp"

namespace ccfm {

/// Everything one run needs: the platoon, the leader's profile, the settings
/// and the road. On a ring the platoon's followers are all the cars (car 1
/// follows car N), each vehicle's headway is its uniform-flow spacing, and the
/// leader is unused but for a constant profile at the ring's speed.
struct SimulationCase {
  Platoon platoon;
  LeaderProfile leader;
  SimulationSettings simulation;
  Road road = {};
};

struct SimulationResult {
  StopEvent stop;
  double final_time = 0.0;
  std::size_t steps = 0, rejected_steps = 0;
  std::size_t history_rows = 0;  // peak rows of stored history (memory is rows * vehicles * 24 bytes)
  std::vector<double> final_position, final_speed;  // the last accepted state, index 0 = leader
};

/// The speed the platoon moves at before t = 0 under `start` (m/s).
double start_speed(Start start, const LeaderProfile& leader);

/// The state at t = 0 (index 0 = the leader, whose history speed is speed[0];
/// on a ring, car N's image one lap ahead, x_N + L); before t = 0 every
/// vehicle moves at its speed: x_i(t) = position[i] + speed[i] t.
struct InitialState {
  std::vector<double> position, speed;  // m, m/s
  std::vector<double> acceleration;     // m/s^2 at t = 0: 0, or a lagged follower's perturbation
  std::vector<double> headway;          // m, follower i's at t = 0 at [i - 1] (exact, not a difference of positions)
};
InitialState initial_state(const SimulationCase& s);

/// Throws ValidationError for settings the method cannot run (naming the field).
void validate_simulation(const SimulationCase& s);
/// Values accepted by the model but far outside what the field uses, each with
/// its likely mistake: a reaction delay above 5 s ("milliseconds typed as
/// seconds?"), a leader faster than 70 m/s ("km/h typed as m/s?").
std::vector<std::string> plausibility_warnings(const SimulationCase& s);
/// Non-fatal remarks, e.g. followers at zero speed that never move when m > 0;
/// the plausibility warnings first.
std::vector<std::string> simulation_warnings(const SimulationCase& s);

/// Runs the scenario's [simulation]. Stops early at a collision, an undefined
/// power of a negative speed, a non-finite value, or when `cancel` becomes
/// true; every step up to then has been passed to `obs`.
SimulationResult simulate(const SimulationCase& s, Observer& obs, const std::atomic<bool>* cancel = nullptr);

/// Which loop order runs the steps. Both give the same numbers bit for bit;
/// the wavefront (vehicle by vehicle over blocks of steps, so that each
/// vehicle's recent past stays in cache) is several times faster and is what
/// Auto picks whenever it applies: method euler, or rk4 with every tau > 0, and
/// an observer that takes blocks.
enum class Engine { Auto, RowByRow, Wavefront };
/// Whether the wavefront engine can run this case (the observer aside).
bool wavefront_applies(const SimulationCase& s);
SimulationResult simulate(const SimulationCase& s, Observer& obs, const std::atomic<bool>* cancel, Engine engine);
/// The same on `threads` threads (2: the platoon's front and rear halves in a
/// pipeline, one block apart) when the wavefront applies, the platoon is long
/// (at least 2 x 256 vehicles) and the observer takes two open blocks;
/// otherwise one. The same numbers bit for bit.
SimulationResult simulate(const SimulationCase& s, Observer& obs, const std::atomic<bool>* cancel, Engine engine,
                          unsigned threads);

}  // namespace ccfm
