#pragma once
// The wavefront engine's storage (engine.hpp): per vehicle the tail of rows the
// next block's delayed lookups can reach (exactly the rows the row-by-row
// History would hold), and two scratch columns [tail | block] for the vehicle
// ahead and the vehicle itself.
#include <sys/mman.h>

#include <algorithm>
#include <cstddef>
#include <new>
#include <utility>
#include <vector>

#include "ccfm/core/hermite.hpp"
#include "ccfm/sim/history.hpp"

namespace ccfm::detail::wavefront {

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

}  // namespace ccfm::detail::wavefront
