#include "ccfm/scenario.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

// Header-only toml++: the same parser code in every build, sanitised and fuzzed with ours.
#define TOML_HEADER_ONLY 1
#include <toml++/toml.h>

#include "ccfm/error.hpp"
#include "ccfm/ranges.hpp"
#include "input_file.hpp"

namespace ccfm {

namespace fs = std::filesystem;

const std::string& default_scenario_toml() {
  static const std::string text = R"(# The paper's four-vehicle platoon (Sec. 9): vehicle 3 at its critical delay
# tau_cr = pi/7 s (the paper's "0.45"), so that kappa_cr = 1 for it.
m = 2.0
l = 1.0
kappa = 1.0

[leader]
speed = 10.0
profile = "exponential"   # u0(t) = 10 (1 - exp(-10 t)), as in the paper
rate = 10.0

[[vehicle]]
alpha = 0.5
tau = 0.5
headway = 20.0

[[vehicle]]
alpha = 0.6
tau = 0.4
headway = 20.0

[[vehicle]]
alpha = 0.7
tau = 0.4487989505128276   # pi/7
headway = 20.0

[[vehicle]]
alpha = 0.8
tau = 0.3
headway = 20.0

[simulation]
start = "cruise"   # followers at 10 m/s, 20 m apart; the leader starts from rest
duration = 400.0
)";
  return text;
}

namespace {

std::string location(const toml::source_region& src) {
  if (src.begin.line == 0) return "";
  std::string file = src.path ? *src.path : std::string("<input>");
  return echo(file, 200) + ":" + std::to_string(src.begin.line) + ":" + std::to_string(src.begin.column) + ": ";
}

// Where each field was read, so that a validation error can point at its line.
std::string defuse_toml_parser_trap(std::string text);
bool holds_defused(const std::string& v);

// Byte offset of 1-based code-point column `col` in a line (toml++ counts code points).
std::size_t byte_of_column(std::string_view line, std::size_t col) {
  std::size_t k = 0;
  for (std::size_t c = 1; c < col && k < line.size(); ++c) {
    ++k;
    while (k < line.size() && (static_cast<unsigned char>(line[k]) & 0xC0) == 0x80) ++k;
  }
  return k;
}

struct ParseContext {
  std::map<std::string, std::string> where;
  std::set<std::string> overridden;                 // full keys set by --set
  std::map<std::string, std::string> override_raw;  // full key -> the value as typed
  std::vector<std::string_view> lines;              // the text as written, for echoing values
  // Follower j is read from vehicle_src[j]: its [[vehicle]] table as written
  // (vehicle_orig[j], shared by the `count` repeats) or a copy made by --set vehicle.K....
  std::vector<const toml::table*> vehicle_src, vehicle_orig;
  std::map<std::size_t, toml::table> vehicle_copies;
  std::string where_of(const std::string& field) const {
    auto it = where.find(field);
    return it == where.end() ? "" : it->second;
  }
  [[noreturn]] void fail(const ValidationError& e) const {
    throw InputError(where_of(e.field()) + e.what());
  }
  // The source text of a region on one line, as the user wrote it.
  std::optional<std::string_view> raw(const toml::source_region& src) const {
    if (src.begin.line == 0 || src.begin.line > lines.size() || src.end.line != src.begin.line) return std::nullopt;
    const std::string_view line = lines[src.begin.line - 1];
    const std::size_t b = byte_of_column(line, src.begin.column), e = byte_of_column(line, src.end.column);
    if (e <= b) return std::nullopt;
    return line.substr(b, e - b);
  }
};

// Reads the keys of one table, remembering which were used so that every
// other key is reported as unknown (a typo must never be silently ignored).
class TableReader {
 public:
  TableReader(const toml::table& t, std::string prefix, std::string what, ParseContext& ctx,
              const toml::table* origin = nullptr)
      : t_(t), prefix_(std::move(prefix)), what_(std::move(what)), ctx_(ctx), origin_(origin) {}

  const toml::node* node(const std::string& key) {
    allowed_.insert(key);
    const toml::node* n = t_.get(key);
    if (n) ctx_.where[prefix_ + key] = where(key, *n);
    return n;
  }

  /// Declares the keys this table may hold and reports any other first, so that a
  /// misspelt required key reads "unknown key ... did you mean", not "missing".
  void allow(std::initializer_list<const char*> keys) {
    for (const char* k : keys) allowed_.insert(k);
    reject_unknown();
  }

  std::optional<double> maybe_number(const std::string& key) {
    const toml::node* n = node(key);
    if (!n) return std::nullopt;
    std::optional<double> v;
    if (auto d = n->value_exact<double>()) v = *d;
    else if (auto i = n->value_exact<int64_t>()) v = static_cast<double>(*i);
    else throw InputError(where(key, *n) + prefix_ + key + " = " + render(key, *n) + ": must be a number");
    // The parser reads a value below the smallest double as 0: say so instead of using 0.
    if (*v == 0.0) {
      const std::string text = raw_text(key, *n);
      const std::string mantissa = text.substr(0, text.find_first_of("eE"));
      if (mantissa.find_first_of("123456789") != std::string::npos)
        throw InputError(where(key, *n) + prefix_ + key + " = " + echo(text) +
                         ": too small to represent as a double (it would be read as 0)");
    }
    return v;
  }
  double number(const std::string& key, double fallback) { return maybe_number(key).value_or(fallback); }
  double required_number(const std::string& key) {
    if (auto v = maybe_number(key)) return *v;
    throw InputError(table_where() + prefix_ + key + ": missing (required in " + what_ + ")");
  }
  std::optional<int64_t> maybe_integer(const std::string& key, int64_t lo, int64_t hi) {
    const toml::node* n = node(key);
    if (!n) return std::nullopt;
    auto v = n->value_exact<int64_t>();
    if (!v || *v < lo || *v > hi)
      throw InputError(where(key, *n) + prefix_ + key + " = " + render(key, *n) +
                       ": must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return *v;
  }
  std::string choice(const std::string& key, const std::vector<std::string>& options) {
    const toml::node* n = node(key);
    if (!n) return options.front();
    auto v = n->value_exact<std::string>();
    if (!v || std::find(options.begin(), options.end(), *v) == options.end()) {
      std::string list;
      for (auto& o : options) list += (list.empty() ? "\"" : ", \"") + o + "\"";
      throw InputError(where(key, *n) + prefix_ + key + " = " + render(key, *n) + ": must be one of " + list);
    }
    return *v;
  }
  /// The position of the chosen name in `options` (0 when absent).
  std::size_t choice_index(const std::string& key, const std::vector<std::string>& options) {
    const std::string v = choice(key, options);
    return static_cast<std::size_t>(std::find(options.begin(), options.end(), v) - options.begin());
  }
  /// A string value; absent gives nullopt, any other type an error saying what is expected.
  std::optional<std::string> maybe_string(const std::string& key, const std::string& expected) {
    const toml::node* n = node(key);
    if (!n) return std::nullopt;
    auto v = n->value_exact<std::string>();
    if (!v) throw InputError(where(key, *n) + prefix_ + key + " = " + render(key, *n) + ": must be a string (" + expected + ")");
    return *v;
  }
  std::string where_of(const std::string& key) const {
    const toml::node* n = t_.get(key);
    return n ? where(key, *n) : table_where();
  }
  const toml::table* subtable(const std::string& key) {
    const toml::node* n = node(key);
    if (!n) return nullptr;
    if (!n->is_table())
      throw InputError(location(n->source()) + prefix_ + key + ": must be a table ([" + prefix_ + key + "])");
    return n->as_table();
  }
  void reject_unknown() const {
    for (auto&& [k, v] : t_) {
      const std::string key(k.str());
      if (allowed_.count(key)) continue;
      std::string list, nearest;
      std::size_t best = std::max<std::size_t>(2, key.size() / 3) + 1;
      for (auto& a : allowed_) {
        list += (list.empty() ? "" : ", ") + a;
        if (const std::size_t d = edit_distance(key, a); d < best) best = d, nearest = a;
      }
      throw InputError(where(key, v) + prefix_ + echo(key) + ": unknown key in " + what_ +
                       (nearest.empty() ? "" : " (did you mean \"" + nearest + "\"?)") + " (allowed here: " + list + ")");
    }
  }

 private:
  // A value's location: "--set: " if overridden, else its place in the file
  // (looked up in `origin_` when --set copied the table: copies drop their source).
  std::string where(const std::string& key, const toml::node& n) const {
    if (ctx_.overridden.count(prefix_ + key)) return "--set: ";
    if (n.source().begin.line > 0) return location(n.source());
    if (origin_)
      if (const toml::node* o = origin_->get(key)) return location(o->source());
    return "";
  }
  // The value as typed: the --set text, or its slice of the file.
  std::string raw_text(const std::string& key, const toml::node& n) const {
    if (auto it = ctx_.override_raw.find(prefix_ + key); it != ctx_.override_raw.end()) return it->second;
    if (auto r = ctx_.raw(n.source())) return std::string(*r);
    if (origin_)
      if (const toml::node* o = origin_->get(key))
        if (auto r = ctx_.raw(o->source())) return std::string(*r);
    return {};
  }
  std::string render(const std::string& key, const toml::node& n) const {
    if (std::string text = raw_text(key, n); !text.empty()) return echo(text);
    std::ostringstream os;
    if (auto s = n.as_string()) os << '"' << s->get() << '"';
    else if (n.is_table()) os << "{table}";
    else if (n.is_array()) os << "[array]";
    else n.visit([&](auto&& v) { os << v; });
    return echo(os.str());
  }
  std::string table_where() const {
    if (t_.source().begin.line > 0) return location(t_.source());
    if (origin_) return location(origin_->source());
    return "";
  }

  const toml::table& t_;
  std::string prefix_, what_;
  ParseContext& ctx_;
  const toml::table* origin_;
  std::set<std::string> allowed_;
};

// [[vehicle]] tables with `count = n` stand for n followers; each is read from
// the same table (copied only if --set addresses it), so that a platoon of a
// million followers costs a million small values, not a million tables.
constexpr int64_t kMaxFollowers = 1'000'000;

void expand_counts(toml::table& root, ParseContext& ctx) {
  toml::node* n = root.get("vehicle");
  if (!n) return;
  toml::array* arr = n->as_array();
  if (!arr)
    throw InputError(location(n->source()) + "vehicle: must be an array of tables ([[vehicle]])");
  for (std::size_t j = 0; j < arr->size(); ++j) {
    toml::table* t = (*arr)[j].as_table();
    if (!t)
      throw InputError(location((*arr)[j].source()) + "vehicle." + std::to_string(j + 1) +
                       ": must be a table");
    int64_t count = 1;
    if (const toml::node* c = t->get("count")) {
      auto v = c->value_exact<int64_t>();
      const auto room = kMaxFollowers - static_cast<int64_t>(ctx.vehicle_src.size());
      if (!v || *v < 1 || *v > room)
        throw InputError(location(c->source()) + "vehicle." + std::to_string(j + 1) + ".count = " +
                         echo(std::string(ctx.raw(c->source()).value_or("?"))) +
                         ": must be an integer in [1, " + std::to_string(room) + "] (at most " +
                         std::to_string(kMaxFollowers) + " followers in all)");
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

std::size_t override_index(const std::string& p, std::size_t size, const std::string& key) {
  std::size_t idx = 0;
  auto [ptr, ec] = std::from_chars(p.data(), p.data() + p.size(), idx);
  if (ec != std::errc() || ptr != p.data() + p.size() || idx < 1 || idx > size)
    throw InputError("--set " + key + ": index " + p + " must be in [1, " + std::to_string(size) + "]");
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
      throw InputError("--set " + key + ": '" + p + "' is not a table");
    }
  }
  toml::table* t = cur->as_table();
  if (!t) throw InputError("--set " + key + ": the parent of '" + parts.back() + "' is not a table");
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
  const auto [ptr, ec] = std::from_chars(b, e, x);
  if (ptr != e || ec != std::errc::result_out_of_range) return {};
  const auto exp_at = v.find_first_of("eE");
  const bool tiny = exp_at != std::string::npos && v.find('-', exp_at) != std::string::npos;
  return tiny ? "too small to represent as a double (it would be read as 0)"
              : "out of range: larger than the largest double";
}

void apply_override(toml::table& root, const Override& o, ParseContext& ctx) {
  ctx.overridden.insert(o.key);
  ctx.override_raw[o.key] = o.value;
  const std::string shown = echo(o.key);
  const std::vector<std::string> parts = split_key(o.key);
  if (std::any_of(parts.begin(), parts.end(), [](auto& p) { return p.empty(); }))
    throw InputError("--set " + shown + ": malformed key (use dotted names like vehicle.3.tau)");
  if (parts.back() == "count" && parts[0] == "vehicle")
    throw InputError("--set " + shown + ": count belongs in the scenario file (it expands a [[vehicle]] table into "
                     "several followers before --set applies; address one of them as vehicle.K.KEY)");
  if (o.value.find_first_of("\n\r") != std::string::npos)
    throw InputError("--set " + shown + ": the value holds a line break; give a single value");
  if (const std::string why = unrepresentable_number(o.value); !why.empty())
    throw InputError("--set: " + shown + " = " + echo(o.value) + ": " + why);
  toml::table* t = nullptr;
  if (parts[0] == "vehicle") {
    // vehicle.K.key: the K-th follower (after `count` expansion), in its own copy.
    if (parts.size() < 3)
      throw InputError("--set " + shown + ": address one vehicle's key, like vehicle.3.tau");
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

LeaderProfile read_leader(TableReader& r, const fs::path& base_dir, const ParseContext& ctx) {
  const std::string kind = r.choice("profile", {"constant", "exponential", "step", "dip", "sine", "table"});
  const auto& keys = profile_keys().at(kind);
  for (const char* k : keys) r.node(k);
  r.reject_unknown();
  auto build = [&](LeaderProfile::Kind k) {
    try {
      return LeaderProfile(std::move(k));
    } catch (const ValidationError& e) { ctx.fail(e); }
  };
  if (kind == "table") {
    const std::string expected = "the path of a CSV of time_s,speed_mps";
    const auto file = r.maybe_string("file", expected);
    if (!file) throw InputError(r.where_of("profile") + "leader.file: missing (required for profile \"table\": " + expected + ")");
    if (file->empty()) throw InputError(r.where_of("file") + "leader.file = \"\": must not be empty (" + expected + ")");
    if (holds_defused(*file))
      throw InputError("leader.file: this build's TOML parser (toml++ 3.3) cannot read some non-ASCII characters "
                       "in strings; rename the file or use a path without them");
    fs::path p(*file);
    if (p.is_relative()) p = base_dir / p;
    LeaderProfile profile = build(read_speed_table(p));
    const double last = profile.final_speed();
    if (auto U = r.maybe_number("speed"); U && *U != last)
      ctx.fail(ValidationError("leader.speed", format_number(*U),
                               "must equal the table's last speed " + format_number(last) +
                                   " m/s, or be omitted: a table profile's final speed is its last row (edit the "
                                   "table to change it)"));
    return profile;
  }
  const double U = r.required_number("speed");
  if (kind == "constant") return build(ConstantSpeed{U});
  if (kind == "exponential") return build(ExponentialApproach{U, r.number("rate", 10.0)});
  if (kind == "step") return build(SpeedStep{U, r.required_number("initial_speed"), r.number("time", 0.0)});
  if (kind == "dip")
    return build(SpeedDip{U, r.required_number("depth"), r.number("time", 10.0), r.number("duration", 5.0)});
  return build(SineSpeed{U, r.required_number("amplitude"), r.required_number("period")});
}

SimulationSettings read_simulation(TableReader& r, ParseContext& ctx, std::size_t followers) {
  using namespace ranges;
  SimulationSettings s;
  r.allow({"duration", "step", "method", "tolerance", "sample_every", "epsilon", "window", "start", "perturbation"});
  auto read = [&](const char* key, double& field, double lo, bool lo_open, double hi) {
    field = r.number(key, field);
    try {
      require_range(std::string("simulation.") + key, field, lo, lo_open, hi, false);
    } catch (const ValidationError& e) { ctx.fail(e); }
  };
  s.duration_given = r.node("duration") != nullptr;
  read("duration", s.duration, 0, true, kTimeMax);
  read("step", s.step, 0, true, kTimeMax);
  read("tolerance", s.tolerance, kToleranceMin, false, kToleranceMax);
  // Unless given, the trajectory is sampled every 0.1 s, or every step if steps are longer.
  s.sample_every = std::max(s.sample_every, s.step);
  read("sample_every", s.sample_every, 0, true, kTimeMax);
  read("epsilon", s.epsilon, 0, true, kSpeedMax);
  read("window", s.window, 0, true, kTimeMax);
  s.method = static_cast<Method>(r.choice_index("method", method_names()));
  s.start = static_cast<Start>(r.choice_index("start", start_names()));
  if (const toml::table* pt = r.subtable("perturbation")) {
    TableReader pr(*pt, "simulation.perturbation.", "[simulation.perturbation]", ctx);
    pr.allow({"vehicle", "speed", "headway"});
    Perturbation p;
    p.vehicle = static_cast<std::size_t>(pr.maybe_integer("vehicle", 1, static_cast<int64_t>(followers)).value_or(1));
    p.speed = pr.number("speed", 0.0);
    p.headway = pr.number("headway", 0.0);
    try {
      require_range("simulation.perturbation.speed", p.speed, -kSpeedMax, false, kSpeedMax, false);
      require_range("simulation.perturbation.headway", p.headway, -kHeadwayMax, false, kHeadwayMax, false);
    } catch (const ValidationError& e) { ctx.fail(e); }
    s.perturbation = p;
  }
  return s;
}

// toml++ 3.3.0 (Debian 12) reaches __builtin_unreachable() in
// is_non_ascii_horizontal_whitespace for some code points (U+00A1..U+0499 among
// them) wherever it tests for whitespace, including the look-ahead over a bare
// value: undefined behaviour, found by our fuzzer. The parser treats every other
// non-ASCII character alike, so replacing each such code point by a harmless one
// of the same UTF-8 length (U+0080 or U+E000) leaves the parse, and every error's
// line and column, unchanged; only string values can tell, and we check those.
bool trips_toml_whitespace_bug(char32_t c) {
  if (c < U'\xA0' || c > U'\uFEFF' || c == U'\xA0' || c == U'\u3000' || c == U'\uFEFF') return false;
  const auto child = (static_cast<uint_least64_t>(c) - 0xA0ull) / 0x3FAull;
  if ((1ull << child) & 0x7FFFFFFFFFFFF75Eull) return false;
  return child != 0x05 && child != 0x07;
}

std::string defuse_toml_parser_trap(std::string text) {
  for (std::size_t k = 0; k < text.size();) {
    const auto byte = static_cast<unsigned char>(text[k]);
    const std::size_t len = byte < 0xC0 ? 1 : byte < 0xE0 ? 2 : byte < 0xF0 ? 3 : 4;
    if (len == 2 || len == 3) {
      char32_t cp = byte & (0x7F >> len);
      bool whole = k + len <= text.size();
      for (std::size_t j = 1; j < len && whole; ++j) {
        const auto cont = static_cast<unsigned char>(text[k + j]);
        whole = (cont & 0xC0) == 0x80;
        cp = (cp << 6) | (cont & 0x3F);
      }
      if (whole && trips_toml_whitespace_bug(cp)) text.replace(k, len, len == 2 ? "\xc2\x80" : "\xee\x80\x80");
    }
    k += len;
  }
  return text;
}

// A string value that held a defused character cannot be given back faithfully.
bool holds_defused(const std::string& v) {
  return v.find("\xc2\x80") != std::string::npos || v.find("\xee\x80\x80") != std::string::npos;
}

}  // namespace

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

Scenario parse_scenario(const std::string& text, const std::string& source,
                        const std::vector<Override>& overrides, const fs::path& base_dir) {
  toml::table root;
  try {
    root = toml::parse(defuse_toml_parser_trap(text), source);
  } catch (const toml::parse_error& e) {
    throw InputError(location(e.source()) + "TOML syntax error: " + echo(e.description(), 200));
  }
  ParseContext ctx;
  for (std::size_t from = 0; from <= text.size();) {
    const std::size_t nl = std::min(text.find('\n', from), text.size());
    std::string_view line(text.data() + from, nl - from);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    ctx.lines.push_back(line);
    from = nl + 1;
  }
  expand_counts(root, ctx);
  for (const auto& o : overrides) apply_override(root, o, ctx);
  drop_replaced_profile_keys(root, ctx);

  TableReader top(root, "", "the scenario's top level", ctx);
  top.allow({"m", "l", "kappa", "vehicle", "leader", "simulation"});
  const double m = top.number("m", 2.0), l = top.number("l", 1.0), kappa = top.number("kappa", 1.0);

  std::vector<Vehicle> followers;
  top.node("vehicle");  // read through ctx.vehicle_src
  followers.reserve(ctx.vehicle_src.size());
  const toml::table* last = nullptr;
  for (std::size_t j = 0; j < ctx.vehicle_src.size(); ++j) {
    const toml::table* vt = ctx.vehicle_src[j];
    if (vt == last) {  // a `count` repeat: the same validated vehicle
      followers.push_back(followers.back());
      continue;
    }
    const std::string prefix = "vehicle." + std::to_string(j + 1) + ".";
    TableReader vr(*vt, prefix, "[[vehicle]] " + std::to_string(j + 1), ctx, ctx.vehicle_orig[j]);
    vr.allow({"alpha", "tau", "headway", "count"});
    const double a = vr.required_number("alpha"), t = vr.required_number("tau"), b = vr.required_number("headway");
    try {
      followers.emplace_back(a, t, b);
    } catch (const ValidationError& e) { ctx.fail(e.under(prefix)); }
    last = vt;
  }
  const toml::table* lt = top.subtable("leader");
  if (!lt) throw InputError(echo(source, 200) + ": missing [leader] table (with at least `speed`)");
  TableReader lr(*lt, "leader.", "[leader]", ctx);
  const toml::table* st = top.subtable("simulation");

  std::optional<Platoon> platoon;
  try {
    platoon.emplace(m, l, kappa, std::move(followers));
  } catch (const ValidationError& e) { ctx.fail(e); }
  LeaderProfile leader = read_leader(lr, base_dir, ctx);

  SimulationSettings sim;
  if (st) {
    TableReader sr(*st, "simulation.", "[simulation]", ctx);
    sim = read_simulation(sr, ctx, platoon->size());
  }
  std::vector<std::string> applied;
  for (const auto& o : overrides) applied.push_back(o.key + "=" + o.value);
  return Scenario{{std::move(*platoon), std::move(leader), sim}, source, std::move(applied)};
}

Scenario load_scenario(const fs::path& path, const std::vector<Override>& overrides) {
  // 64 MiB: a million followers fit in a few lines with `count`.
  const std::string text = detail::read_input_file(path, "scenario file", 64ull << 20);
  return parse_scenario(text, path.string(), overrides, path.parent_path().empty() ? "." : path.parent_path());
}

Scenario default_scenario(const std::vector<Override>& overrides) {
  return parse_scenario(default_scenario_toml(), "<default>", overrides);
}

}  // namespace ccfm
