#pragma once
// Private to `robust`: what its two routes share. The closed-form route
// (robust.cpp) judges GHR platoons on an open road from the paper's regime
// thresholds; the sampled route (robust_sampled.cpp) judges any law and rings
// by the spectrum engine at each draw.
#include <cstdint>
#include <vector>

#include "ccfm/studies/robust.hpp"

namespace ccfm::detail {

/// Parameter p's value in sample j of stream `stream` (0: the Monte Carlo
/// draws; 1: the independent second matrix of the Sobol estimator). An
/// unbounded distribution's rare draws beyond the key's range are drawn again.
double draw(const UncertainParameter& p, std::uint64_t seed, std::size_t j, std::size_t param, int stream);

/// The first-order index Var(E[y | x]) / Var(y) from given data (robust.cpp).
SobolIndex given_data_index(const std::vector<double>& x, const std::vector<double>& y);

/// The sampled route: fills r.worst, r.drawn, r.fails, r.per_vehicle (open
/// roads) and r.sensitivity (given-data indices) for any law, on either road.
void sample_verdicts(const StudyCase& s, const RobustOptions& opt, RobustResult& r, const Progress& progress);

}  // namespace ccfm::detail
