// The wavefront engine: the fixed-step methods (euler; rk4 when every tau > 0)
// advanced vehicle by vehicle over blocks of steps. The coupling is one way
// (vehicle i reads only itself and vehicle i - 1, and both at least one step
// back, or at the same row for euler's d = 0, which the one ahead has already
// computed), so once vehicle i - 1 has run a block, vehicle i can run the
// whole block. Its own recent past and its
// leader's block stay in cache, where the row-by-row steppers stream every
// vehicle's rows through memory at every step.
//
// Each vehicle's arithmetic is the row-by-row steppers' own (the shared
// helpers of actuator_lag.hpp, History::span_between, the same expressions in
// the same order), so the two engines agree bit for bit
// (tests/wavefront_test.cpp).
//
// Storage: per vehicle the tail of rows the next block's delayed lookups can
// reach (exactly the rows the row-by-row History would hold), and two scratch
// columns [tail | block] for the vehicle ahead and the vehicle itself.
// A block is a transaction for the observers: if the model breaks down inside
// it, it is discarded, and the run is computed again from t = 0 without the
// observers up to that block (the steps are deterministic, so it reaches the
// same state), which is then shown up to the row where the run stops. A run
// that breaks down so costs up to twice its time; one that does not, nothing.
#include <sys/mman.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <limits>
#include <mutex>
#include <new>
#include <optional>
#include <thread>
#include <utility>
#include <vector>

#include "ccfm/core/hermite.hpp"
#include "ccfm/sim/history.hpp"
#include "sim/actuator_lag.hpp"
#include "sim/integrate.hpp"
#include "sim/sim_internal.hpp"

namespace ccfm::detail {

namespace {

// Steps per block: alone, long blocks (the tails' copies are per block); in a
// pipeline, shorter ones (the rear half starts a block late: with B blocks the
// best speed-up is 2 B / (B + 1)).
constexpr std::size_t kBlockSteps = 1024, kPipelineBlockSteps = 512;
constexpr std::size_t kSpanTableGroups = 32;  // more distinct delays: each vehicle's spans are computed in turn

// The rows of every vehicle at the start (or end) of a block, vehicle-major.
// Zeroed doubles from the kernel, in transparent huge pages where it has them:
// the tails of a long platoon are hundreds of MB, first touched in one pass,
// and with 4 KB pages that pass was mostly page faults on this kind of VM.
class ZeroedDoubles {
 public:
  ZeroedDoubles() = default;
  explicit ZeroedDoubles(std::size_t n) : bytes_(std::max<std::size_t>(n, 1) * sizeof(double)) {
    void* p = mmap(nullptr, bytes_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
    madvise(p, bytes_, MADV_HUGEPAGE);  // advice only: without it the pages are small
    data_ = static_cast<double*>(p);
  }
  ZeroedDoubles(ZeroedDoubles&& o) noexcept : data_(std::exchange(o.data_, nullptr)), bytes_(o.bytes_) {}
  ZeroedDoubles& operator=(ZeroedDoubles&& o) noexcept {
    std::swap(data_, o.data_);
    std::swap(bytes_, o.bytes_);
    return *this;
  }
  ~ZeroedDoubles() {
    if (data_) munmap(data_, bytes_);
  }
  double* data() const { return data_; }

 private:
  double* data_ = nullptr;
  std::size_t bytes_ = 0;
};

// Per vehicle the rows the next block reads: positions and speeds, and for
// rk4 the accelerations (the Hermite slopes); euler reads back only its
// newest acceleration, kept in `a_last`.
struct Tails {
  std::size_t first = 0;  // the first vehicle held (a pipeline's second engine holds the platoon's rear)
  std::size_t cap = 0;    // rows per vehicle
  bool all_a = true;      // accelerations of every row (rk4), or of the newest only (euler)
  ZeroedDoubles data;
  std::vector<double> cmd, a_last;
  std::size_t stride() const { return (all_a ? 3 : 2) * cap; }
  void reserve(std::size_t vehicles, std::size_t rows) {
    if (rows <= cap) return;
    cap = rows;
    data = ZeroedDoubles(vehicles * stride());
  }
  // Room for `rows`, keeping each vehicle's first `kept` rows (rk4's tail can lengthen across cuts).
  void grow(std::size_t vehicles, std::size_t kept, std::size_t rows) {
    if (rows <= cap) return;
    Tails bigger;
    bigger.first = first;
    bigger.all_a = all_a;
    bigger.reserve(vehicles, std::max(rows, 2 * cap));
    for (std::size_t i = first; i < first + vehicles; ++i) {
      std::copy_n(x(i), kept, bigger.x(i));
      std::copy_n(u(i), kept, bigger.u(i));
      if (all_a) std::copy_n(a(i), kept, bigger.a(i));
    }
    bigger.cmd = std::move(cmd);
    bigger.a_last = std::move(a_last);
    *this = std::move(bigger);
  }
  double* x(std::size_t i) { return data.data() + (i - first) * stride(); }
  double* u(std::size_t i) { return x(i) + cap; }
  double* a(std::size_t i) { return x(i) + 2 * cap; }  // all_a only
};

// One vehicle's [tail | block] rows.
// rk4 also keeps, at each row, the Hermite midpoint of the interval that ends
// there, as the History does: a lookup at a midpoint reads it.
struct Column {
  std::vector<double> x, u, a, xm, um;
  void reserve(std::size_t rows) {
    if (x.size() >= rows) return;
    for (auto* v : {&x, &u, &a, &xm, &um}) v->resize(rows);
  }
  void store_midpoint(std::size_t p, double dt) {
    const HermiteWeights w = hermite_weights(0.5, dt);  // the History's store_midpoint
    xm[p] = w(x[p - 1], u[p - 1], x[p], u[p]);
    um[p] = w(u[p - 1], a[p - 1], u[p], a[p]);
  }
};

// The cubic Hermite value of a Span on one vehicle's column (positions, not
// offsets): the History's Span::x and Span::u, where a midpoint is the same
// expression the History stores.
[[gnu::always_inline]] inline double span_x(const History::Span& s, const double* x, const double* u,
                                            const double* xm) {
  if (s.at == History::Span::At::Row) return x[s.lo];
  if (s.at == History::Span::At::Midpoint) return xm[s.hi];
  return s.w00 * x[s.lo] + s.w10 * u[s.lo] + s.w01 * x[s.hi] + s.w11 * u[s.hi];
}

// The commands of n consecutive steps that read only rows before them all:
// out[j SO] = f(us[j], ul[j SL], xs[j], xl[j SL]) (the stage accelerations of
// rk4 interleave, and follower 1's leader interleaves its two lookups). One
// loop that vectorises; g++ also builds AVX-512 and AVX2 copies, the machine's
// best chosen when the program loads. This file is built without contraction
// into FMA (CMakeLists.txt), so every copy gives the same bits as the others
// and as the row-by-row loops.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define CCFM_VECTOR_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define CCFM_VECTOR_CLONES
#endif
template <std::size_t SO, std::size_t SL, class F>
CCFM_VECTOR_CLONES void evaluate_vector(const F& f, std::size_t n, double* __restrict out, const double* __restrict us,
                                        const double* __restrict ul, const double* __restrict xs,
                                        const double* __restrict xl) {
  // A law's kernel (a tanh, a pow) in blocks of 8 (one AVX-512 vector), the
  // last one overlapping the one before, which writes the same values again:
  // the compiler's scalar remainder would cost as much as the rest of a chunk
  // of 30 steps (tau = 0.3 s at 0.01 s). GHR's few operations keep the plain
  // loop, which measured faster for them.
  constexpr std::size_t B = 8;
  if constexpr (requires { requires F::kBlocks; }) {
    if (n >= B) {
      for (std::size_t j = 0; j < n; j += B) {
        const std::size_t j0 = std::min(j, n - B);
        for (std::size_t k = j0; k < j0 + B; ++k) out[k * SO] = f(us[k], ul[k * SL], xs[k], xl[k * SL]);
      }
      return;
    }
  }
  for (std::size_t k = 0; k < n; ++k) out[k * SO] = f(us[k], ul[k * SL], xs[k], xl[k * SL]);
}
// A law whose kernel evaluates many points itself (an interpreted custom law) takes the chunk whole.
template <class F>
constexpr bool kEvaluatesMany = requires {
  requires F::kMany;
};
template <std::size_t SO, std::size_t SL, class F>
void evaluate(const F& f, std::size_t n, double* out, const double* us, const double* ul, const double* xs,
              const double* xl) {
  if constexpr (kEvaluatesMany<F>)
    f.template many<SO, SL>(n, out, us, ul, xs, xl);
  else
    evaluate_vector<SO, SL>(f, n, out, us, ul, xs, xl);
}

// The row-by-row check's fast test on one row (every gap positive, every value
// finite, no negative speed where u^m is undefined); comparisons with NaN are
// false, so a NaN anywhere fails it.
inline bool row_healthy(double gap, double x, double u, double a, double u_floor) {
  constexpr double kMax = std::numeric_limits<double>::max();
  return gap > 0 && std::abs(x) <= kMax && u >= u_floor && u <= kMax && std::abs(a) <= kMax;
}

// The same test over many rows, cheap enough for the kernels' inner loops (a
// few independent chains beside the recurrence): a non-finite value makes
// (x + u + a) * 0 a NaN. It may flag a healthy block (a sum overflowing),
// never miss a bad one; a flagged block is then searched row by row.
struct Health {
  double nonfinite = 0.0, min_gap = std::numeric_limits<double>::infinity(),
         min_u = std::numeric_limits<double>::infinity();
  void add(double gap, double x, double u, double a) {
    nonfinite += (x + u + a) * 0.0;
    min_gap = std::min(min_gap, gap);
    min_u = std::min(min_u, u);
  }
  bool ok(double u_floor) const { return nonfinite == 0.0 && min_gap > 0 && min_u >= u_floor; }
};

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

bool same_weights(const History::Span& a, const History::Span& b) {
  return a.w00 == b.w00 && a.w10 == b.w10 && a.w01 == b.w01 && a.w11 == b.w11;
}

SpanPlan plan_of(const History::Span* sp, std::size_t K, std::size_t w) {
  SpanPlan plan;
  plan.from = K + 1;
  // The smallest distance back of steps [k0, k1]'s lookups: the chunk length there.
  auto lag_over = [&](std::size_t k0, std::size_t k1) {
    std::size_t lag = std::numeric_limits<std::size_t>::max();
    for (std::size_t k = k0; k <= k1; ++k)
      for (std::size_t c = 0; c < 2; ++c) {
        const History::Span& s = sp[2 * (k - 1) + c];
        lag = std::min(lag, w - 1 + k - std::max(s.lo, s.hi));
      }
    return std::max<std::size_t>(lag, 1);
  };
  plan.lag = lag_over(1, K);
  // The longest run of steps at the block's end that read the same way, step K's.
  auto step_back = [&](std::size_t k, std::size_t c) {
    const History::Span& s = sp[2 * (k - 1) + c];
    const std::size_t p = w - 1 + k;
    return p - (s.at == History::Span::At::Between ? s.lo : c == 0 ? s.hi : s.lo);
  };
  const History::Span* last = sp + 2 * (K - 1);
  const bool rows = last[0].at == History::Span::At::Midpoint && last[1].at == History::Span::At::Row;
  const bool between = last[0].at == History::Span::At::Between && last[1].at == History::Span::At::Between &&
                       last[0].hi == last[0].lo + 1 && last[1].hi == last[1].lo + 1;
  if (!rows && !between) return plan;
  std::size_t from = K;
  for (; from > 1; --from) {
    const History::Span* s = sp + 2 * (from - 2);
    bool same = true;
    for (std::size_t c = 0; c < 2 && same; ++c)
      same = s[c].at == last[c].at && s[c].hi - s[c].lo == last[c].hi - last[c].lo &&
             step_back(from - 1, c) == step_back(K, c) && (!between || same_weights(s[c], last[c]));
    if (!same) break;
  }
  plan.uniform = rows;
  plan.between = between;
  plan.from = from;
  // The first steps' lookups into the initial history reach close behind (a
  // lag of 1 or 2): they must not set the chunks of the rest.
  plan.lag = from > 1 ? lag_over(1, from - 1) : 1;
  plan.lag_fast = lag_over(from, K);
  for (std::size_t c = 0; c < 2; ++c) {
    plan.back[c] = step_back(K, c);
    plan.w[c] = last[c];
  }
  return plan;
}

// Optimistic: shown to the observers and advancing the tails; Silent: only
// advancing (the replay from t = 0); Probe: neither, keeping the last two rows
// for the stop event; Deliver: shown, up to the stop.
enum class Pass { Optimistic, Silent, Probe, Deliver };

// What a block computes that depends only on its times, the delays and the
// leader (rk4's Spans and plans, the leader's exact values), kept per thread
// for the next run: the members of an ensemble, a sweep or a Monte Carlo study
// mostly share them, and for a short platoon they cost more than its vehicles.
// A block's entry is used only if its times are bit for bit the same, in a run
// with the same delays, leader and method: its values are then exactly those
// the block would compute.
struct BlockMemo {
  std::vector<double> tt;
  std::vector<History::Span> spans;
  std::vector<SpanPlan> plans;
  std::vector<double> lead_x, lead_u, leader_x, leader_u, leader_a;
  std::size_t hist_first = 0, w_out = 0, block_peak = 0;
  std::size_t bytes() const {
    return sizeof(double) *
               (tt.size() + lead_x.size() + lead_u.size() + leader_x.size() + leader_u.size() + leader_a.size()) +
           sizeof(History::Span) * spans.size() + sizeof(SpanPlan) * plans.size();
  }
};

struct RunMemo {
  // What the blocks were computed for.
  std::optional<LeaderProfile> leader;
  double leader_history_speed = 0.0;
  std::vector<double> taus;
  int lead_group = -1;
  bool rk4 = false, table = false;
  std::vector<BlockMemo> blocks;
  std::size_t bytes = 0;
  static constexpr std::size_t kMaxBytes = std::size_t{32} << 20;  // per thread

  // This thread's memo if it was made for the same delays, leader and method
  // (euler's blocks do not depend on the delays: `taus` is then empty). A run
  // with new ones gets none and only leaves its key: a Monte Carlo sample's
  // delays are its own, and copying its blocks cost it more than computing
  // them (3.7x on 20 followers); the second run with the same key fills the memo.
  static RunMemo* for_run(const SimContext& c, const std::vector<double>& taus, bool rk4, bool table, int lead_group) {
    thread_local RunMemo memo;
    if (memo.leader && *memo.leader == c.leader && memo.leader_history_speed == c.leader_history_speed &&
        memo.taus == taus && memo.lead_group == lead_group && memo.rk4 == rk4 && memo.table == table)
      return &memo;
    memo.blocks.clear();
    memo.bytes = 0;
    memo.leader = c.leader;
    memo.leader_history_speed = c.leader_history_speed;
    memo.taus = taus;
    memo.lead_group = lead_group;
    memo.rk4 = rk4;
    memo.table = table;
    return nullptr;
  }
};

class WavefrontEngine {
 public:
  // Vehicles [first, last) of the platoon (a pipeline's engines each take a
  // part; the one not starting at the leader reads the vehicle ahead of it
  // from a handoff column); `memo`: use this thread's memo.
  WavefrontEngine(const SimContext& c, Observer& obs, std::size_t first = 0, std::size_t last = 0, bool memo = true,
                  std::size_t block_steps = kBlockSteps)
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

  // skip: the first blocks are computed without the observers (a pipeline showed
  // them); started: the observers already have the initial state.
  SimulationResult run(std::size_t skip = 0, bool started = false);
  void initial_state(std::vector<double>& x, std::vector<double>& u, std::vector<double>& a) {
    for (std::size_t i = first_; i < last_; ++i) {
      x[i] = tails_.x(i)[w_ - 1];
      u[i] = tails_.u(i)[w_ - 1];
      a[i] = rk4_ ? tails_.a(i)[w_ - 1] : tails_.a_last[i];
    }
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
  double block_end() const { return tt_.back(); }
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
  void leader_rows();
  void restore(const BlockMemo& m);
  void keep(std::size_t b);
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
  std::size_t tail_rows_out() const { return rk4_ ? (last_block_ ? 1 : w_out_) : w_; }

  const SimContext& c_;
  Observer& obs_;
  std::size_t n1_;
  std::size_t first_, last_;            // this engine's vehicles
  const Column* handoff_in_ = nullptr;  // vehicle first_ - 1's [tail | block], from the engine ahead
  Column* handoff_out_ = nullptr;       // vehicle last_ - 1's, for the engine behind
  std::size_t block_ = 0;               // the block's number, for the observers
  bool announce_ = true;                // this engine calls begin_block
  bool rk4_;
  std::size_t block_steps_;
  std::optional<FixedGrid> grid_;
  Tails tails_;                    // the rows at the block's start, then (vehicle by vehicle) at its end
  std::size_t w_ = 0, w_out_ = 0;  // tail rows at the block's start and at its end
  bool last_block_ = false;        // rk4: the run's last block (and no jump's second row at its end)
  std::vector<double> tt_;         // times of the scratch positions: tail, then the block's rows
  std::vector<long long> tk_;      // rk4: their grid indices (History::grid_index; -1 off the grid)
  std::size_t first_plain_ = 0;    // rk4: positions first_plain_.. are consecutive grid points
  Column prev_, self_;
  std::vector<std::size_t> d_;   // euler: each follower's delay in steps
  std::vector<double> cmd_buf_;  // euler: the commands of one chunk of rows
  double u_floor_;               // the lowest speed where u^m is defined
  std::size_t history_rows_ = 0;
  // rk4: per group and step the Spans of the two stage abscissae (1/2 and 1).
  std::vector<History::Span> span_table_, span_one_;
  std::vector<SpanPlan> plans_;  // per group, with the table
  SpanPlan plan_one_{};
  std::vector<double> ac_buf_;  // rk4: the stage accelerations of one chunk of steps
  int span_one_group_ = -1;
  bool table_ = true;
  int lead_group_ = -1;
  std::vector<double> lead_x_, lead_u_;         // follower 1's exact leader at its two lookups per step
  std::size_t hist_first_ = 0;                  // rk4: the row-by-row History's oldest row, as a scratch position
  std::size_t hist_peak_ = 0, block_peak_ = 0;  // the History's most rows: so far, and in this block
  std::vector<double> leader_x_, leader_u_, leader_a_;  // the leader's rows 1..K of the block
  bool jump_at_end_ = false;  // the block ends where follower 1 sees a jump in the leader's speed
  RunMemo* memo_ = nullptr;   // null when the spans are computed vehicle by vehicle (no table)
  // Probe: the rows K - 1 and K of every vehicle, row-major, for the stop event.
  std::vector<double> probe_;
};

void WavefrontEngine::init_euler() {
  const double Ts = c_.settings.step;
  std::size_t dmax = 0;
  d_.assign(n1_, 0);
  for (std::size_t i = 1; i < n1_; ++i) {
    d_[i] = static_cast<std::size_t>(std::lround(c_.tau[i] / Ts));
    dmax = std::max(dmax, d_[i]);
  }
  history_rows_ = dmax + 2;  // what the row-by-row ring holds
  w_ = std::max<std::size_t>(dmax, 1);
  Tails& t = tails_;
  t.all_a = false;
  t.reserve(last_ - first_, w_);
  t.cmd.assign(n1_, 0.0);
  t.a_last.assign(n1_, 0.0);
  for (std::size_t i = first_; i < last_; ++i) {
    std::fill_n(t.x(i), w_, c_.x_init[i]);
    std::fill_n(t.u(i), w_, c_.u_init[i]);
  }
  // Every state at steps n <= 0 equals the initial state: the acceleration at row 0 reads it.
  c_.with_law([&](const auto& acc) {
    for (std::size_t i = 1; i < n1_; ++i) {
      const double cmd = acc(i, c_.u_init[i], c_.u_init[i - 1], c_.x_init[i], c_.x_init[i - 1]);
      t.cmd[i] = cmd;
      t.a_last[i] = c_.lag[i] > 0 ? c_.a_init[i] : cmd;
    }
  });
  tt_.assign(w_, 0.0);
}

void WavefrontEngine::init_rk4() {
  History h(n1_);
  std::vector<double> cmd(n1_, 0.0);
  push_initial_history(c_, c_.settings.step, h, cmd);
  w_ = h.size();
  hist_peak_ = h.peak_size();
  Tails& t = tails_;
  t.reserve(last_ - first_, w_ + 8);
  t.cmd = cmd;
  tt_.resize(w_);
  for (std::size_t r = 0; r < w_; ++r) {
    tt_[r] = h.time(r);
    for (std::size_t i = first_; i < last_; ++i) {
      t.x(i)[r] = h.x(r)[i];
      t.u(i)[r] = h.u(r)[i];
      t.a(i)[r] = h.a(r)[i];
    }
  }
  lead_group_ = c_.n >= 1 ? c_.group[1] : -1;
  table_ = c_.taus.size() <= kSpanTableGroups;
}

// The block's Spans, and the rows the History would drop: its oldest row
// after each step (the last row at or before t - tau_max, keeping two).
void WavefrontEngine::plan_rk4_block() {
  const std::size_t K = tt_.size() - w_;
  hist_first_ = 0;
  block_peak_ = 0;
  for (std::size_t k = 1; k <= K; ++k) {
    const std::size_t p = w_ - 1 + k;  // the new row's position; the History then holds hist_first_..p
    block_peak_ = std::max(block_peak_, p - hist_first_ + 1);
    const double t_min = tt_[p] - c_.tau_max;
    while (p - hist_first_ + 1 > 2 && tt_[hist_first_ + 1] <= t_min) ++hist_first_;
  }
  w_out_ = tt_.size() - hist_first_;
  span_one_group_ = -1;
  if (table_) {
    span_table_.resize(c_.taus.size() * 2 * K);
    plans_.resize(c_.taus.size());
    for (std::size_t g = 0; g < c_.taus.size(); ++g) {
      span_one_group_ = -1;
      const History::Span* s = group_spans(static_cast<int>(g));
      if (!(plan_one_.between && plan_one_.from == 1))
        std::copy(s, s + 2 * K, span_table_.begin() + static_cast<long>(g * 2 * K));
      plans_[g] = plan_one_;
    }
  }
  // Without the table, the lead group's spans are computed here for the leader's values (lead_x_, lead_u_).
  if (!table_ && lead_group_ >= 0) group_spans(lead_group_);
}

// The Spans of group g's lookups at t + c h - tau_g (c = 1/2, then 1) for each
// step of the block, found as History::locate finds them: the last row at or
// before s among the rows held when the step starts.
const History::Span* WavefrontEngine::group_spans(int g) {
  const std::size_t K = tt_.size() - w_;
  if (span_one_group_ == g) return span_one_.data();
  span_one_.resize(2 * K);
  const bool lead = g == lead_group_;
  if (lead) {
    lead_x_.resize(2 * K);
    lead_u_.resize(2 * K);
  }
  const double tau = c_.taus[static_cast<std::size_t>(g)];
  const double H = c_.settings.step, tau_over_H = tau / H;  // as RkStepper forms them
  std::size_t hint[2] = {0, 0};
  // The last grid Span per abscissa, its j = k - r and its row: the next step
  // with the same j has the same Span one row on (span_on_grid takes only j).
  History::Span last[2]{};
  long long last_j[2] = {-1, -1};
  std::size_t last_r[2] = {0, 0};
  auto lead_values = [&](std::size_t k, int cv, double s) {
    // The stage at the step's end sees the leader's speed from inside the step.
    lead_x_[2 * (k - 1) + static_cast<std::size_t>(cv)] = c_.lead_x(s);
    lead_u_[2 * (k - 1) + static_cast<std::size_t>(cv)] = cv == 1 ? c_.lead_u_before(s) : c_.lead_u(s);
  };
  auto step_spans = [&](std::size_t k) {
    const std::size_t size = w_ - 1 + k;  // rows held: positions 0..size - 1
    const double t = tt_[size - 1], h = tt_[size] - t;
    long long k_step = tk_[size - 1];
    if (k_step >= 0 && static_cast<double>(k_step + 1) * H - t != h) k_step = -1;  // a cut step (RkStepper's test)
    for (int cv = 0; cv < 2; ++cv) {
      const double c = cv == 0 ? 0.5 : 1.0;
      const double s = t + c * h - tau;
      std::size_t r = std::min(hint[cv], size - 1);
      while (r > 0 && tt_[r] > s) --r;
      while (r + 1 < size && tt_[r + 1] <= s) ++r;
      hint[cv] = r;
      if (r + 1 >= size) r = size - 2;
      History::Span& out = span_one_[2 * (k - 1) + static_cast<std::size_t>(cv)];
      if (k_step >= 0 && tk_[r] >= 0 && tk_[r + 1] == tk_[r] + 1) {
        const long long j = k_step - tk_[r];
        if (j == last_j[cv]) {
          out = last[cv];
          out.lo += r - last_r[cv];
          out.hi += r - last_r[cv];
        } else {
          out = History::span_on_grid(j, c, tau_over_H, H, r, r + 1);
        }
        last[cv] = out;
        last_j[cv] = j;
        last_r[cv] = r;
      } else {
        out = History::span_between(tt_[r], tt_[r + 1], s, r, r + 1, false);
        last_j[cv] = -1;
      }
      if (lead) lead_values(k, cv, s);
    }
  };
  span_one_group_ = g;
  step_spans(1);
  // A block on the grid throughout whose first lookups fall between two of its
  // rows, clear of both by more than the rounding of the delayed time (a few
  // ulps of t and tau): every later step's search finds the next row, with the
  // same j, so the same Span one row on; the plan says so and the Spans are
  // not written (the kernel reads only the plan).
  const double margin = 16 * std::numeric_limits<double>::epsilon() * std::max(tt_.back() + H, tau);
  bool uniform = first_plain_ + 1 <= w_;
  for (int cv = 0; cv < 2 && uniform; ++cv) {
    const History::Span& sp = span_one_[static_cast<std::size_t>(cv)];
    const double theta = (static_cast<double>(last_j[cv]) + (cv == 0 ? 0.5 : 1.0)) - tau_over_H;
    uniform = last_j[cv] >= 0 && sp.at == History::Span::At::Between && sp.lo >= first_plain_ && sp.lo + 2 <= w_ &&
              theta * H > margin && (1 - theta) * H > margin;
  }
  if (uniform) {
    plan_one_ = SpanPlan{};
    plan_one_.between = true;
    for (int cv = 0; cv < 2; ++cv) {
      const History::Span& sp = span_one_[static_cast<std::size_t>(cv)];
      plan_one_.w[cv] = sp;
      plan_one_.back[cv] = w_ - sp.lo;  // p - lo at step 1 (p = w_)
    }
    plan_one_.lag_fast = std::max<std::size_t>(1, w_ - 1 - std::max(span_one_[0].lo, span_one_[1].lo));
    if (lead)
      for (std::size_t k = 2; k <= K; ++k) {
        const double t = tt_[w_ - 2 + k], h = tt_[w_ - 1 + k] - t;
        for (int cv = 0; cv < 2; ++cv) lead_values(k, cv, t + (cv == 0 ? 0.5 : 1.0) * h - tau);
      }
    return span_one_.data();
  }
  for (std::size_t k = 2; k <= K; ++k) step_spans(k);
  plan_one_ = plan_of(span_one_.data(), K, w_);
  return span_one_.data();
}

template <bool Lagged, class Accel>
bool WavefrontEngine::euler_vehicle(std::size_t i, std::size_t K, const Accel& acc) {
  const double Ts = c_.settings.step;
  double* __restrict X = self_.x.data();
  double* __restrict U = self_.u.data();
  double* __restrict A = self_.a.data();
  const double* __restrict Xp = prev_.x.data();
  const double* __restrict Up = prev_.u.data();
  const std::size_t d = d_[i], w = w_;
  const auto f = acc.vehicle(i);
  const double T = c_.lag[i];
  double x = X[w - 1], u = U[w - 1], a = A[w - 1];
  double cmd = tails_.cmd[i];
  // The commands of d consecutive rows read rows before them all: evaluated
  // together (they vectorise), then the two-term recurrence runs in registers.
  // d = 0 reads the row being written, so it goes one row at a time.
  const std::size_t chunk = std::max<std::size_t>(d, 1);
  Health health;
  cmd_buf_.resize(chunk);
  double* __restrict C = cmd_buf_.data();
  for (std::size_t k0 = 1; k0 <= K; k0 += chunk) {
    const std::size_t len = std::min(chunk, K - k0 + 1), p0 = w - 1 + k0;
    if (d > 0) evaluate<1, 1>(f, len, C, U + p0 - d, Up + p0 - d, X + p0 - d, Xp + p0 - d);
    for (std::size_t j = 0; j < len; ++j) {
      const std::size_t p = p0 + j;
      x = x + Ts * u;
      u = u + Ts * a;
      X[p] = x;
      U[p] = u;
      const double c = d > 0 ? C[j] : f(u, Up[p], x, Xp[p]);
      if constexpr (Lagged) {
        a = lag_euler(Ts, T, a, cmd);
        cmd = c;
      } else {
        a = c;
      }
      A[p] = a;
      health.add(Xp[p] - x, x, u, a);
    }
  }
  tails_.cmd[i] = cmd;
  return health.ok(u_floor_);
}

template <bool Lagged, class Accel>
bool WavefrontEngine::rk4_vehicle(std::size_t i, std::size_t K, const Accel& acc) {
  // The table's stride is the block's length, which K (shortened by a breakdown ahead) may be less than.
  const History::Span* __restrict sp =
      table_ ? &span_table_[static_cast<std::size_t>(c_.group[i]) * 2 * (tt_.size() - w_)] : group_spans(c_.group[i]);
  const SpanPlan plan = table_ ? plans_[static_cast<std::size_t>(c_.group[i])] : plan_one_;
  double* __restrict X = self_.x.data();
  double* __restrict U = self_.u.data();
  double* __restrict A = self_.a.data();
  const double* __restrict Xp = prev_.x.data();
  const double* __restrict Up = prev_.u.data();
  const double* __restrict Ap = prev_.a.data();
  const double* __restrict XMp = prev_.xm.data();
  const double* __restrict UMp = prev_.um.data();
  double* __restrict XM = self_.xm.data();
  double* __restrict UM = self_.um.data();
  const double* __restrict LX = lead_x_.data();
  const double* __restrict LU = lead_u_.data();
  const bool first = i == 1;
  const auto f = acc.vehicle(i);
  const double inv_T = c_.lag[i] > 0 ? 1.0 / c_.lag[i] : 0.0;
  double cmd = tails_.cmd[i];
  const std::size_t w = w_;
  Health health;
  const double* __restrict T_ = tt_.data();
  ac_buf_.resize(2 * std::max(plan.lag, plan.lag_fast));
  double* __restrict AC = ac_buf_.data();
  // The stage accelerations of `lag` consecutive steps read only rows before
  // them all: evaluated together, then the recurrence runs.
  for (std::size_t k0 = 1, len = 0; k0 <= K; k0 += len) {
    len = std::min(k0 < plan.from ? plan.lag : plan.lag_fast, K - k0 + 1);
    if (k0 < plan.from && k0 + len > plan.from) len = plan.from - k0;  // the fast path starts at a chunk
    const std::size_t p0 = w - 1 + k0;
    const bool fast = k0 >= plan.from;
    if (fast && plan.uniform) {
      // After the cuts: the midpoint (c = 1/2) and the row (c = 1) at fixed distances back.
      const std::size_t qm0 = p0 - plan.back[0], q10 = p0 - plan.back[1];
      if (first) {
        const double *lx = LX + 2 * (k0 - 1), *lu = LU + 2 * (k0 - 1);
        evaluate<2, 2>(f, len, AC, UM + qm0, lu, XM + qm0, lx);
        evaluate<2, 2>(f, len, AC + 1, U + q10, lu + 1, X + q10, lx + 1);
      } else {
        evaluate<2, 1>(f, len, AC, UM + qm0, UMp + qm0, XM + qm0, XMp + qm0);
        evaluate<2, 1>(f, len, AC + 1, U + q10, Up + q10, X + q10, Xp + q10);
      }
    } else if (fast && plan.between) {
      // After the cuts, a delay the step does not divide: two rows at fixed
      // distances back, one set of weights (span_x's expression, so the same bits).
      const History::Span wm = plan.w[0], w1 = plan.w[1];
      const std::size_t qm0 = p0 - plan.back[0], q10 = p0 - plan.back[1];
      auto at = [](const History::Span& wt, const double* x, const double* u, std::size_t q) {
        return wt.w00 * x[q] + wt.w10 * u[q] + wt.w01 * x[q + 1] + wt.w11 * u[q + 1];
      };
      for (std::size_t j = 0; j < len; ++j) {
        const std::size_t qm = qm0 + j, q1 = q10 + j, n = 2 * (k0 - 1 + j);
        const double xl0 = first ? LX[n] : at(wm, Xp, Up, qm), ul0 = first ? LU[n] : at(wm, Up, Ap, qm);
        const double xl1 = first ? LX[n + 1] : at(w1, Xp, Up, q1), ul1 = first ? LU[n + 1] : at(w1, Up, Ap, q1);
        AC[2 * j] = f(at(wm, U, A, qm), ul0, at(wm, X, U, qm), xl0);
        AC[2 * j + 1] = f(at(w1, U, A, q1), ul1, at(w1, X, U, q1), xl1);
      }
    } else {
      for (std::size_t j = 0; j < len; ++j)
        for (int cv = 0; cv < 2; ++cv) {
          const std::size_t n = 2 * (k0 - 1 + j) + static_cast<std::size_t>(cv);
          const History::Span& s = sp[n];
          const double xs = span_x(s, X, U, XM), us = span_x(s, U, A, UM);
          const double xl = first ? LX[n] : span_x(s, Xp, Up, XMp);
          const double ul = first ? LU[n] : span_x(s, Up, Ap, UMp);
          AC[2 * j + static_cast<std::size_t>(cv)] = f(us, ul, xs, xl);
        }
    }
    // The state carried in registers (through memory, each step would wait on the last one's stores).
    double x = X[p0 - 1], u = U[p0 - 1], a = A[p0 - 1];
    for (std::size_t j = 0; j < len; ++j) {
      const std::size_t p = p0 + j;
      const double h = T_[p] - T_[p - 1];
      const double ah = AC[2 * j], a1 = AC[2 * j + 1];
      LagRow r;
      if constexpr (Lagged) {
        if (inv_T > 0) {
          r = lag_rk4_known(h, inv_T, x, u, a, cmd, ah, a1);
          cmd = a1;
        } else {
          r = rk4_known(h, x, u, a, ah, a1);
        }
      } else {
        r = rk4_known(h, x, u, a, ah, a1);
      }
      X[p] = r.x;
      U[p] = r.u;
      A[p] = r.a;
      const HermiteWeights wm = hermite_weights(0.5, h);  // Column::store_midpoint, with the row in registers
      XM[p] = wm(x, u, r.x, r.u);
      UM[p] = wm(u, a, r.u, r.a);
      health.add(Xp[p] - r.x, r.x, r.u, r.a);
      x = r.x;
      u = r.u;
      a = r.a;
    }
  }
  tails_.cmd[i] = cmd;
  return health.ok(u_floor_);
}

std::size_t WavefrontEngine::compute_vehicle(std::size_t i, std::size_t K) {
  const std::size_t w = w_;
  if (i == 0) {
    // The leader: euler integrates its position and takes its speed from the
    // profile; rk4 takes its exact state (leader_rows).
    for (std::size_t k = 1; k <= K; ++k) {
      const std::size_t p = w - 1 + k;
      const double t = tt_[p - 1];
      if (rk4_) {
        self_.x[p] = leader_x_[k - 1];
        self_.u[p] = leader_u_[k - 1];
        self_.a[p] = leader_a_[k - 1];
        self_.store_midpoint(p, tt_[p] - t);
      } else {
        self_.x[p] = self_.x[p - 1] + c_.settings.step * self_.u[p - 1];
        self_.u[p] = leader_u_[k - 1];
        self_.a[p] = 0.0;
      }
    }
    return first_bad_row(i, K);
  }
  const bool healthy = c_.with_law([&](const auto& acc) {
    if (rk4_) return c_.any_lag ? rk4_vehicle<true>(i, K, acc) : rk4_vehicle<false>(i, K, acc);
    return c_.lag[i] > 0 ? euler_vehicle<true>(i, K, acc) : euler_vehicle<false>(i, K, acc);
  });
  return healthy ? K + 1 : first_bad_row(i, K);
}

// The first row of vehicle i that fails the fast test (the leader: that is not finite), or K + 1.
std::size_t WavefrontEngine::first_bad_row(std::size_t i, std::size_t K) const {
  const std::size_t o = w_ - 1;
  for (std::size_t k = 1; k <= K; ++k) {
    const double x = self_.x[o + k];
    // The leader has no gap to keep, and its speed may have either sign.
    const double gap = i == 0 ? 1.0 : prev_.x[o + k] - x;
    if (!row_healthy(gap, x, self_.u[o + k], self_.a[o + k], i == 0 ? -std::numeric_limits<double>::max() : u_floor_))
      return k;
  }
  return K + 1;
}

std::size_t WavefrontEngine::pass(std::size_t K, Pass mode) {
  const bool deliver = mode == Pass::Optimistic || mode == Pass::Deliver;
  const bool advance = mode == Pass::Optimistic || mode == Pass::Silent;
  if (deliver && announce_) obs_.begin_block({&tt_[w_ - 1], K, n1_, !rk4_, &c_.leader, block_});
  prev_.reserve(w_ + K);
  self_.reserve(w_ + K);
  const std::size_t w_out = tail_rows_out();
  if (advance) tails_.grow(last_ - first_, w_, w_out);
  if (mode == Pass::Probe) probe_.assign(5 * n1_, 0.0);
  const std::size_t o = w_ - 1;  // row 0 of the block
  std::size_t limit = K, first_bad = K + 1;
  if (handoff_in_) prev_ = *handoff_in_;
  for (std::size_t i = first_; i < last_; ++i) {
    std::copy_n(tails_.x(i), w_, self_.x.begin());
    std::copy_n(tails_.u(i), w_, self_.u.begin());
    if (rk4_)
      std::copy_n(tails_.a(i), w_, self_.a.begin());
    else
      self_.a[o] = tails_.a_last[i];
    if (rk4_)
      for (std::size_t r = 1; r < w_; ++r) self_.store_midpoint(r, tt_[r] - tt_[r - 1]);
    // Rows past a breakdown ahead are never used: the vehicles behind stop there too.
    const std::size_t bad = compute_vehicle(i, limit);
    if (bad <= limit) limit = first_bad = bad;
    if (deliver)
      obs_.vehicle_block({i, &self_.x[o], &self_.u[o], &self_.a[o], i > 0 ? &prev_.x[o] : nullptr,
                          i > 0 ? &prev_.u[o] : nullptr, block_});
    if (handoff_out_ && i + 1 == last_) *handoff_out_ = self_;
    if (advance) {
      const std::size_t from = w_ + K - w_out;
      std::copy_n(self_.x.begin() + static_cast<long>(from), w_out, tails_.x(i));
      std::copy_n(self_.u.begin() + static_cast<long>(from), w_out, tails_.u(i));
      if (rk4_)
        std::copy_n(self_.a.begin() + static_cast<long>(from), w_out, tails_.a(i));
      else
        tails_.a_last[i] = self_.a[o + K];
    }
    if (mode == Pass::Probe) {
      const std::size_t p = o + K;
      probe_[i] = self_.x[p - 1];
      probe_[n1_ + i] = self_.x[p];
      probe_[2 * n1_ + i] = self_.u[p];
      probe_[3 * n1_ + i] = self_.a[p];
      probe_[4 * n1_ + i] = self_.u[p - 1];
    }
    std::swap(prev_, self_);
  }
  return first_bad;
}

void WavefrontEngine::begin_run() {
  const double Ts = c_.settings.step;
  if (rk4_) {
    grid_.emplace(c_.settings.duration, Ts, discontinuities(c_, c_.settings.duration));
    init_rk4();
  } else {
    grid_.emplace(static_cast<double>(std::llround(c_.settings.duration / Ts)) * Ts, Ts);
    init_euler();
  }
}

std::size_t WavefrontEngine::next_block(double t, std::size_t b) {
  // The block's times, from the same schedule the row-by-row driver asks.
  tt_.resize(w_);
  tt_[w_ - 1] = t;
  jump_at_end_ = false;
  // rk4: the block that holds the last cut ends once lookups no longer reach
  // it, so that the next one is on the plain grid throughout (group_spans' one
  // Span per delay) instead of after one more full block.
  const double plain_from =
      rk4_ && grid_->last_cut() >= t ? grid_->last_cut() + c_.tau_max + 2 * c_.settings.step : -1.0;
  for (double tk = t; tt_.size() - w_ < block_steps_ && grid_->more(tk);) {
    const double t1 = *grid_->next_end(tk);
    grid_->accept(0.0, t1);
    tt_.push_back(t1);
    tk = t1;
    if (t1 >= plain_from && plain_from > 0) break;
    // A step that ends where follower 1 sees the leader's speed jump ends the block:
    // its end gets a second row, as in the row-by-row stepper (see end_block).
    if (rk4_ && sees_jump(t1)) {
      jump_at_end_ = true;
      break;
    }
  }
  const std::size_t K = tt_.size() - w_;
  last_block_ = rk4_ && !grid_->more(tt_.back()) && !jump_at_end_;
  if (rk4_) {
    tk_.resize(tt_.size());
    for (std::size_t p = 0; p < tt_.size(); ++p) tk_[p] = History::grid_index(tt_[p], c_.settings.step);
    first_plain_ = tt_.size() - 1;
    while (first_plain_ > 0 && tk_[first_plain_] >= 0 && tk_[first_plain_ - 1] == tk_[first_plain_] - 1) --first_plain_;
    if (tk_[first_plain_] < 0) first_plain_ = tt_.size();
  }
  if (memo_ && b < memo_->blocks.size() && memo_->blocks[b].tt == tt_) {
    restore(memo_->blocks[b]);
    return K;
  }
  if (rk4_) plan_rk4_block();
  leader_rows();
  if (memo_ && b <= memo_->blocks.size()) keep(b);
  return K;
}

void WavefrontEngine::restore(const BlockMemo& m) {
  span_table_ = m.spans;
  plans_ = m.plans;
  lead_x_ = m.lead_x;
  lead_u_ = m.lead_u;
  leader_x_ = m.leader_x;
  leader_u_ = m.leader_u;
  leader_a_ = m.leader_a;
  hist_first_ = m.hist_first;
  w_out_ = m.w_out;
  block_peak_ = m.block_peak;
}

void WavefrontEngine::keep(std::size_t b) {
  BlockMemo m{tt_,       span_table_, plans_,      lead_x_, lead_u_,    leader_x_,
              leader_u_, leader_a_,   hist_first_, w_out_,  block_peak_};
  const std::size_t bytes = m.bytes();
  if (b < memo_->blocks.size()) {
    memo_->bytes -= memo_->blocks[b].bytes();
    memo_->blocks[b] = std::move(m);
  } else if (memo_->bytes + bytes <= RunMemo::kMaxBytes) {
    memo_->blocks.push_back(std::move(m));
  } else {
    return;
  }
  memo_->bytes += bytes;
}

void WavefrontEngine::leader_rows() {
  const std::size_t K = tt_.size() - w_;
  for (auto* v : {&leader_x_, &leader_u_, &leader_a_}) v->resize(K);
  for (std::size_t k = 1; k <= K; ++k) {
    // At t + h as the row-by-row steppers form it.
    const double t = tt_[w_ - 2 + k], te = t + (tt_[w_ - 1 + k] - t);
    if (rk4_) {
      leader_x_[k - 1] = c_.lead_x(te);
      leader_u_[k - 1] = c_.lead_u_before(te);
      leader_a_[k - 1] = c_.lead_a(te);
    } else {
      leader_u_[k - 1] = c_.leader.speed(te);
    }
  }
}

bool WavefrontEngine::sees_jump(double t1) const {
  if (c_.speed_jumps.empty() || c_.n == 0) return false;
  const double s = t1 - c_.tau[1];
  return c_.lead_u_before(s) != c_.lead_u_after(s);
}

void WavefrontEngine::end_block() {
  hist_peak_ = std::max(hist_peak_, block_peak_);
  // The next block's tail: the History's rows, from its oldest one on (euler: the last w rows).
  const std::size_t w_next = tail_rows_out();
  tt_.erase(tt_.begin(), tt_.end() - static_cast<long>(w_next));
  w_ = w_next;
  if (jump_at_end_) add_right_limits();
}

// RkStepper::after_accept, on the tails: the block ended where follower 1 sees
// the leader's speed jump (t1 = t_jump + tau_1); the last row holds the left
// limits, and a second row at the same time the right limits, from which the
// next block starts (lookups at t1 read the later of two equal times).
void WavefrontEngine::add_right_limits() {
  const double t1 = tt_.back(), s = t1 - c_.tau[1];
  tails_.grow(last_ - first_, w_, w_ + 1);
  for (std::size_t i = first_; i < last_; ++i) {
    tails_.x(i)[w_] = tails_.x(i)[w_ - 1];
    tails_.u(i)[w_] = tails_.u(i)[w_ - 1];
    tails_.a(i)[w_] = tails_.a(i)[w_ - 1];
  }
  tt_.push_back(t1);
  ++w_;
  if (first_ > 0) return;        // the leader and follower 1 belong to the engine ahead
  const std::size_t w = w_ - 1;  // the new row; the rows before it are 0..w - 1
  // Follower 1's command from the right limit (History::locate's row and Span, on its column).
  std::size_t r = 0;
  while (r + 1 < w && tt_[r + 1] <= s) ++r;
  if (r + 1 >= w) r = w - 2;
  const History::Span sp = History::span_between(tt_[r], tt_[r + 1], s, r, r + 1, false);
  const double *X = tails_.x(1), *U = tails_.u(1), *A = tails_.a(1);
  // A midpoint read is the Hermite value the History stores for it.
  const auto value = [&](const double* y, const double* dy) {
    return sp.at == History::Span::At::Row
               ? y[sp.lo]
               : sp.w00 * y[sp.lo] + sp.w10 * dy[sp.lo] + sp.w01 * y[sp.hi] + sp.w11 * dy[sp.hi];
  };
  const double a1 = c_.accel(1, value(U, A), c_.lead_u_after(s), value(X, U), c_.lead_x(s));
  // With a lag the command jumps and the acceleration, a state, does not.
  (c_.lag[1] > 0 ? tails_.cmd[1] : tails_.a(1)[w]) = a1;
  tails_.u(0)[w] = c_.lead_u_after(t1);
  tails_.a(0)[w] = c_.lead_a(t1);
}

SimulationResult WavefrontEngine::run(std::size_t skip, bool started) {
  SimulationResult res;
  if (!started) {
    std::vector<double> x(n1_), u(n1_), a(n1_);
    initial_state(x, u, a);
    obs_.start({0.0, 0.0, x.data(), u.data(), a.data(), x.data(), u.data(), a.data(), n1_, &c_.leader});
  }
  // The first `skip` blocks were shown by a pipeline that stopped: computed again, silently.
  std::size_t blocks = 0;
  double t = advance_silently(skip, blocks, res.steps);
  res.final_time = t;
  while (grid_->more(t)) {
    // Looked at between blocks, so that an interrupted run ends on a whole block.
    if (c_.cancelled()) {
      res.stop = {StopCause::Interrupted, res.final_time, 0, "interrupted"};
      break;
    }
    const std::size_t K = next_block(t, blocks);
    block_ = blocks;
    const std::size_t bad = pass(K, Pass::Optimistic);
    if (bad > K) {
      obs_.commit_block();
      res.steps += K;
      t = res.final_time = tt_.back();
      end_block();
      ++blocks;
      continue;
    }
    // The model broke down at row `bad` of this block, and the tails are half
    // advanced: compute again from t = 0 to the block's start, find how it
    // broke down (the row-by-row check, on whole rows), then show the
    // observers the block up to where the run stops.
    obs_.discard_block();
    begin_run();
    std::size_t replayed = 0, replayed_steps = 0;
    t = advance_silently(blocks, replayed, replayed_steps);
    next_block(t, blocks);
    // Shortened, the block keeps its leader rows (a prefix) and plans its Spans again.
    tt_.resize(w_ + bad);
    if (rk4_) plan_rk4_block();
    pass(bad, Pass::Probe);
    const double* pr = probe_.data();
    const StopEvent ev = c_.check(tt_[w_ + bad - 2], pr, tt_[w_ + bad - 1], pr + n1_, pr + 2 * n1_, pr + 3 * n1_);
    const std::size_t shown = ev.cause == StopCause::NonFinite ? bad - 1 : bad;
    if (shown > 0) {
      tt_.resize(w_ + shown);
      if (rk4_) plan_rk4_block();
      block_ = blocks;
      pass(shown, Pass::Deliver);
      obs_.commit_block();
      hist_peak_ = std::max(hist_peak_, block_peak_);
    }
    res.steps += shown;
    res.final_time = tt_[w_ - 1 + shown];
    res.stop = ev;
    // The last accepted row: row `bad` itself, or for a non-finite row the one before it.
    const bool last = shown == bad;
    res.final_position.assign(pr + (last ? n1_ : 0), pr + (last ? 2 * n1_ : n1_));
    res.final_speed.assign(pr + (last ? 2 * n1_ : 4 * n1_), pr + (last ? 3 * n1_ : 5 * n1_));
    res.history_rows = history_rows();
    obs_.finish(res.stop);
    return res;
  }
  res.final_position.resize(n1_);
  res.final_speed.resize(n1_);
  state_at_end(res.final_position, res.final_speed);
  res.history_rows = history_rows();
  obs_.finish(res.stop);
  return res;
}

double WavefrontEngine::advance_silently(std::size_t count, std::size_t& blocks, std::size_t& steps) {
  double t = 0.0;
  for (; blocks < count && grid_->more(t); ++blocks) {
    const std::size_t K = next_block(t, blocks);
    pass(K, Pass::Silent);
    steps += K;
    t = tt_.back();
    end_block();
  }
  return t;
}

}  // namespace

// Two threads on one platoon: the front half runs block b + 1 while the rear
// half finishes block b, the rear reading the front's last vehicle from a
// handoff column (two, by the block's parity). The observers see at most two
// open blocks; the rear commits each. A breakdown or an interruption stops
// both; the open blocks are discarded, and a breakdown's run goes on from the
// first uncommitted block on one engine, which finds and shows the stop
// exactly as alone (the steps are deterministic).
SimulationResult run_pipelined(const SimContext& c, Observer& obs) {
  const std::size_t n1 = c.n + 1, M = n1 / 2;
  WavefrontEngine front(c, obs, 0, M, true, kPipelineBlockSteps), rear(c, obs, M, n1, false, kPipelineBlockSteps);
  {
    std::vector<double> x(n1), u(n1), a(n1);
    front.initial_state(x, u, a);
    rear.initial_state(x, u, a);
    obs.start({0.0, 0.0, x.data(), u.data(), a.data(), x.data(), u.data(), a.data(), n1, &c.leader});
  }
  Column hand[2];
  std::mutex mutex;
  std::condition_variable cv;
  std::size_t front_done = 0, committed = 0, steps = 0;
  bool stop = false, front_finished = false, broke = false;
  double t_committed = 0.0;
  std::exception_ptr failure;
  std::thread rear_thread([&] {
    try {
      double t = 0.0;
      for (std::size_t b = 0;; ++b) {
        {
          std::unique_lock<std::mutex> lock(mutex);
          cv.wait(lock, [&] { return front_done > b || stop || front_finished; });
          if (front_done <= b || stop) return;
        }
        const std::size_t K = rear.next_block(t, b);
        rear.set_handoff(&hand[b % 2], nullptr);
        const std::size_t bad = rear.advance_block(K, b, false);
        std::lock_guard<std::mutex> lock(mutex);
        if (bad <= K) {
          stop = broke = true;
          cv.notify_all();
          return;
        }
        obs.commit_block();
        t = rear.block_end();
        rear.end_block();
        committed = b + 1;
        steps += K;
        t_committed = t;
        cv.notify_all();
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex);
      failure = std::current_exception();
      stop = true;
      cv.notify_all();
    }
  });
  bool interrupted = false;
  double t = 0.0;
  for (std::size_t b = 0; front.more(t); ++b) {
    if (c.cancelled()) {
      interrupted = true;
      break;
    }
    {
      // Block b starts once b - 2 is committed: the handoff slot is free, two blocks at most are open.
      std::unique_lock<std::mutex> lock(mutex);
      cv.wait(lock, [&] { return committed + 1 >= b || stop; });
      if (stop) break;
    }
    const std::size_t K = front.next_block(t, b);
    front.set_handoff(nullptr, &hand[b % 2]);
    const std::size_t bad = front.advance_block(K, b, true);
    std::lock_guard<std::mutex> lock(mutex);
    if (bad <= K) {
      stop = broke = true;
      cv.notify_all();
      break;
    }
    t = front.block_end();
    front.end_block();
    front_done = b + 1;
    cv.notify_all();
  }
  {
    std::lock_guard<std::mutex> lock(mutex);
    front_finished = true;
    if (interrupted) stop = true;
    cv.notify_all();
  }
  rear_thread.join();
  if (failure) std::rethrow_exception(failure);
  if (broke) {
    obs.discard_block();
    WavefrontEngine one(c, obs, 0, 0, true, kPipelineBlockSteps);  // the pipeline's blocks: `committed` counts them
    return one.run(committed, true);
  }
  SimulationResult res;
  res.steps = steps;
  res.final_time = t_committed;
  if (interrupted) {
    obs.discard_block();
    res.stop = {StopCause::Interrupted, res.final_time, 0, "interrupted"};
  }
  res.final_position.assign(n1, 0.0);
  res.final_speed.assign(n1, 0.0);
  front.state_at_end(res.final_position, res.final_speed);
  rear.state_at_end(res.final_position, res.final_speed);
  res.history_rows = front.history_rows();
  obs.finish(res.stop);
  return res;
}

bool wavefront_applies(const SimContext& c) {
  if (c.ring) return false;         // on a ring car 1 follows car N within the block
  if (c.reads_v_now) return false;  // its chunks evaluate steps ahead, from delayed rows only
  if (c.settings.method == Method::Euler) return true;
  if (c.settings.method != Method::Rk4) return false;
  for (std::size_t i = 1; i <= c.n; ++i)
    if (!(c.tau[i] > 0)) return false;
  return true;
}

SimulationResult run_wavefront(const SimContext& c, Observer& obs) {
  WavefrontEngine e(c, obs);
  return e.run();
}

}  // namespace ccfm::detail
