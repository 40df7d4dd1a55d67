// The wavefront engine (engine.hpp): the tails at t = 0, a block's times and
// passes over the vehicles, and a run under drive().
#include "sim/wavefront/engine.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "ccfm/sim/history.hpp"
#include "sim/actuator_lag.hpp"
#include "sim/drive.hpp"

namespace ccfm::detail {
namespace wavefront {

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
  plan_.tt.assign(w_, 0.0);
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
  plan_.tt.resize(w_);
  for (std::size_t r = 0; r < w_; ++r) {
    plan_.tt[r] = h.time(r);
    for (std::size_t i = first_; i < last_; ++i) {
      t.x(i)[r] = h.x(r)[i];
      t.u(i)[r] = h.u(r)[i];
      t.a(i)[r] = h.a(r)[i];
    }
  }
  lead_group_ = c_.n >= 1 ? c_.group[1] : -1;
  table_ = c_.taus.size() <= kSpanTableGroups;
}

std::size_t WavefrontEngine::pass(std::size_t K, Pass mode) {
  const bool deliver = mode == Pass::Optimistic || mode == Pass::Deliver;
  const bool advance = mode == Pass::Optimistic || mode == Pass::Silent;
  if (deliver && announce_) obs_.begin_block({&plan_.tt[w_ - 1], K, n1_, !rk4_, &c_.leader, block_});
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
      for (std::size_t r = 1; r < w_; ++r) self_.store_midpoint(r, plan_.tt[r] - plan_.tt[r - 1]);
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
  plan_.tt.resize(w_);
  plan_.tt[w_ - 1] = t;
  jump_at_end_ = false;
  // rk4: the block that holds the last cut ends once lookups no longer reach
  // it, so that the next one is on the plain grid throughout (group_spans' one
  // Span per delay) instead of after one more full block.
  const double plain_from =
      rk4_ && grid_->last_cut() >= t ? grid_->last_cut() + c_.tau_max + 2 * c_.settings.step : -1.0;
  for (double tk = t; plan_.tt.size() - w_ < block_steps_ && grid_->more(tk);) {
    const double t1 = *grid_->next_end(tk);
    grid_->accept(0.0, t1);
    plan_.tt.push_back(t1);
    tk = t1;
    if (t1 >= plain_from && plain_from > 0) break;
    // A step that ends where follower 1 sees the leader's speed jump ends the block:
    // its end gets a second row, as in the row-by-row stepper (see end_block).
    if (rk4_ && sees_jump(t1)) {
      jump_at_end_ = true;
      break;
    }
  }
  const std::size_t K = plan_.tt.size() - w_;
  last_block_ = rk4_ && !grid_->more(plan_.tt.back()) && !jump_at_end_;
  if (rk4_) {
    tk_.resize(plan_.tt.size());
    for (std::size_t p = 0; p < plan_.tt.size(); ++p) tk_[p] = History::grid_index(plan_.tt[p], c_.settings.step);
    first_plain_ = plan_.tt.size() - 1;
    while (first_plain_ > 0 && tk_[first_plain_] >= 0 && tk_[first_plain_ - 1] == tk_[first_plain_] - 1) --first_plain_;
    if (tk_[first_plain_] < 0) first_plain_ = plan_.tt.size();
  }
  if (memo_ && b < memo_->blocks.size() && memo_->blocks[b].tt == plan_.tt) {
    plan_ = memo_->blocks[b];  // its times too, the same
    return K;
  }
  if (rk4_) plan_rk4_block();
  leader_rows();
  if (memo_ && b <= memo_->blocks.size()) keep(b);
  return K;
}

void WavefrontEngine::keep(std::size_t b) {
  BlockPlan m = plan_;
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
  const std::size_t K = plan_.tt.size() - w_;
  for (auto* v : {&plan_.leader_x, &plan_.leader_u, &plan_.leader_a}) v->resize(K);
  for (std::size_t k = 1; k <= K; ++k) {
    // At t + h as the row-by-row steppers form it.
    const double t = plan_.tt[w_ - 2 + k], te = t + (plan_.tt[w_ - 1 + k] - t);
    if (rk4_) {
      plan_.leader_x[k - 1] = c_.lead_x(te);
      plan_.leader_u[k - 1] = c_.lead_u_before(te);
      plan_.leader_a[k - 1] = c_.lead_a(te);
    } else {
      plan_.leader_u[k - 1] = c_.leader.speed(te);
    }
  }
}

bool WavefrontEngine::sees_jump(double t1) const {
  if (c_.speed_jumps.empty() || c_.n == 0) return false;
  const double s = t1 - c_.tau[1];
  return c_.lead_u_before(s) != c_.lead_u_after(s);
}

void WavefrontEngine::end_block() {
  hist_peak_ = std::max(hist_peak_, plan_.block_peak);
  // The next block's tail: the History's rows, from its oldest one on (euler: the last w rows).
  const std::size_t w_next = tail_rows_out();
  plan_.tt.erase(plan_.tt.begin(), plan_.tt.end() - static_cast<long>(w_next));
  w_ = w_next;
  if (jump_at_end_) add_right_limits();
}

// RkStepper::after_accept, on the tails: the block ended where follower 1 sees
// the leader's speed jump (t1 = t_jump + tau_1); the last row holds the left
// limits, and a second row at the same time the right limits, from which the
// next block starts (lookups at t1 read the later of two equal times).
void WavefrontEngine::add_right_limits() {
  const double t1 = plan_.tt.back(), s = t1 - c_.tau[1];
  tails_.grow(last_ - first_, w_, w_ + 1);
  for (std::size_t i = first_; i < last_; ++i) {
    tails_.x(i)[w_] = tails_.x(i)[w_ - 1];
    tails_.u(i)[w_] = tails_.u(i)[w_ - 1];
    tails_.a(i)[w_] = tails_.a(i)[w_ - 1];
  }
  plan_.tt.push_back(t1);
  ++w_;
  if (first_ > 0) return;        // the leader and follower 1 belong to the engine ahead
  const std::size_t w = w_ - 1;  // the new row; the rows before it are 0..w - 1
  // Follower 1's command from the right limit (History::locate's row and Span, on its column).
  std::size_t r = 0;
  while (r + 1 < w && plan_.tt[r + 1] <= s) ++r;
  if (r + 1 >= w) r = w - 2;
  const History::Span sp = History::span_between(plan_.tt[r], plan_.tt[r + 1], s, r, r + 1, false);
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

void WavefrontEngine::start() {
  std::vector<double> x(n1_), u(n1_), a(n1_);
  initial_state(x, u, a);
  show_start(obs_, c_, x, u, a);
}

void WavefrontEngine::skip(std::size_t count, SimulationResult& res) {
  t_ = res.final_time = advance_silently(count, blocks_, res.steps);
}

bool WavefrontEngine::advance(SimulationResult& res) {
  const std::size_t K = next_block(t_, blocks_);
  block_ = blocks_;
  const std::size_t bad = pass(K, Pass::Optimistic);
  if (bad <= K) {
    obs_.discard_block();
    stop_in_block(bad, res);
    return false;
  }
  obs_.commit_block();
  res.steps += K;
  t_ = res.final_time = plan_.tt.back();
  end_block();
  ++blocks_;
  return true;
}

void WavefrontEngine::stop_in_block(std::size_t bad, SimulationResult& res) {
  // The model broke down at row `bad` of this block, and the tails are half
  // advanced: compute again from t = 0 to the block's start, find how it
  // broke down (the row-by-row check, on whole rows), then show the
  // observers the block up to where the run stops.
  begin_run();
  std::size_t replayed = 0, replayed_steps = 0;
  const double t = advance_silently(blocks_, replayed, replayed_steps);
  next_block(t, blocks_);
  // Shortened, the block keeps its leader rows (a prefix) and plans its Spans again.
  plan_.tt.resize(w_ + bad);
  if (rk4_) plan_rk4_block();
  pass(bad, Pass::Probe);
  const double* pr = probe_.data();
  const StopEvent ev =
      c_.check(plan_.tt[w_ + bad - 2], pr, plan_.tt[w_ + bad - 1], pr + n1_, pr + 2 * n1_, pr + 3 * n1_);
  const std::size_t shown = ev.cause == StopCause::NonFinite ? bad - 1 : bad;
  if (shown > 0) {
    plan_.tt.resize(w_ + shown);
    if (rk4_) plan_rk4_block();
    block_ = blocks_;
    pass(shown, Pass::Deliver);
    obs_.commit_block();
    hist_peak_ = std::max(hist_peak_, plan_.block_peak);
  }
  res.steps += shown;
  res.final_time = plan_.tt[w_ - 1 + shown];
  res.stop = ev;
  // The last accepted row: row `bad` itself, or for a non-finite row the one before it.
  const bool last = shown == bad;
  res.final_position.assign(pr + (last ? n1_ : 0), pr + (last ? 2 * n1_ : n1_));
  res.final_speed.assign(pr + (last ? 2 * n1_ : 4 * n1_), pr + (last ? 3 * n1_ : 5 * n1_));
  broke_ = true;
}

void WavefrontEngine::finish(SimulationResult& res) {
  if (!broke_) {
    res.final_position.resize(n1_);
    res.final_speed.resize(n1_);
    state_at_end(res.final_position, res.final_speed);
  }
  res.history_rows = history_rows();
}

double WavefrontEngine::advance_silently(std::size_t count, std::size_t& blocks, std::size_t& steps) {
  double t = 0.0;
  for (; blocks < count && grid_->more(t); ++blocks) {
    const std::size_t K = next_block(t, blocks);
    pass(K, Pass::Silent);
    steps += K;
    t = plan_.tt.back();
    end_block();
  }
  return t;
}

}  // namespace wavefront

bool wavefront_applies(const SimContext& c) {
  if (c.ring) return false;         // on a ring car 1 follows car N within the block
  if (c.reads_v_now) return false;  // its chunks evaluate steps ahead, from delayed rows only
  if (c.settings.method == Method::Euler) return true;
  if (c.settings.method != Method::Rk4) return false;
  for (std::size_t i = 1; i <= c.n; ++i)
    if (!(c.tau[i] > 0)) return false;
  return true;
}

SimulationResult run_wavefront(const SimContext& c, BlockObserver& obs) {
  wavefront::WavefrontEngine e(c, obs);
  return drive(c, e, obs);
}

}  // namespace ccfm::detail
