#pragma once
// What a run shows its observers: the accepted steps and how it stopped.
#include <cstddef>
#include <string>

#include "ccfm/model/leader.hpp"

namespace ccfm {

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

/// Sees a run: its initial state, every accepted step, and how it ended. An
/// observer that can take whole blocks of steps, for the fast engine, is a
/// BlockObserver (block_observer.hpp).
class Observer {
 public:
  virtual ~Observer() = default;
  /// The initial state at t = 0 (t0 = t1 = 0, both ends the same).
  virtual void start(const StepData& initial) { (void)initial; }
  virtual void step(const StepData& s) = 0;
  virtual void finish(const StopEvent& e) { (void)e; }
};

}  // namespace ccfm
