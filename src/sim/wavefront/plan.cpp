// The wavefront engine's planning (plan.hpp): a block's Spans and their plan,
// and the per-thread memo of them.
#include "sim/wavefront/plan.hpp"

#include <algorithm>
#include <limits>

#include "sim/wavefront/engine.hpp"

namespace ccfm::detail::wavefront {

namespace {

bool same_weights(const History::Span& a, const History::Span& b) {
  return a.w00 == b.w00 && a.w10 == b.w10 && a.w01 == b.w01 && a.w11 == b.w11;
}

}  // namespace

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

RunMemo* RunMemo::for_run(const SimContext& c, const std::vector<double>& taus, bool rk4, bool table, int lead_group) {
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

// The block's Spans, and the rows the History would drop: its oldest row
// after each step (the last row at or before t - tau_max, keeping two).
void WavefrontEngine::plan_rk4_block() {
  const std::size_t K = plan_.tt.size() - w_;
  plan_.hist_first = 0;
  plan_.block_peak = 0;
  for (std::size_t k = 1; k <= K; ++k) {
    const std::size_t p = w_ - 1 + k;  // the new row's position; the History then holds plan_.hist_first..p
    plan_.block_peak = std::max(plan_.block_peak, p - plan_.hist_first + 1);
    const double t_min = plan_.tt[p] - c_.tau_max;
    while (p - plan_.hist_first + 1 > 2 && plan_.tt[plan_.hist_first + 1] <= t_min) ++plan_.hist_first;
  }
  plan_.w_out = plan_.tt.size() - plan_.hist_first;
  span_one_group_ = -1;
  if (table_) {
    plan_.spans.resize(c_.taus.size() * 2 * K);
    plan_.plans.resize(c_.taus.size());
    for (std::size_t g = 0; g < c_.taus.size(); ++g) {
      span_one_group_ = -1;
      const History::Span* s = group_spans(static_cast<int>(g));
      if (!(plan_one_.between && plan_one_.from == 1))
        std::copy(s, s + 2 * K, plan_.spans.begin() + static_cast<long>(g * 2 * K));
      plan_.plans[g] = plan_one_;
    }
  }
  // Without the table, the lead group's spans are computed here for the leader's values (plan_.lead_x, plan_.lead_u).
  if (!table_ && lead_group_ >= 0) group_spans(lead_group_);
}

// The Spans of group g's lookups at t + c h - tau_g (c = 1/2, then 1) for each
// step of the block, found as History::locate finds them: the last row at or
// before s among the rows held when the step starts.
const History::Span* WavefrontEngine::group_spans(int g) {
  const std::size_t K = plan_.tt.size() - w_;
  if (span_one_group_ == g) return span_one_.data();
  span_one_.resize(2 * K);
  const bool lead = g == lead_group_;
  if (lead) {
    plan_.lead_x.resize(2 * K);
    plan_.lead_u.resize(2 * K);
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
    plan_.lead_x[2 * (k - 1) + static_cast<std::size_t>(cv)] = c_.lead_x(s);
    plan_.lead_u[2 * (k - 1) + static_cast<std::size_t>(cv)] = cv == 1 ? c_.lead_u_before(s) : c_.lead_u(s);
  };
  auto step_spans = [&](std::size_t k) {
    const std::size_t size = w_ - 1 + k;  // rows held: positions 0..size - 1
    const double t = plan_.tt[size - 1], h = plan_.tt[size] - t;
    long long k_step = tk_[size - 1];
    if (k_step >= 0 && static_cast<double>(k_step + 1) * H - t != h) k_step = -1;  // a cut step (RkStepper's test)
    for (int cv = 0; cv < 2; ++cv) {
      const double c = cv == 0 ? 0.5 : 1.0;
      const double s = t + c * h - tau;
      std::size_t r = std::min(hint[cv], size - 1);
      while (r > 0 && plan_.tt[r] > s) --r;
      while (r + 1 < size && plan_.tt[r + 1] <= s) ++r;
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
        out = History::span_between(plan_.tt[r], plan_.tt[r + 1], s, r, r + 1, false);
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
  const double margin = 16 * std::numeric_limits<double>::epsilon() * std::max(plan_.tt.back() + H, tau);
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
        const double t = plan_.tt[w_ - 2 + k], h = plan_.tt[w_ - 1 + k] - t;
        for (int cv = 0; cv < 2; ++cv) lead_values(k, cv, t + (cv == 0 ? 0.5 : 1.0) * h - tau);
      }
    return span_one_.data();
  }
  for (std::size_t k = 2; k <= K; ++k) step_spans(k);
  plan_one_ = plan_of(span_one_.data(), K, w_);
  return span_one_.data();
}

}  // namespace ccfm::detail::wavefront
