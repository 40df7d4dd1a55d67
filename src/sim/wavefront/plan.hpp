#pragma once
// The wavefront engine's planning (plan.cpp): how a block's delayed lookups
// read the rows (rk4's Spans, and a plan that lets the kernels skip them where
// every step reads the same way), and the per-thread memo of what a block
// computes from its times alone.
#include <cstddef>
#include <optional>
#include <vector>

#include "ccfm/model/leader.hpp"
#include "ccfm/sim/history.hpp"
#include "sim/sim_internal.hpp"

namespace ccfm::detail::wavefront {

// How a group's lookups over a block read the rows: every lookup reads rows at
// least `lag` positions before the step's new row, and from step `from` on,
// when `uniform`, the c = 1/2 lookup is always the stored midpoint `back[0]`
// rows back and the c = 1 lookup the row `back[1]` back (a step dividing tau,
// past the cuts); when `between`, each lookup is between the rows `back[cv]`
// and `back[cv] - 1` back with the same weights `w[cv]` at every step (a delay
// the step does not divide, past the cuts: History::span_on_grid). The steps
// before `from` (the first block's lookups into the initial history, the cuts)
// read their own Spans.
struct SpanPlan {
  std::size_t lag = 1, lag_fast = 1;  // the steps before `from`, and from it on
  bool uniform = false, between = false;
  std::size_t from = 1;
  std::size_t back[2] = {0, 0};
  History::Span w[2]{};
};

/// The plan of one group's Spans sp[2 (k - 1) + c] (steps k = 1..K, abscissae
/// c = 1/2, 1) over a block whose tail holds w rows.
SpanPlan plan_of(const History::Span* sp, std::size_t K, std::size_t w);

// What a block computes that depends only on its times, the delays and the
// leader: rk4's Spans and plans, the leader's exact values, and how many rows
// the row-by-row History would hold. Kept per thread for the next run (RunMemo).
struct BlockPlan {
  std::vector<double> tt;              // times of the scratch positions: the tail, then the block's rows
  std::vector<History::Span> spans;    // rk4 with the table: per group and step the Spans of c = 1/2 and 1
  std::vector<SpanPlan> plans;         // per group, with the table
  std::vector<double> lead_x, lead_u;  // follower 1's exact leader at its two lookups per step
  std::vector<double> leader_x, leader_u, leader_a;  // the leader's rows 1..K
  std::size_t hist_first = 0;  // rk4: the History's oldest row after the block, as a scratch position
  std::size_t w_out = 0;       // rk4: tail rows at the block's end
  std::size_t block_peak = 0;  // the History's most rows within the block
  std::size_t bytes() const {
    return sizeof(double) *
               (tt.size() + lead_x.size() + lead_u.size() + leader_x.size() + leader_u.size() + leader_a.size()) +
           sizeof(History::Span) * spans.size() + sizeof(SpanPlan) * plans.size();
  }
};

// The blocks of the last run on this thread, for the next: the members of an
// ensemble, a sweep or a Monte Carlo study mostly share them, and for a short
// platoon they cost more than its vehicles. A block's entry is used only if
// its times are bit for bit the same, in a run with the same delays, leader
// and method: its values are then exactly those the block would compute.
struct RunMemo {
  // What the blocks were computed for.
  std::optional<LeaderProfile> leader;
  double leader_history_speed = 0.0;
  std::vector<double> taus;
  int lead_group = -1;
  bool rk4 = false, table = false;
  std::vector<BlockPlan> blocks;
  std::size_t bytes = 0;
  static constexpr std::size_t kMaxBytes = std::size_t{32} << 20;  // per thread

  // This thread's memo if it was made for the same delays, leader and method
  // (euler's blocks do not depend on the delays: `taus` is then empty). A run
  // with new ones gets none and only leaves its key: a Monte Carlo sample's
  // delays are its own, and copying its blocks cost it more than computing
  // them (3.7x on 20 followers); the second run with the same key fills the memo.
  static RunMemo* for_run(const SimContext& c, const std::vector<double>& taus, bool rk4, bool table, int lead_group);
};

}  // namespace ccfm::detail::wavefront
