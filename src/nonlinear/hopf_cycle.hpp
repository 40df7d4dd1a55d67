#pragma once
// Private to the nonlinear layer: a Hopf point whose cycle is not tied to a
// continuum (GHR with m = 0 or l = 0, any law with a spacing policy, a ring),
// classed from c1: supercritical (Re c1 < 0: a stable cycle) or subcritical,
// with the amplitude coefficient K = 2 / sqrt(|mu2|) of the normalised state;
// degenerate when Re c1 vanishes to 1e-12 of max(1, |c1|). The cycle,
// A^2 = K^2 (kappa - kappa_cr) sign(mu2), lies above kappa_cr where
// mu2 = -Re c1 / alpha' > 0: for a platoon losing stability as kappa grows
// (alpha' > 0) a supercritical cycle is above, for a delay-free ring turning
// stable (alpha' < 0) below.
#include <algorithm>
#include <cmath>

#include "ccfm/nonlinear/boundary.hpp"

namespace ccfm::detail {

/// Sets r.classification, and for a cycle r.amplitude_coefficient and
/// r.limit_cycle_side, from r.c1 and r.mu2; the explanation is the caller's.
inline void classify_cycle(BoundaryAnalysis& r) {
  if (std::abs(r.c1.real()) <= 1e-12 * std::max(1.0, std::abs(r.c1))) {
    r.classification = BoundaryClass::Degenerate;
    return;
  }
  const bool super = r.c1.real() < 0;
  r.classification = super ? BoundaryClass::Supercritical : BoundaryClass::Subcritical;
  r.amplitude_coefficient = 2.0 / std::sqrt(std::abs(r.mu2));
  r.limit_cycle_side = r.mu2 > 0 ? "above" : "below";
}

}  // namespace ccfm::detail
