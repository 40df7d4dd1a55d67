#pragma once
// The laws ccfm knows besides GHR, one line each in `OtherLaw`. GHR itself is
// held by Platoon in its own fields (the paper's m, l, kappa and each
// vehicle's alpha), so that everything written for the paper's model reads
// them as before. Readers, writers and the CLI find a law by its kName here.
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "ccfm/model/law.hpp"
#include "ccfm/model/laws/acc.hpp"
#include "ccfm/model/laws/custom.hpp"
#include "ccfm/model/laws/fvdm.hpp"
#include "ccfm/model/laws/idm.hpp"
#include "ccfm/model/laws/ovm.hpp"

namespace ccfm {

/// A law and each follower's parameters (params[i - 1] for follower i).
template <Law L>
struct LawFollowers {
  using law_type = L;
  L law;
  std::vector<typename L::Params> params;
};

using OtherLaw = std::variant<LawFollowers<laws::Acc>, LawFollowers<laws::Ovm>, LawFollowers<laws::Fvdm>,
                              LawFollowers<laws::Idm>, LawFollowers<laws::Custom>>;

/// Calls f(std::type_identity<L>{}) for each law of OtherLaw, in its order.
template <class F>
void for_each_other_law(F&& f) {
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    (f(std::type_identity<typename std::variant_alternative_t<I, OtherLaw>::law_type>{}), ...);
  }
  (std::make_index_sequence<std::variant_size_v<OtherLaw>>{});
}

/// Every law's name, "ghr" (the default) first.
inline std::vector<std::string> law_names() {
  std::vector<std::string> out{"ghr"};
  for_each_other_law([&](auto law) { out.emplace_back(decltype(law)::type::kName); });
  return out;
}

/// The law of OtherLaw named `name` (with no followers yet); nullopt for "ghr"
/// or a name no law has.
inline std::optional<OtherLaw> other_law_named(std::string_view name) {
  std::optional<OtherLaw> out;
  for_each_other_law([&](auto law) {
    using L = typename decltype(law)::type;
    if (name == L::kName) out = LawFollowers<L>{L{}, {}};
  });
  return out;
}

inline std::string law_name(const OtherLaw& law) {
  return std::visit([](const auto& lf) { return std::string(lf.law.kName); }, law);
}

}  // namespace ccfm
