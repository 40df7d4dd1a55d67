#pragma once
// Simulation of the nonlinear CCFM platoon as delay differential equations, in
// original coordinates (position x_i, speed u_i; vehicle 0 is the leader, which
// follows its profile exactly). Steppers (rk4, adaptive, euler) feed accepted
// steps to an Observer, which samples, measures or writes them.
#include <atomic>
#include <cstddef>
#include <string>
#include <vector>

#include "ccfm/leader.hpp"
#include "ccfm/platoon.hpp"
#include "ccfm/simulation_settings.hpp"

namespace ccfm {

/// Everything one run needs: the platoon, the leader's profile and the settings.
struct SimulationCase {
  Platoon platoon;
  LeaderProfile leader;
  SimulationSettings simulation;
};

enum class StopCause { Completed, Collision, NegativeSpeed, NonFinite, Interrupted };
std::string to_string(StopCause c);

struct StopEvent {
  StopCause cause = StopCause::Completed;
  double time = 0.0;        // s
  std::size_t vehicle = 0;  // follower index, 0 when not vehicle-specific
  std::string message;      // "t = 12.34 s, vehicle 3: headway reached zero (collision)"
};

/// One accepted step from t0 to t1: positions (m), speeds (m/s) and
/// accelerations (m/s^2) of every vehicle (index 0 = leader) at both ends.
struct StepData {
  double t0, t1;
  const double *x0, *u0, *a0;
  const double *x1, *u1, *a1;
  std::size_t vehicles;                   // followers + 1
  const LeaderProfile* leader = nullptr;  // when set, at(0, t) is the leader's exact state

  struct Point {
    double x, u, a;
  };
  /// Cubic Hermite in x and u (from the states and their derivatives: 4th-order
  /// accurate), linear in a; t in [t0, t1]. The leader (i = 0) is exact: its
  /// profile is known, and a long adaptive step would otherwise blur it.
  Point at(std::size_t i, double t) const;
};

class Observer {
 public:
  virtual ~Observer() = default;
  /// The initial state at t = 0 (t0 = t1 = 0, both ends the same).
  virtual void start(const StepData& initial) { (void)initial; }
  virtual void step(const StepData& s) = 0;
  virtual void finish(const StopEvent& e) { (void)e; }
};

/// Looks at nothing: for runs whose result (final state, stop event) is all that is wanted.
class NullObserver : public Observer {
 public:
  void step(const StepData&) override {}
};

/// Forwards to several observers in order.
class ObserverList : public Observer {
 public:
  explicit ObserverList(std::vector<Observer*> list) : list_(std::move(list)) {}
  void start(const StepData& s) override {
    for (auto* o : list_) o->start(s);
  }
  void step(const StepData& s) override {
    for (auto* o : list_) o->step(s);
  }
  void finish(const StopEvent& e) override {
    for (auto* o : list_) o->finish(e);
  }

 private:
  std::vector<Observer*> list_;
};

struct SimulationResult {
  StopEvent stop;
  double final_time = 0.0;
  std::size_t steps = 0, rejected_steps = 0;
  std::size_t history_rows = 0;  // peak rows of stored history (memory is rows * vehicles * 24 bytes)
  std::vector<double> final_position, final_speed;  // the last accepted state, index 0 = leader
};

/// The state at t = 0 (index 0 = the leader, whose history speed is speed[0]);
/// before t = 0 every vehicle moves at its speed: x_i(t) = position[i] + speed[i] t.
struct InitialState {
  std::vector<double> position, speed;  // m, m/s
  std::vector<double> acceleration;     // m/s^2 at t = 0: 0, or a lagged follower's perturbation
};
InitialState initial_state(const SimulationCase& s);

/// Throws ValidationError for settings the method cannot run (naming the field).
void validate_simulation(const SimulationCase& s);
/// Non-fatal remarks, e.g. followers at zero speed that never move when m > 0.
std::vector<std::string> simulation_warnings(const SimulationCase& s);

/// Runs the scenario's [simulation]. Stops early at a collision, an undefined
/// power of a negative speed, a non-finite value, or when `cancel` becomes
/// true; every step up to then has been passed to `obs`.
SimulationResult simulate(const SimulationCase& s, Observer& obs, const std::atomic<bool>* cancel = nullptr);

}  // namespace ccfm
