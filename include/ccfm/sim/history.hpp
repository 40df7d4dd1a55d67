#pragma once
// The stored past of the platoon: rows (t, x[], u[], a[]) of accepted steps in a
// ring buffer, dropped once no delayed lookup can reach them, so memory is
// O(vehicles * max tau / step), not O(vehicles * steps).
#include <cstddef>
#include <vector>

namespace ccfm {

class History {
 public:
  /// With `corrections`, each row also holds the 4th-order terms of a
  /// Runge-Kutta continuous extension over the interval that ends at it.
  /// Without, each row holds the cubic Hermite midpoint of that interval:
  /// a fixed step that divides tau looks up only rows and midpoints.
  explicit History(std::size_t columns, bool corrections = false, std::size_t initial_rows = 16);

  /// Appends a row; times must not decrease (a repeated time marks a
  /// derivative jump: lookups at that time use the later row). `cx`, `cu`:
  /// the interval's dense-output corrections (ignored without corrections).
  void push(double t, const double* x, const double* u, const double* a, const double* cx = nullptr,
            const double* cu = nullptr);
  /// The storage of the next row, to be filled in place and then appended by
  /// push_next(t) (saves a copy per step). Invalidates earlier Spans.
  struct Slot {
    double *x, *u, *a, *cx, *cu;
  };
  Slot next_slot();
  void push_next(double t);
  /// Drops rows that no lookup at a time >= t_min can need.
  void drop_before(double t_min);

  std::size_t size() const noexcept { return size_; }
  std::size_t peak_size() const noexcept { return peak_; }
  double time(std::size_t k) const { return t_[phys(k)]; }  // k-th oldest row
  const double* x(std::size_t k) const { return &x_[phys(k) * cols_]; }
  const double* u(std::size_t k) const { return &u_[phys(k) * cols_]; }
  const double* a(std::size_t k) const { return &a_[phys(k) * cols_]; }
  const double* cx(std::size_t k) const { return &cx_[phys(k) * cols_]; }
  const double* cu(std::size_t k) const { return &cu_[phys(k) * cols_]; }

  /// The storage's base addresses (valid until the next push or next_slot).
  struct Base {
    const double *x, *u, *a, *cx, *cu, *xm, *um;
  };
  Base base() const;

  /// Cubic Hermite weights for a lookup at time s between two stored rows,
  /// plus theta^2 (1 - theta)^2 on the corrections when the history has them.
  /// Rows are held as offsets into the storage, so a Span is small enough to
  /// stay in registers in the per-vehicle loops.
  struct Span {
    enum class At : unsigned char { Between, Row, Midpoint };
    std::size_t lo, hi;         // element offsets of the two rows
    double w00, w10, w01, w11;  // value weights; w10 and w11 include the row spacing
    double wc;                  // correction weight (0 without corrections)
    At at;                      // Row: plain loads at lo; Midpoint: the stored midpoint at hi
    double x(const Base& b, std::size_t i) const {
      if (at == At::Row) return b.x[lo + i];
      if (at == At::Midpoint) return b.xm[hi + i];
      const double v = w00 * b.x[lo + i] + w10 * b.u[lo + i] + w01 * b.x[hi + i] + w11 * b.u[hi + i];
      return wc != 0.0 ? v + wc * b.cx[hi + i] : v;
    }
    double u(const Base& b, std::size_t i) const {
      if (at == At::Row) return b.u[lo + i];
      if (at == At::Midpoint) return b.um[hi + i];
      const double v = w00 * b.u[lo + i] + w10 * b.a[lo + i] + w01 * b.u[hi + i] + w11 * b.a[hi + i];
      return wc != 0.0 ? v + wc * b.cu[hi + i] : v;
    }
  };
  /// s must lie within [time(0), time(size() - 1)].
  Span locate(double s) const;
  /// The same, searching from `hint` (the row where the previous lookup of a
  /// delayed time that moves forward with the steps was found; 0 at first): a
  /// step or two instead of a binary search. Updates the hint.
  Span locate(double s, std::size_t& hint) const;
  /// The Span for s in the interval [t0, t1] between rows at element offsets
  /// off0 and off1: what locate returns once it has found the interval (for
  /// storage laid out differently, such as one vehicle's column).
  static Span span_between(double t0, double t1, double s, std::size_t off0, std::size_t off1, bool corrections);

  /// On a fixed grid of step H (its points k H, as FixedGrid forms them): the
  /// Span of a step [k H, (k + 1) H]'s delayed time (k + c) H - tau in the
  /// interval [r H, (r + 1) H], j = k - r, theta = (j + c) - tau / H. Taken
  /// from the integers, it is one Span for every step of a stretch without
  /// cuts, where from the times (fl(k H + c h - tau) - r H) theta moves in its
  /// last bits from step to step: the wavefront engine then uses one set of
  /// weights for a block, and both engines take this one, so they agree bit for bit.
  static Span span_on_grid(long long j, double c, double tau_over_H, double H, std::size_t off0, std::size_t off1);
  /// k when t is the grid point k H exactly, else -1 (a cut, the duration's last point, t < 0).
  static long long grid_index(double t, double H);
  /// A step's lookup on the fixed grid: the step starts at k H (k = -1: it is
  /// not one of the grid's steps), reads t + c h - tau.
  struct GridStep {
    double H = 0.0;  // 0: no fixed grid (locate's plain Span)
    long long k = -1;
    double c = 0.0, tau_over_H = 0.0;
  };
  /// locate(s, hint), with span_on_grid's Span where the step and the interval
  /// found are both the grid's (and the history has no corrections).
  Span locate(double s, std::size_t& hint, const GridStep& g) const;

 private:
  std::size_t phys(std::size_t k) const { return (head_ + k) % cap_; }
  std::size_t row_at_or_before(double s) const;  // the last row with time <= s (the later of equal times)
  std::size_t row_from_hint(double s, std::size_t& hint) const;  // the same, searched from hint (updated)
  Span span_at(std::size_t r, double s) const;
  void grow();
  void store_midpoint();  // of the interval ending at the newest row

  std::size_t cols_;
  bool corrections_;
  std::size_t cap_, head_ = 0, size_ = 0, peak_ = 0;
  std::size_t dropped_ = 0;  // rows dropped so far: row k is the (dropped_ + k)-th ever pushed
  std::vector<double> t_, x_, u_, a_, cx_, cu_, xm_, um_;
};

}  // namespace ccfm
