#pragma once
// What a study (a sweep, a robustness study) starts from: the nominal case,
// what it may vary, and how to build the case at one of its points. The
// studies never read a file: the edge (io/scenario.hpp's study_case) supplies
// the builder, which applies key = value texts as --set does.
#include <functional>
#include <string>
#include <vector>

#include "ccfm/sim/simulate.hpp"
#include "ccfm/studies/uncertainty.hpp"

namespace ccfm {

/// One key = value of a study's point, as --set takes them ("vehicle.3.tau", "0.5").
struct Assignment {
  std::string key, value;
};

/// The case at a point: the base with `assignments` made, validated; with
/// `for_simulation` also for a run (errors located in the source). Throws
/// InputError for a value the model refuses, KeyError for a key with no place.
using CaseBuilder = std::function<SimulationCase(const std::vector<Assignment>& assignments, bool for_simulation)>;

struct StudyCase : SimulationCase {
  std::vector<UncertainParameter> uncertain;  // what `robust` samples (the base holds their nominal values)
  std::string source;                         // where the base came from, for messages
  CaseBuilder build;
};

}  // namespace ccfm
