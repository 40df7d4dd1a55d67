#pragma once
// The wavefront engine: the fixed-step methods (euler; rk4 when every tau > 0)
// advanced vehicle by vehicle over blocks of steps. The coupling is one way
// (vehicle i reads only itself and vehicle i - 1, and both at least one step
// back, or at the same row for euler's d = 0, which the one ahead has already
// computed), so once vehicle i - 1 has run a block, vehicle i can run the
// whole block. Its own recent past and its leader's block stay in cache, where
// the row-by-row steppers stream every vehicle's rows through memory at every
// step.
//
// Each vehicle's arithmetic is the row-by-row steppers' own (the shared
// helpers of actuator_lag.hpp, History::span_between, the same expressions in
// the same order), so the two engines agree bit for bit
// (tests/wavefront_test.cpp).
//
// Its parts: storage.hpp (the tails and columns), plan.hpp (the block's
// Spans, and the memo of them across runs), kernels.cpp (one vehicle over a
// block), this class (a block's passes over the vehicles, and the run under
// drive()), pipeline.cpp (two engines on two threads). Its sources compile
// without FMA contraction and with non-trapping comparisons (CMakeLists.txt).
//
// A block is a transaction for the observers: if the model breaks down inside
// it, it is discarded, and the run is computed again from t = 0 without the
// observers up to that block (the steps are deterministic, so it reaches the
// same state), which is then shown up to the row where the run stops. A run
// that breaks down so costs up to twice its time; one that does not, nothing.
#include <cstddef>
#include <limits>
#include <optional>
#include <vector>

#include "ccfm/sim/block_observer.hpp"
#include "ccfm/sim/history.hpp"
#include "sim/integrate.hpp"
#include "sim/sim_internal.hpp"
#include "sim/wavefront/plan.hpp"
#include "sim/wavefront/storage.hpp"

namespace ccfm::detail::wavefront {

// Steps per block: alone, long blocks (the tails' copies are per block); in a
// pipeline, shorter ones (the rear half starts a block late: with B blocks the
// best speed-up is 2 B / (B + 1)).
constexpr std::size_t kBlockSteps = 1024, kPipelineBlockSteps = 512;
constexpr std::size_t kSpanTableGroups = 32;  // more distinct delays: each vehicle's spans are computed in turn

// Optimistic: shown to the observers and advancing the tails; Silent: only
// advancing (the replay from t = 0); Probe: neither, keeping the last two rows
// for the stop event; Deliver: shown, up to the stop.
enum class Pass { Optimistic, Silent, Probe, Deliver };

// The run's start shown to the observers: the state at t = 0 as both ends of a step.
inline void show_start(BlockObserver& obs, const SimContext& c, const std::vector<double>& x,
                       const std::vector<double>& u, const std::vector<double>& a) {
  obs.start({0.0, 0.0, x.data(), u.data(), a.data(), x.data(), u.data(), a.data(), x.size(), &c.leader});
}

class WavefrontEngine {
 public:
  // Vehicles [first, last) of the platoon (a pipeline's engines each take a
  // part; the one not starting at the leader reads the vehicle ahead of it
  // from a handoff column); `memo`: use this thread's memo.
  WavefrontEngine(const SimContext& c, BlockObserver& obs, std::size_t first = 0, std::size_t last = 0,
                  bool memo = true, std::size_t block_steps = kBlockSteps)
      : c_(c),
        obs_(obs),
        n1_(c.n + 1),
        first_(first),
        last_(last == 0 ? c.n + 1 : last),
        rk4_(c.settings.method == Method::Rk4),
        block_steps_(block_steps),
        u_floor_(c.m_integer ? -std::numeric_limits<double>::max() : 0.0) {
    tails_.first = first_;
    begin_run();
    // Without the span table (many distinct delays) the Spans are computed vehicle by vehicle, and not kept.
    if (memo && (!rk4_ || table_))
      memo_ = RunMemo::for_run(c, rk4_ ? c.taus : std::vector<double>{}, rk4_, table_, lead_group_);
  }

  // A run on its own, under drive() (sim/drive.hpp): one block per unit. A
  // breakdown inside a block is found and shown by advance, which then ends the run.
  void start();
  bool more() const { return grid_->more(t_); }
  bool advance(SimulationResult& res);
  void interrupt(SimulationResult&) {}  // between blocks: none is open
  void finish(SimulationResult& res);
  // The first `count` blocks from t = 0 computed without the observers (a
  // pipeline that stopped showed them), their steps counted in `res`.
  void skip(std::size_t count, SimulationResult& res);
  // This engine's vehicles' state at t = 0 into x, u, a (all the platoon's, index 0 the leader).
  void initial_state(std::vector<double>& x, std::vector<double>& u, std::vector<double>& a) {
    state_at_end(x, u);
    for (std::size_t i = first_; i < last_; ++i) a[i] = rk4_ ? tails_.a(i)[w_ - 1] : tails_.a_last[i];
  }

  // The pipeline's interface (run_pipelined), one block at a time.
  std::size_t next_block(double t, std::size_t b);  // the block's times, leader rows, Spans; its steps
  // Computes the block for this engine's vehicles and shows them to the
  // observers (begin_block when `announce`); returns the first bad row (K + 1: none).
  std::size_t advance_block(std::size_t K, std::size_t b, bool announce) {
    block_ = b;
    announce_ = announce;
    return pass(K, Pass::Optimistic);
  }
  void end_block();  // the block's end becomes the next block's tail
  double block_end() const { return plan_.tt.back(); }
  void set_handoff(const Column* in, Column* out) {
    handoff_in_ = in;
    handoff_out_ = out;
  }
  void state_at_end(std::vector<double>& x, std::vector<double>& u) {
    for (std::size_t i = first_; i < last_; ++i) {
      x[i] = tails_.x(i)[w_ - 1];
      u[i] = tails_.u(i)[w_ - 1];
    }
  }
  std::size_t history_rows() const { return rk4_ ? hist_peak_ : history_rows_; }
  bool more(double t) const { return grid_->more(t); }

 private:
  void begin_run();  // the schedule and the tails at t = 0
  // From t = 0, the first `count` blocks without the observers (counting them
  // in `blocks` and their steps in `steps`); returns where they end.
  double advance_silently(std::size_t count, std::size_t& blocks, std::size_t& steps);
  // advance's route when the model broke down at row `bad` of block blocks_.
  void stop_in_block(std::size_t bad, SimulationResult& res);
  void leader_rows();
  void keep(std::size_t b);         // plan_ into the memo, as block b
  bool sees_jump(double t1) const;  // a step ending at t1 is where follower 1 sees a jump in the leader's speed
  void add_right_limits();
  void init_euler();
  void init_rk4();
  void plan_rk4_block();
  const History::Span* group_spans(int g);
  // Computes rows 1..K of vehicle i into self_ (its tail already loaded); returns the first bad row, or K + 1.
  std::size_t compute_vehicle(std::size_t i, std::size_t K);
  // The follower kernels; each returns whether every row passed the check's fast test.
  template <bool Lagged, class Accel>
  bool euler_vehicle(std::size_t i, std::size_t K, const Accel& acc);
  template <bool Lagged, class Accel>
  bool rk4_vehicle(std::size_t i, std::size_t K, const Accel& acc);
  std::size_t first_bad_row(std::size_t i, std::size_t K) const;
  // One pass over the block's vehicles; returns the first row where the model broke down (K + 1: none).
  std::size_t pass(std::size_t K, Pass mode);
  // rk4's last block leaves only its last row (the final state): no block reads its tail.
  std::size_t tail_rows_out() const { return rk4_ ? (last_block_ ? 1 : plan_.w_out) : w_; }

  const SimContext& c_;
  BlockObserver& obs_;
  std::size_t n1_;
  std::size_t first_, last_;            // this engine's vehicles
  const Column* handoff_in_ = nullptr;  // vehicle first_ - 1's [tail | block], from the engine ahead
  Column* handoff_out_ = nullptr;       // vehicle last_ - 1's, for the engine behind
  std::size_t block_ = 0;               // the block's number, for the observers
  double t_ = 0.0;                      // a run alone: where the next block starts
  std::size_t blocks_ = 0;              // and its number
  bool broke_ = false;                  // the run stopped inside a block (its final state is set)
  bool announce_ = true;                // this engine calls begin_block
  bool rk4_;
  std::size_t block_steps_;
  std::optional<FixedGrid> grid_;
  BlockPlan plan_;               // the block's times, Spans and leader rows
  Tails tails_;                  // the rows at the block's start, then (vehicle by vehicle) at its end
  std::size_t w_ = 0;            // tail rows at the block's start
  bool last_block_ = false;      // rk4: the run's last block (and no jump's second row at its end)
  std::vector<long long> tk_;    // rk4: plan_.tt's grid indices (History::grid_index; -1 off the grid)
  std::size_t first_plain_ = 0;  // rk4: positions first_plain_.. are consecutive grid points
  Column prev_, self_;
  std::vector<std::size_t> d_;   // euler: each follower's delay in steps
  std::vector<double> cmd_buf_;  // euler: the commands of one chunk of rows
  double u_floor_;               // the lowest speed where u^m is defined
  std::size_t history_rows_ = 0;
  std::vector<History::Span> span_one_;  // rk4: one group's Spans, as plan_.spans holds them per group
  SpanPlan plan_one_{};
  std::vector<double> ac_buf_;  // rk4: the stage accelerations of one chunk of steps
  int span_one_group_ = -1;
  bool table_ = true;
  int lead_group_ = -1;
  std::size_t hist_peak_ = 0;  // the History's most rows so far
  bool jump_at_end_ = false;   // the block ends where follower 1 sees a jump in the leader's speed
  RunMemo* memo_ = nullptr;    // null when the spans are computed vehicle by vehicle (no table)
  // Probe: the rows K - 1 and K of every vehicle, row-major, for the stop event.
  std::vector<double> probe_;
};

}  // namespace ccfm::detail::wavefront
