#pragma once
// String stability of the linearised platoon: the speed transfer function from
// vehicle i-1 to vehicle i is H_i(s) = g e^{-s tau} / (T s^2 + s + g e^{-s tau})
// (T the actuator lag). |H_i(jw)| <= 1 for all w iff g (tau + T) <= 1/2
// (classical for T = 0; docs/actuator-lag.md for T > 0).
#include <complex>
#include <functional>
#include <vector>

#include "ccfm/linear/delay_loop.hpp"

namespace ccfm {

std::complex<double> speed_transfer(const DelayLoop& loop, std::complex<double> s);

struct GainPeak {
  double gain;       // sup over w > 0 of the magnitude
  double frequency;  // rad/s where it is reached (0 for the w -> 0 limit)
};

/// sup_w |H(jw)| of one loop. Requires a locally stable loop (g tau < pi/2).
GainPeak peak_gain(const DelayLoop& loop);

/// For each i, sup_w prod_{j<=i} |H_j(jw)|: the worst amplification of a leader
/// speed oscillation at vehicle i. All loops must be locally stable.
/// O(N) in time and memory for platoons of repeated vehicles (`count`): each
/// prefix's peak is refined exactly (golden section, 1e-14 in w) while it has at
/// most 256 distinct consecutive loops, and beyond that on a 129-point local
/// grid updated vehicle by vehicle with a parabolic vertex (tested against the
/// exact refinement to 1e-9 relative). `progress(done, total)` is called every
/// 4096 vehicles.
std::vector<GainPeak> leader_amplification(const std::vector<DelayLoop>& loops,
                                           const std::function<void(std::size_t, std::size_t)>& progress = {});

}  // namespace ccfm
