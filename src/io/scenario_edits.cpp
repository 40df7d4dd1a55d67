// Edits of the parsed TOML document before it is read: `count` expansion,
// `--set` overrides (with their own checks) and, after a profile switch, the
// old profile's keys dropped.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <map>

#include "ccfm/core/error.hpp"
#include "ccfm/io/scenario.hpp"
#include "core/charconv.hpp"
#include "io/scenario_internal.hpp"

namespace ccfm {

namespace detail {

// [[vehicle]] tables with `count = n` stand for n followers; each is read from
// the same table (copied only if --set addresses it), so that a platoon of a
// million followers costs a million small values, not a million tables.
constexpr std::int64_t kMaxFollowers = 1'000'000;

void expand_counts(toml::table& root, ParseContext& ctx) {
  toml::node* n = root.get("vehicle");
  if (!n) return;
  toml::array* arr = n->as_array();
  if (!arr) throw InputError(location(n->source()) + "vehicle: must be an array of tables ([[vehicle]])");
  for (std::size_t j = 0; j < arr->size(); ++j) {
    toml::table* t = (*arr)[j].as_table();
    if (!t) throw InputError(location((*arr)[j].source()) + "vehicle." + std::to_string(j + 1) + ": must be a table");
    int64_t count = 1;
    if (const toml::node* c = t->get("count")) {
      auto v = c->value_exact<int64_t>();
      const auto room = kMaxFollowers - static_cast<int64_t>(ctx.vehicle_src.size());
      if (!v || *v < 1 || *v > room)
        throw InputError(location(c->source()) + "vehicle." + std::to_string(j + 1) + ".count = " +
                         echo(std::string(ctx.raw(c->source()).value_or("?"))) + ": must be an integer in [1, " +
                         std::to_string(room) + "] (at most " + std::to_string(kMaxFollowers) + " followers in all)");
      count = *v;
    }
    t->erase("count");
    if (static_cast<int64_t>(ctx.vehicle_src.size()) + count > kMaxFollowers)
      throw InputError(location(t->source()) + "vehicle: at most " + std::to_string(kMaxFollowers) +
                       " followers in all");
    ctx.vehicle_src.insert(ctx.vehicle_src.end(), static_cast<std::size_t>(count), t);
    ctx.vehicle_orig.insert(ctx.vehicle_orig.end(), static_cast<std::size_t>(count), t);
  }
}

void apply_count_override(toml::table& root, const Override& o, ParseContext& ctx) {
  toml::node* n = root.get("vehicle");
  toml::array* arr = n ? n->as_array() : nullptr;
  const std::size_t tables = arr ? arr->size() : 0;
  if (tables != 1 || !(*arr)[0].is_table())
    throw InputError("--set count = " + echo(o.value) +
                     ": sets the number of followers (a ring's cars) of a scenario whose followers come from one "
                     "[[vehicle]] table; this one has " +
                     std::to_string(tables) + " (give each table its count in the file)");
  std::int64_t count = 0;
  const char* b = o.value.data();
  const auto [ptr, ec] = std::from_chars(b, b + o.value.size(), count);
  if (ec != std::errc() || ptr != b + o.value.size() || count < 1 || count > kMaxFollowers)
    throw InputError("--set: count = " + echo(o.value) + ": must be an integer in [1, " +
                     std::to_string(kMaxFollowers) + "]");
  (*arr)[0].as_table()->insert_or_assign("count", count);
  ctx.overridden.insert(o.key);
  ctx.override_raw[o.key] = o.value;
}

namespace {

std::size_t override_index(const std::string& p, std::size_t size, const std::string& key) {
  std::size_t idx = 0;
  auto [ptr, ec] = std::from_chars(p.data(), p.data() + p.size(), idx);
  if (ec != std::errc() || ptr != p.data() + p.size() || idx < 1 || idx > size)
    throw KeyError("--set " + key + ": index " + p + " must be in [1, " + std::to_string(size) + "]");
  return idx;
}

// The table that holds the last part of parts[from..], creating tables on the way.
toml::table& override_parent(toml::table& start, const std::vector<std::string>& parts, std::size_t from,
                             const std::string& key) {
  toml::node* cur = &start;
  for (std::size_t j = from; j + 1 < parts.size(); ++j) {
    const std::string& p = parts[j];
    if (toml::array* arr = cur->as_array()) {
      cur = arr->get(override_index(p, arr->size(), key) - 1);
    } else if (toml::table* t = cur->as_table()) {
      if (!t->get(p)) t->insert(p, toml::table{});
      cur = t->get(p);
    } else {
      throw KeyError("--set " + key + ": '" + p + "' is not a table");
    }
  }
  toml::table* t = cur->as_table();
  if (!t) throw KeyError("--set " + key + ": the parent of '" + parts.back() + "' is not a table");
  return *t;
}

// "a.b.c" -> {"a", "b", "c"}, keeping empty parts so that "m." and "a..b" are refused.
std::vector<std::string> split_key(const std::string& key) {
  std::vector<std::string> parts;
  std::size_t from = 0;
  for (std::size_t dot; (dot = key.find('.', from)) != std::string::npos; from = dot + 1)
    parts.push_back(key.substr(from, dot - from));
  parts.push_back(key.substr(from));
  return parts;
}

// A value that reads as a number but is no double (1e999, 1e-400): the parser
// would take it as text, or as 0. Empty when the text is not such a number.
std::string unrepresentable_number(const std::string& v) {
  if (v.empty()) return {};
  const char* b = v.data();
  const char* e = b + v.size();
  if (*b == '+') ++b;
  double x = 0;
  const auto [ptr, ec] = detail::parse_double(b, e, x);
  if (ptr != e || ec != std::errc::result_out_of_range) return {};
  const auto exp_at = v.find_first_of("eE");
  const bool tiny = exp_at != std::string::npos && v.find('-', exp_at) != std::string::npos;
  return tiny ? "too small to represent as a double (it would be read as 0)"
              : "out of range: larger than the largest double";
}

}  // namespace

void apply_override(toml::table& root, const Override& o, ParseContext& ctx) {
  // vehicle.*.KEY: every follower (after `count` expansion), as if each were named.
  if (o.key.rfind("vehicle.*.", 0) == 0 && o.key.size() > 10) {
    for (std::size_t k = 1; k <= ctx.vehicle_src.size(); ++k)
      apply_override(root, {"vehicle." + std::to_string(k) + o.key.substr(9), o.value}, ctx);
    return;
  }
  ctx.overridden.insert(o.key);
  ctx.override_raw[o.key] = o.value;
  const std::string shown = echo(o.key);
  const std::vector<std::string> parts = split_key(o.key);
  if (std::any_of(parts.begin(), parts.end(), [](auto& p) { return p.empty(); }))
    throw KeyError("--set " + shown + ": malformed key (use dotted names like vehicle.3.tau)");
  if (parts.back() == "count" && parts[0] == "vehicle")
    throw InputError("--set " + shown +
                     ": count belongs in the scenario file (it expands a [[vehicle]] table into "
                     "several followers before --set applies; address one of them as vehicle.K.KEY)");
  if (o.value.find_first_of("\n\r") != std::string::npos)
    throw InputError("--set " + shown + ": the value holds a line break; give a single value");
  if (const std::string why = unrepresentable_number(o.value); !why.empty())
    throw InputError("--set: " + shown + " = " + echo(o.value) + ": " + why);
  toml::table* t = nullptr;
  if (parts[0] == "vehicle") {
    // vehicle.K.key: the K-th follower (after `count` expansion), in its own copy.
    if (parts.size() < 3) throw KeyError("--set " + shown + ": address one vehicle's key, like vehicle.3.tau");
    const std::size_t k = override_index(parts[1], ctx.vehicle_src.size(), shown) - 1;
    auto [it, fresh] = ctx.vehicle_copies.try_emplace(k);
    if (fresh) it->second = *ctx.vehicle_src[k];
    ctx.vehicle_src[k] = &it->second;
    t = &override_parent(it->second, parts, 2, shown);
  } else {
    t = &override_parent(root, parts, 0, shown);
  }
  // The value as a TOML value if it is one (number, bool, "string"), else a bare string.
  toml::table parsed;
  try {
    parsed = toml::parse(defuse_toml_parser_trap("v = " + o.value), std::string_view("--set " + o.key));
  } catch (const toml::parse_error&) {
    parsed = toml::table{{"v", o.value}};
  }
  t->insert_or_assign(parts.back(), *parsed.get("v"));
}

// Each profile's keys, so that switching the profile with --set drops the old one's.
const std::map<std::string, std::vector<const char*>>& profile_keys() {
  static const std::map<std::string, std::vector<const char*>> keys{
      {"constant", {"profile", "speed"}},
      {"exponential", {"profile", "speed", "rate"}},
      {"step", {"profile", "speed", "initial_speed", "time"}},
      {"dip", {"profile", "speed", "depth", "time", "duration"}},
      {"sine", {"profile", "speed", "amplitude", "period"}},
      {"table", {"profile", "speed", "file"}},
  };
  return keys;
}

// After `--set leader.profile=...`: the file's keys of the profile it replaced
// are dropped (keys given by --set are kept, and checked as usual).
void drop_replaced_profile_keys(toml::table& root, const ParseContext& ctx) {
  if (!ctx.overridden.count("leader.profile")) return;
  toml::table* lt = root.get_as<toml::table>("leader");
  if (!lt) return;
  const auto* p = lt->get_as<std::string>("profile");
  if (!p) return;
  const auto it = profile_keys().find(p->get());
  if (it == profile_keys().end()) return;
  std::vector<std::string> drop;
  for (auto&& [k, v] : *lt) {
    const std::string key(k.str());
    const bool own = std::any_of(it->second.begin(), it->second.end(), [&](const char* a) { return key == a; });
    const bool of_other = std::any_of(profile_keys().begin(), profile_keys().end(), [&](auto& kv) {
      return std::any_of(kv.second.begin(), kv.second.end(), [&](const char* a) { return key == a; });
    });
    if (!own && of_other && !ctx.overridden.count("leader." + key)) drop.push_back(key);
  }
  for (const auto& k : drop) lt->erase(k);
}

}  // namespace detail

Override Override::parse(const std::string& text) {
  const auto eq = text.find('=');
  auto trim = [](std::string s) {
    const auto b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
    return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
  };
  if (eq == std::string::npos || trim(text.substr(0, eq)).empty())
    throw InputError("--set " + echo(text) + ": expected KEY=VALUE (for example vehicle.3.tau=0.5)");
  return {trim(text.substr(0, eq)), trim(text.substr(eq + 1))};
}

}  // namespace ccfm
