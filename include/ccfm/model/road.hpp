#pragma once
// The road: open (the paper's platoon behind a prescribed leader) or a ring of
// circumference L, on which every car follows the one ahead and car 1 follows
// car N across the seam (the Sugiyama experiment). docs/ring.md.
#include <cstddef>
#include <optional>
#include <vector>

namespace ccfm {

class Platoon;

enum class RoadKind { Open, Ring };

struct Road {
  RoadKind kind = RoadKind::Open;
  double length = 0.0;  // m, the ring's circumference (ring only)
  double speed = 0.0;   // m/s, the ring's uniform-flow speed (ring only)
  bool ring() const noexcept { return kind == RoadKind::Ring; }
  bool operator==(const Road&) const = default;
};

/// The uniform flow of a ring: one speed, and each car's spacing (m, car i's at [i - 1]) summing to L.
struct RingFlow {
  double speed = 0.0;
  std::vector<double> spacing;
};

/// The ring's uniform flow. Under a law with a spacing policy, the speed U at
/// which the cars' equilibrium spacings s_i*(U) sum to `length` (the lowest
/// such U, found on a grid of speeds up to 100 m/s and refined by bisection to
/// rounding); `speed` must then be empty. Under GHR, whose equilibria are a
/// continuum, `speed` is required and every car is spaced length / N.
/// ValidationError ("road.length", "road.speed") when there is none.
RingFlow ring_flow(const Platoon& platoon, double length, std::optional<double> speed);

}  // namespace ccfm
