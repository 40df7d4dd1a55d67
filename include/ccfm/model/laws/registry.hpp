#pragma once
// The laws ccfm knows besides GHR, one line each in `OtherLaw`. GHR itself is
// held by Platoon in its own fields (the paper's m, l, kappa and each
// vehicle's alpha), so that everything written for the paper's model reads
// them as before.
#include <variant>
#include <vector>

#include "ccfm/model/law.hpp"
#include "ccfm/model/laws/acc.hpp"

namespace ccfm {

/// A law and each follower's parameters (params[i - 1] for follower i).
template <Law L>
struct LawFollowers {
  L law;
  std::vector<typename L::Params> params;
};

using OtherLaw = std::variant<LawFollowers<laws::Acc>>;

}  // namespace ccfm
