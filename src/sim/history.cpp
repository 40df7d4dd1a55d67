#include "ccfm/sim/history.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "ccfm/core/hermite.hpp"

namespace ccfm {

History::History(std::size_t columns, bool corrections, std::size_t initial_rows)
    : cols_(columns), corrections_(corrections), cap_(std::max<std::size_t>(initial_rows, 4)) {
  t_.resize(cap_);
  for (auto* v : {&x_, &u_, &a_}) v->resize(cap_ * cols_);
  // Either the dense-output corrections or the midpoints, never both.
  auto& extra1 = corrections_ ? cx_ : xm_;
  auto& extra2 = corrections_ ? cu_ : um_;
  extra1.resize(cap_ * cols_);
  extra2.resize(cap_ * cols_);
}

History::Base History::base() const {
  return {x_.data(),
          u_.data(),
          a_.data(),
          corrections_ ? cx_.data() : nullptr,
          corrections_ ? cu_.data() : nullptr,
          corrections_ ? nullptr : xm_.data(),
          corrections_ ? nullptr : um_.data()};
}

void History::grow() {
  History bigger(cols_, corrections_, cap_ * 2);
  for (std::size_t k = 0; k < size_; ++k)
    bigger.push(time(k), x(k), u(k), a(k), corrections_ ? cx(k) : nullptr, corrections_ ? cu(k) : nullptr);
  bigger.peak_ = peak_;
  bigger.dropped_ = dropped_;
  *this = std::move(bigger);
}

void History::store_midpoint() {
  if (corrections_ || size_ < 2) return;
  const double dt = time(size_ - 1) - time(size_ - 2);
  const std::size_t p0 = phys(size_ - 2) * cols_, p1 = phys(size_ - 1) * cols_;
  const HermiteWeights w = hermite_weights(0.5, dt);  // 1/2, dt/8, 1/2, -dt/8
  for (std::size_t i = 0; i < cols_; ++i) {
    xm_[p1 + i] = w(x_[p0 + i], u_[p0 + i], x_[p1 + i], u_[p1 + i]);
    um_[p1 + i] = w(u_[p0 + i], a_[p0 + i], u_[p1 + i], a_[p1 + i]);
  }
}

void History::push(double t, const double* x, const double* u, const double* a, const double* cx, const double* cu) {
  if (size_ > 0 && t < time(size_ - 1)) throw std::logic_error("History::push: time went backwards");
  if (size_ == cap_) grow();
  const std::size_t p = phys(size_);
  t_[p] = t;
  std::copy(x, x + cols_, &x_[p * cols_]);
  std::copy(u, u + cols_, &u_[p * cols_]);
  std::copy(a, a + cols_, &a_[p * cols_]);
  if (corrections_) {
    if (cx)
      std::copy(cx, cx + cols_, &cx_[p * cols_]);
    else
      std::fill_n(&cx_[p * cols_], cols_, 0.0);
    if (cu)
      std::copy(cu, cu + cols_, &cu_[p * cols_]);
    else
      std::fill_n(&cu_[p * cols_], cols_, 0.0);
  }
  ++size_;
  peak_ = std::max(peak_, size_);
  store_midpoint();
}

History::Slot History::next_slot() {
  if (size_ == cap_) grow();
  const std::size_t p = phys(size_) * cols_;
  return {&x_[p], &u_[p], &a_[p], corrections_ ? &cx_[p] : nullptr, corrections_ ? &cu_[p] : nullptr};
}

void History::push_next(double t) {
  if (size_ > 0 && t < time(size_ - 1)) throw std::logic_error("History::push_next: time went backwards");
  t_[phys(size_)] = t;
  ++size_;
  peak_ = std::max(peak_, size_);
  store_midpoint();
}

void History::drop_before(double t_min) {
  // Row 0 is needed while row 1 is later than t_min (it brackets t_min).
  while (size_ > 2 && time(1) <= t_min) {
    head_ = (head_ + 1) % cap_;
    --size_;
    ++dropped_;
  }
}

std::size_t History::row_at_or_before(double s) const {
  std::size_t lo = 0, hi = size_;
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    (time(mid) <= s ? lo : hi) = mid;
  }
  return lo;
}

History::Span History::locate(double s) const { return span_at(row_at_or_before(s), s); }

std::size_t History::row_from_hint(double s, std::size_t& hint) const {
  // The same row as the binary search: the last with time <= s, or row 0.
  std::size_t k = hint > dropped_ ? std::min(hint - dropped_, size_ - 1) : 0;
  while (k > 0 && time(k) > s) --k;
  while (k + 1 < size_ && time(k + 1) <= s) ++k;
  hint = dropped_ + k;
  return k;
}

History::Span History::locate(double s, std::size_t& hint) const { return span_at(row_from_hint(s, hint), s); }

History::Span History::locate(double s, std::size_t& hint, const GridStep& g) const {
  const std::size_t found = row_from_hint(s, hint);
  if (g.k < 0 || corrections_) return span_at(found, s);
  const std::size_t r = found + 1 >= size_ ? size_ - 2 : found;  // span_at's interval
  const long long kr = grid_index(time(r), g.H);
  if (kr < 0 || grid_index(time(r + 1), g.H) != kr + 1) return span_at(found, s);
  return span_on_grid(g.k - kr, g.c, g.tau_over_H, g.H, phys(r) * cols_, phys(r + 1) * cols_);
}

long long History::grid_index(double t, double H) {
  if (!(H > 0) || !(t >= 0)) return -1;
  const auto k = static_cast<long long>(std::nearbyint(t / H));
  return static_cast<double>(k) * H == t ? k : -1;
}

History::Span History::span_on_grid(long long j, double c, double tau_over_H, double H, std::size_t off0,
                                    std::size_t off1) {
  const double th = (static_cast<double>(j) + c) - tau_over_H;
  // theta's own rounding (of j + c - tau/H) is a few ulps of j + 2.
  const double tol = 16 * std::numeric_limits<double>::epsilon() * (static_cast<double>(std::abs(j)) + 2);
  if (std::abs(th) <= tol) return Span{off0, off0, 1, 0, 0, 0, 0, Span::At::Row};
  if (std::abs(th - 1) <= tol) return Span{off1, off1, 1, 0, 0, 0, 0, Span::At::Row};
  if (std::abs(th - 0.5) <= tol) {
    const HermiteWeights w = hermite_weights(0.5, H);
    return Span{off0, off1, w.w00, w.w10, w.w01, w.w11, 0, Span::At::Midpoint};
  }
  const HermiteWeights w = hermite_weights(std::clamp(th, 0.0, 1.0), H);
  return Span{off0, off1, w.w00, w.w10, w.w01, w.w11, 0, Span::At::Between};
}

History::Span History::span_at(std::size_t lo, double s) const {
  std::size_t r = lo;
  if (r + 1 >= size_) r = size_ - 2;  // s at the newest row: use the last interval at theta = 1
  return span_between(time(r), time(r + 1), s, phys(r) * cols_, phys(r + 1) * cols_, corrections_);
}

History::Span History::span_between(double t0, double t1, double s, std::size_t off0, std::size_t off1,
                                    bool corrections) {
  const double dt = t1 - t0;
  // Within a few ulps of a row or of a midpoint: read it (the common case for a fixed step that divides tau).
  const double tol = 8 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(s));
  if (std::abs(s - t0) <= tol) return Span{off0, off0, 1, 0, 0, 0, 0, Span::At::Row};
  if (std::abs(s - t1) <= tol) return Span{off1, off1, 1, 0, 0, 0, 0, Span::At::Row};
  if (!corrections && dt > 0 && std::abs(s - 0.5 * (t0 + t1)) <= tol) {
    const HermiteWeights w = hermite_weights(0.5, dt);
    return Span{off0, off1, w.w00, w.w10, w.w01, w.w11, 0, Span::At::Midpoint};
  }
  const double th = dt > 0 ? std::clamp((s - t0) / dt, 0.0, 1.0) : 0.0;
  const double om = 1.0 - th;
  const HermiteWeights w = hermite_weights(th, dt);
  return Span{off0, off1, w.w00, w.w10, w.w01, w.w11, corrections ? th * th * om * om : 0.0, Span::At::Between};
}

}  // namespace ccfm
