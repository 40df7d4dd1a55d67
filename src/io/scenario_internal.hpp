#pragma once
// Private to the scenario parser: the edits of the parsed document before it
// is read (scenario_edits.cpp), shared with the reading (scenario.cpp).
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "ccfm/io/scenario.hpp"
#include "io/toml_reader.hpp"

namespace ccfm::detail {

/// [[vehicle]] tables with `count = n` become n entries of ctx.vehicle_src.
void expand_counts(toml::table& root, ParseContext& ctx);
/// `--set count=N` (and a study's `count` axis), before the counts expand: the
/// count of the scenario's one [[vehicle]] table (InputError when it has
/// several: which one would it be?).
void apply_count_override(toml::table& root, const Override& o, ParseContext& ctx);
/// One `--set KEY=VALUE`, written into the document (and recorded in ctx).
void apply_override(toml::table& root, const Override& o, ParseContext& ctx);
/// Every `KEY = { ... }` interval or distribution (m, l, leader.speed,
/// road.length, and each follower's tau, headway, actuator_lag and law
/// parameters: GHR's alpha, or `law`'s keys by its table), recorded and
/// replaced in the document by its nominal value (scenario_uncertain.cpp).
std::vector<UncertainParameter> extract_uncertain(toml::table& root, ParseContext& ctx, const OtherLaw* law);
/// After `--set leader.profile=...`, the file's keys of the profile it replaced.
void drop_replaced_profile_keys(toml::table& root, const ParseContext& ctx);
/// A long document parsed as two halves at once, when that gives the whole
/// one's tree (toml_halves.cpp); nothing if not, or on an error in either.
std::optional<toml::table> parse_toml_halves(const std::string& text, const std::string& source);
/// Each leader profile's keys, by profile name.
const std::map<std::string, std::vector<const char*>>& profile_keys();

}  // namespace ccfm::detail
