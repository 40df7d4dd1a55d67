#pragma once
// The block protocol: how an observer takes a run from the fast (wavefront)
// engine, vehicle by vehicle over blocks of steps (docs/performance.md),
// instead of step by step. Only observers that measure or write a whole
// platoon need it (the library's metrics, samplers and writers do); any other
// is an Observer, and the run then goes row by row.
#include <algorithm>
#include <cstddef>
#include <utility>
#include <vector>

#include "ccfm/model/leader.hpp"
#include "ccfm/sim/observer.hpp"

namespace ccfm {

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

/// An observer that takes blocks lets the simulator advance the platoon
/// vehicle by vehicle over blocks of steps. A block is a transaction:
/// begin_block, vehicle_block for vehicles 0, 1, ..., n in order, then
/// commit_block (the rows are accepted) or discard_block (forget them: the
/// block is then replayed shortened to where the run stopped). step() is not
/// called; start() and finish() are, as for any observer.
class BlockObserver : public Observer {
 public:
  /// Whether it takes blocks now (a list of observers does when every one
  /// does); one that does not gets step() for every step from the row-by-row engine.
  virtual bool takes_blocks() const { return true; }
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
class NullObserver : public BlockObserver {
 public:
  void step(const StepData&) override {}
  bool takes_two_open_blocks() const override { return true; }
};

/// Forwards to several observers in order; it takes blocks when every one does.
class ObserverList : public BlockObserver {
 public:
  explicit ObserverList(std::vector<Observer*> list) : list_(std::move(list)) {
    for (Observer* o : list_) blocks_.push_back(dynamic_cast<BlockObserver*>(o));
  }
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
    return std::all_of(blocks_.begin(), blocks_.end(), [](const BlockObserver* o) { return o && o->takes_blocks(); });
  }
  bool takes_two_open_blocks() const override {
    return std::all_of(blocks_.begin(), blocks_.end(),
                       [](const BlockObserver* o) { return o && o->takes_two_open_blocks(); });
  }
  void begin_block(const BlockInfo& b) override {
    for (auto* o : blocks_) o->begin_block(b);
  }
  void vehicle_block(const VehicleBlock& v) override {
    for (auto* o : blocks_) o->vehicle_block(v);
  }
  void commit_block() override {
    for (auto* o : blocks_) o->commit_block();
  }
  void discard_block() override {
    for (auto* o : blocks_) o->discard_block();
  }

 private:
  std::vector<Observer*> list_;
  std::vector<BlockObserver*> blocks_;  // each one's block protocol (null: it has none)
};

/// The observer's block protocol when it takes blocks now; null otherwise.
inline BlockObserver* taking_blocks(Observer& o) {
  auto* b = dynamic_cast<BlockObserver*>(&o);
  return b && b->takes_blocks() ? b : nullptr;
}

}  // namespace ccfm
