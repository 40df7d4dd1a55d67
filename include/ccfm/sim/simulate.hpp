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

/// The times of a block of accepted steps (the wavefront engine's unit of
/// work): t[k] for k = 0..steps, t[0] the end of the previous block.
struct BlockInfo {
  const double* t;
  std::size_t steps;
  std::size_t vehicles;                   // followers + 1
  bool held_acceleration;                 // euler: over step k the acceleration is a[k - 1], held
  const LeaderProfile* leader = nullptr;  // as in StepData
  std::size_t block = 0;                  // the block's number in the run (0, 1, ...)
};

/// One vehicle's rows over a block: x[k], u[k], a[k] at t[k] (k = 0..steps,
/// row 0 the state before the block) and the vehicle ahead's x_lead, u_lead
/// at the same times (null for the leader, vehicle 0).
struct VehicleBlock {
  std::size_t vehicle;
  const double *x, *u, *a;
  const double *x_lead, *u_lead;
  std::size_t block = 0;  // which block (BlockInfo::block) these rows belong to
};

class Observer {
 public:
  virtual ~Observer() = default;
  /// The initial state at t = 0 (t0 = t1 = 0, both ends the same).
  virtual void start(const StepData& initial) { (void)initial; }
  virtual void step(const StepData& s) = 0;
  virtual void finish(const StopEvent& e) { (void)e; }

  /// The block protocol. An observer that takes blocks lets the simulator
  /// advance the platoon vehicle by vehicle over blocks of steps (the fast
  /// engine, docs/performance.md); one that does not gets step() for every
  /// step from the row-by-row engine. A block is a transaction: begin_block,
  /// vehicle_block for vehicles 0, 1, ..., n in order, then commit_block (the
  /// rows are accepted) or discard_block (forget them: the block is then
  /// replayed shortened to where the run stopped). step() is not called.
  virtual bool takes_blocks() const { return false; }
  /// Whether this observer also takes two blocks open at once (simulate with
  /// threads: the front of the platoon runs block b + 1 while the rear
  /// finishes b): vehicle_block may then come from two threads at once, for
  /// different vehicles; commit_block commits the oldest open block and
  /// discard_block forgets every open one. begin_block of block b + 2 comes
  /// after block b's commit.
  virtual bool takes_two_open_blocks() const { return false; }
  virtual void begin_block(const BlockInfo& b) { (void)b; }
  virtual void vehicle_block(const VehicleBlock& v) { (void)v; }
  virtual void commit_block() {}
  virtual void discard_block() {}
};

/// Looks at nothing: for runs whose result (final state, stop event) is all that is wanted.
class NullObserver : public Observer {
 public:
  void step(const StepData&) override {}
  bool takes_blocks() const override { return true; }
  bool takes_two_open_blocks() const override { return true; }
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
  bool takes_blocks() const override {
    return std::all_of(list_.begin(), list_.end(), [](const Observer* o) { return o->takes_blocks(); });
  }
  bool takes_two_open_blocks() const override {
    return std::all_of(list_.begin(), list_.end(), [](const Observer* o) { return o->takes_two_open_blocks(); });
  }
  void begin_block(const BlockInfo& b) override {
    for (auto* o : list_) o->begin_block(b);
  }
  void vehicle_block(const VehicleBlock& v) override {
    for (auto* o : list_) o->vehicle_block(v);
  }
  void commit_block() override {
    for (auto* o : list_) o->commit_block();
  }
  void discard_block() override {
    for (auto* o : list_) o->discard_block();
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
