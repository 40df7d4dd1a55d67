#pragma once
// The one run loop. Every engine advances a run in units of its own (a
// row-by-row stepper one attempted step, integrate.hpp; the wavefront engine a
// block of steps; the pipeline one block of its front half), and drive() owns
// what they share: the start shown to the observers, the cancellation check
// between units (so that an interrupted run ends on a whole unit), and the end
// of the run. Each unit checks its new rows by SimContext::check, the one
// breakdown check, and a unit the model broke down in shows the observers
// its rows up to the stop.
//
// Engine: start() shows the initial state; more() whether a unit is left;
// advance(result) runs one unit, counting its steps into `result`, and returns
// false when the run stopped in it (result.stop says how); interrupt(result)
// settles an interrupted run (result.final_time the last shown step's end);
// finish(result) sets the final state and the history's size.
#include "sim/sim_internal.hpp"

namespace ccfm::detail {

template <class Engine>
SimulationResult drive(const SimContext& c, Engine& engine, Observer& obs) {
  SimulationResult res;
  engine.start();
  while (engine.more()) {
    if (c.cancelled()) {
      engine.interrupt(res);
      res.stop = {StopCause::Interrupted, res.final_time, 0, "interrupted"};
      break;
    }
    if (!engine.advance(res)) break;
  }
  engine.finish(res);
  obs.finish(res.stop);
  return res;
}

}  // namespace ccfm::detail
