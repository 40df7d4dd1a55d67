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

namespace ccfm {

namespace fs = std::filesystem;

std::string to_string(Method m) {
  switch (m) {
    case Method::Rk4: return "rk4";
    case Method::Adaptive: return "adaptive";
    case Method::Euler: return "euler";
  }
  return "?";
}

std::string to_string(Start s) {
  switch (s) {
    case Start::Equilibrium: return "equilibrium";
    case Start::Cruise: return "cruise";
    case Start::Rest: return "rest";
  }
  return "?";
}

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
  return file + ":" + std::to_string(src.begin.line) + ":" + std::to_string(src.begin.column) + ": ";
}

std::string render(const toml::node& n) {
  std::ostringstream os;
  if (auto s = n.as_string()) os << '"' << s->get() << '"';
  else if (n.is_table()) os << "{table}";
  else if (n.is_array()) os << "[array]";
  else n.visit([&](auto&& v) { os << v; });
  return os.str();
}

// Where each field was read, so that a validation error can point at its line.
std::string defuse_toml_parser_trap(std::string text);
bool holds_defused(const std::string& v);


struct ParseContext {
  std::map<std::string, std::string> where;
  std::set<std::string> overridden;          // full keys set by --set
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

  std::optional<double> maybe_number(const std::string& key) {
    const toml::node* n = node(key);
    if (!n) return std::nullopt;
    if (auto v = n->value_exact<double>()) return *v;
    if (auto v = n->value_exact<int64_t>()) return static_cast<double>(*v);
    throw InputError(where(key, *n) + prefix_ + key + " = " + render(*n) + ": must be a number");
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
      throw InputError(where(key, *n) + prefix_ + key + " = " + render(*n) +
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
      throw InputError(where(key, *n) + prefix_ + key + " = " + render(*n) + ": must be one of " + list);
    }
    return *v;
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
      std::string list;
      for (auto& a : allowed_) list += (list.empty() ? "" : ", ") + a;
      throw InputError(where(key, v) + prefix_ + key + ": unknown key in " + what_ +
                       " (allowed here: " + list + ")");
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
        throw InputError(location(c->source()) + "vehicle." + std::to_string(j + 1) + ".count = " + render(*c) +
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

void apply_override(toml::table& root, const Override& o, ParseContext& ctx) {
  ctx.overridden.insert(o.key);
  std::vector<std::string> parts;
  std::stringstream ss(o.key);
  for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
  if (parts.empty() || std::any_of(parts.begin(), parts.end(), [](auto& p) { return p.empty(); }))
    throw InputError("--set " + o.key + ": malformed key (use dotted names like vehicle.3.tau)");
  toml::table* t = nullptr;
  if (parts[0] == "vehicle") {
    // vehicle.K.key: the K-th follower (after `count` expansion), in its own copy.
    if (parts.size() < 3)
      throw InputError("--set " + o.key + ": address one vehicle's key, like vehicle.3.tau");
    const std::size_t k = override_index(parts[1], ctx.vehicle_src.size(), o.key) - 1;
    auto [it, fresh] = ctx.vehicle_copies.try_emplace(k);
    if (fresh) it->second = *ctx.vehicle_src[k];
    ctx.vehicle_src[k] = &it->second;
    t = &override_parent(it->second, parts, 2, o.key);
  } else {
    t = &override_parent(root, parts, 0, o.key);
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

LeaderProfile read_leader(TableReader& r, const fs::path& base_dir) {
  const std::string kind = r.choice("profile", {"constant", "exponential", "step", "dip", "sine", "table"});
  if (kind == "table") {
    const toml::node* f = r.node("file");
    auto file = f ? f->value_exact<std::string>() : std::nullopt;
    if (!file) throw InputError("leader.file: required (a CSV of time_s,speed_mps) for profile \"table\"");
    if (holds_defused(*file))
      throw InputError("leader.file: this build's TOML parser (toml++ 3.3) cannot read some non-ASCII characters "
                       "in strings; rename the file or use a path without them");
    fs::path p(*file);
    if (p.is_relative()) p = base_dir / p;
    SpeedTable tab = read_speed_table(p);
    if (auto U = r.maybe_number("speed"); U && *U != tab.speed.back())
      throw ValidationError("leader.speed", format_number(*U),
                            "must equal the table's last speed " + format_number(tab.speed.back()) + " (or be omitted)");
    return LeaderProfile(std::move(tab));
  }
  const double U = r.required_number("speed");
  if (kind == "constant") return LeaderProfile(ConstantSpeed{U});
  if (kind == "exponential") return LeaderProfile(ExponentialApproach{U, r.number("rate", 10.0)});
  if (kind == "step") return LeaderProfile(SpeedStep{U, r.required_number("initial_speed"), r.number("time", 0.0)});
  if (kind == "dip")
    return LeaderProfile(SpeedDip{U, r.required_number("depth"), r.number("time", 10.0), r.number("duration", 5.0)});
  return LeaderProfile(SineSpeed{U, r.required_number("amplitude"), r.required_number("period")});
}

SimulationSettings read_simulation(TableReader& r, ParseContext& ctx, std::size_t followers) {
  SimulationSettings s;
  constexpr double inf = std::numeric_limits<double>::infinity();
  auto positive = [&](const char* key, double& field) {
    field = r.number(key, field);
    try {
      require_range(std::string("simulation.") + key, field, 0, true, inf, false);
    } catch (const ValidationError& e) { ctx.fail(e); }
  };
  positive("duration", s.duration);
  positive("step", s.step);
  positive("tolerance", s.tolerance);
  positive("sample_every", s.sample_every);
  positive("epsilon", s.epsilon);
  positive("window", s.window);
  const std::string m = r.choice("method", {"rk4", "adaptive", "euler"});
  s.method = m == "rk4" ? Method::Rk4 : m == "adaptive" ? Method::Adaptive : Method::Euler;
  const std::string st = r.choice("start", {"equilibrium", "cruise", "rest"});
  s.start = st == "equilibrium" ? Start::Equilibrium : st == "cruise" ? Start::Cruise : Start::Rest;
  if (const toml::table* pt = r.subtable("perturbation")) {
    TableReader pr(*pt, "simulation.perturbation.", "[simulation.perturbation]", ctx);
    Perturbation p;
    p.vehicle = static_cast<std::size_t>(pr.maybe_integer("vehicle", 1, static_cast<int64_t>(followers)).value_or(1));
    p.speed = pr.number("speed", 0.0);
    p.headway = pr.number("headway", 0.0);
    try {
      require_range("simulation.perturbation.speed", p.speed, -inf, false, inf, false);
      require_range("simulation.perturbation.headway", p.headway, -inf, false, inf, false);
    } catch (const ValidationError& e) { ctx.fail(e); }
    pr.reject_unknown();
    s.perturbation = p;
  }
  r.reject_unknown();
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
  if (eq == std::string::npos || eq == 0)
    throw InputError("--set " + text + ": expected KEY=VALUE (for example vehicle.3.tau=0.5)");
  return {text.substr(0, eq), text.substr(eq + 1)};
}

Scenario parse_scenario(const std::string& text, const std::string& source,
                        const std::vector<Override>& overrides, const fs::path& base_dir) {
  toml::table root;
  try {
    root = toml::parse(defuse_toml_parser_trap(text), source);
  } catch (const toml::parse_error& e) {
    throw InputError(location(e.source()) + "TOML syntax error: " + std::string(e.description()));
  }
  ParseContext ctx;
  expand_counts(root, ctx);
  for (const auto& o : overrides) apply_override(root, o, ctx);

  TableReader top(root, "", "the scenario's top level", ctx);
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
    const double a = vr.required_number("alpha"), t = vr.required_number("tau"), b = vr.required_number("headway");
    vr.reject_unknown();
    try {
      followers.emplace_back(a, t, b);
    } catch (const ValidationError& e) { ctx.fail(e.under(prefix)); }
    last = vt;
  }
  const toml::table* lt = top.subtable("leader");
  if (!lt) throw InputError(source + ": missing [leader] table (with at least `speed`)");
  TableReader lr(*lt, "leader.", "[leader]", ctx);
  const toml::table* st = top.subtable("simulation");
  top.reject_unknown();

  std::optional<Platoon> platoon;
  std::optional<LeaderProfile> leader;
  try {
    platoon.emplace(m, l, kappa, std::move(followers));
    leader.emplace(read_leader(lr, base_dir));
  } catch (const ValidationError& e) { ctx.fail(e); }
  lr.reject_unknown();

  SimulationSettings sim;
  if (st) {
    TableReader sr(*st, "simulation.", "[simulation]", ctx);
    sim = read_simulation(sr, ctx, platoon->size());
  }
  return Scenario{std::move(*platoon), std::move(*leader), sim, source};
}

Scenario load_scenario(const fs::path& path, const std::vector<Override>& overrides) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw InputError(path.string() + ": no such scenario file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot be read");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_scenario(ss.str(), path.string(), overrides, path.parent_path().empty() ? "." : path.parent_path());
}

Scenario default_scenario(const std::vector<Override>& overrides) {
  return parse_scenario(default_scenario_toml(), "<default>", overrides);
}

SpeedTable read_speed_table(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string() + ": leader speed table not found");
  SpeedTable tab;
  std::string line;
  for (int lineno = 1; std::getline(in, line); ++lineno) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos || line[line.find_first_not_of(" \t")] == '#') continue;
    const auto comma = line.find(',');
    auto parse = [&](const std::string& cell, double& out) {
      std::istringstream cs(cell);
      cs >> out;
      return !cs.fail() && (cs >> std::ws).eof();
    };
    double t = 0, u = 0;
    const bool ok = comma != std::string::npos && parse(line.substr(0, comma), t) && parse(line.substr(comma + 1), u);
    if (!ok) {
      if (tab.time.empty() && lineno == 1) continue;  // a header line
      throw InputError(path.string() + ":" + std::to_string(lineno) +
                       ": expected two numbers 'time_s,speed_mps', got '" + line + "'");
    }
    if (!std::isfinite(t) || !std::isfinite(u))
      throw InputError(path.string() + ":" + std::to_string(lineno) + ": non-finite value in '" + line + "'");
    tab.time.push_back(t);
    tab.speed.push_back(u);
  }
  return tab;
}

}  // namespace ccfm
