#include "ccfm/delay_loop.hpp"

#include <cmath>

namespace ccfm {

bool at_most_threshold(double x, double threshold) { return x <= threshold * (1.0 + kBoundaryTolerance); }
bool on_threshold(double x, double threshold) { return std::abs(x - threshold) <= kBoundaryTolerance * threshold; }

Regime classify(double gt) {
  if (on_threshold(gt, threshold::kHopf)) return Regime::HopfBoundary;
  if (gt > threshold::kHopf) return Regime::Unstable;
  if (at_most_threshold(gt, threshold::kNonOscillatory)) return Regime::NonOscillatory;
  if (at_most_threshold(gt, threshold::kStringStable)) return Regime::OscillatoryStringStable;
  return Regime::OscillatoryStringUnstable;
}

std::string describe(Regime r) {
  switch (r) {
    case Regime::NonOscillatory: return "stable, non-oscillatory";
    case Regime::OscillatoryStringStable: return "stable, oscillatory, string stable";
    case Regime::OscillatoryStringUnstable: return "stable, oscillatory, string unstable";
    case Regime::HopfBoundary: return "on the Hopf boundary";
    case Regime::Unstable: return "unstable";
  }
  return "?";
}

}  // namespace ccfm
