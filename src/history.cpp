#include "ccfm/history.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace ccfm {

History::History(std::size_t columns, bool corrections, std::size_t initial_rows)
    : cols_(columns), corrections_(corrections), cap_(std::max<std::size_t>(initial_rows, 4)) {
  t_.resize(cap_);
  x_.resize(cap_ * cols_);
  u_.resize(cap_ * cols_);
  a_.resize(cap_ * cols_);
  if (corrections_) {
    cx_.resize(cap_ * cols_);
    cu_.resize(cap_ * cols_);
  }
}

void History::grow() {
  History bigger(cols_, corrections_, cap_ * 2);
  for (std::size_t k = 0; k < size_; ++k)
    bigger.push(time(k), x(k), u(k), a(k), corrections_ ? cx(k) : nullptr, corrections_ ? cu(k) : nullptr);
  bigger.peak_ = peak_;
  *this = std::move(bigger);
}

void History::push(double t, const double* x, const double* u, const double* a, const double* cx,
                   const double* cu) {
  if (size_ > 0 && t < time(size_ - 1)) throw std::logic_error("History::push: time went backwards");
  if (size_ == cap_) grow();
  const std::size_t p = phys(size_);
  t_[p] = t;
  std::copy(x, x + cols_, &x_[p * cols_]);
  std::copy(u, u + cols_, &u_[p * cols_]);
  std::copy(a, a + cols_, &a_[p * cols_]);
  if (corrections_) {
    if (cx) std::copy(cx, cx + cols_, &cx_[p * cols_]);
    else std::fill_n(&cx_[p * cols_], cols_, 0.0);
    if (cu) std::copy(cu, cu + cols_, &cu_[p * cols_]);
    else std::fill_n(&cu_[p * cols_], cols_, 0.0);
  }
  ++size_;
  peak_ = std::max(peak_, size_);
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
}

void History::drop_before(double t_min) {
  // Row 0 is needed while row 1 is later than t_min (it brackets t_min).
  while (size_ > 2 && time(1) <= t_min) {
    head_ = (head_ + 1) % cap_;
    --size_;
  }
}

History::Span History::locate(double s) const {
  // Last row with time <= s (the later of two rows with the same time).
  std::size_t lo = 0, hi = size_;
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    (time(mid) <= s ? lo : hi) = mid;
  }
  std::size_t r = lo;
  if (r + 1 >= size_) r = size_ - 2;  // s at the newest row: use the last interval at theta = 1
  const double t0 = time(r), dt = time(r + 1) - t0;
  // Within a few ulps of a row: read it (the common case for a fixed step that divides tau).
  const double tol = 8 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(s));
  if (std::abs(s - t0) <= tol || std::abs(s - time(r + 1)) <= tol) {
    const std::size_t k = phys(std::abs(s - t0) <= tol ? r : r + 1) * cols_;
    return Span{k, k, 1.0, 0.0, 0.0, 0.0, 0.0, true};
  }
  const double th = dt > 0 ? std::clamp((s - t0) / dt, 0.0, 1.0) : 0.0;
  const double om = 1.0 - th;
  Span sp{phys(r) * cols_, phys(r + 1) * cols_,
          (1 + 2 * th) * om * om, th * om * om * dt, th * th * (3 - 2 * th), th * th * (th - 1) * dt,
          corrections_ ? th * th * om * om : 0.0, false};
  return sp;
}

}  // namespace ccfm
