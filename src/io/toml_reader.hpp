#pragma once
// Reading TOML tables with located errors: every value's file:line:column, the
// value echoed as written, unknown keys reported first with the nearest
// allowed one. Private to the scenario parser (scenario*.cpp).
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "ccfm/core/error.hpp"
#include "io/toml.hpp"

namespace ccfm::detail {

inline std::string location(const toml::source_region& src) {
  if (src.begin.line == 0) return "";
  std::string file = src.path ? *src.path : std::string("<input>");
  return echo(file, 200) + ":" + std::to_string(src.begin.line) + ":" + std::to_string(src.begin.column) + ": ";
}

// Byte offset of 1-based code-point column `col` in a line (toml++ counts code points).
inline std::size_t byte_of_column(std::string_view line, std::size_t col) {
  std::size_t k = 0;
  for (std::size_t c = 1; c < col && k < line.size(); ++c) {
    ++k;
    while (k < line.size() && (static_cast<unsigned char>(line[k]) & 0xC0) == 0x80) ++k;
  }
  return k;
}

// Byte offset in `text` of a toml++ position (1-based line, code-point column); npos past its last line.
inline std::size_t byte_of_position(std::string_view text, const toml::source_position& p) {
  std::size_t from = 0;
  for (std::size_t line = 1; line < p.line; ++line) {
    from = text.find('\n', from);
    if (from == std::string_view::npos) return from;
    ++from;
  }
  const std::string_view rest = text.substr(from);
  return from + byte_of_column(rest.substr(0, rest.find('\n')), p.column);
}

// What the reading of one scenario text knows: where each field was read (so that
// a validation error can point at its line), the --set keys and the text itself.
struct ParseContext {
  // Where a field was read: "--set", or its region in the text.
  struct Where {
    bool set = false;
    toml::source_region region;
  };
  // The tables read, under their prefixes ("vehicle.3."): a field's place is
  // looked up only when an error names it (10^4 vehicles' keys are not kept).
  struct Read {
    std::string prefix;
    const toml::table* table;
    const toml::table* origin;  // where a --set copy came from (copies drop their source)
  };
  std::vector<Read> reads;
  std::string source;                               // the file's name, "<default>", ...
  std::set<std::string> overridden;                 // full keys set by --set
  std::map<std::string, std::string> override_raw;  // full key -> the value as typed
  std::vector<std::string_view> lines;              // the text as written, for echoing values
  // Follower j is read from vehicle_src[j]: its [[vehicle]] table as written
  // (vehicle_orig[j], shared by the `count` repeats) or a copy made by --set vehicle.K....
  std::vector<const toml::table*> vehicle_src, vehicle_orig;
  std::map<std::size_t, toml::table> vehicle_copies;
  Where source_of(const std::string& prefix, const std::string& key, const toml::node& n,
                  const toml::table* origin) const {
    if (!overridden.empty() && overridden.count(prefix + key)) return {true, {}};
    if (n.source().begin.line > 0) return {false, n.source()};
    if (origin)
      if (const toml::node* o = origin->get(key)) return {false, o->source()};
    return {};
  }
  // "file:line:column: " (or "--set: ") of a full key, from the table read under
  // its longest prefix; "" if none holds it.
  std::string where_of(const std::string& field) const {
    const Read* best = nullptr;
    for (const Read& r : reads)
      if (field.compare(0, r.prefix.size(), r.prefix) == 0 && (!best || r.prefix.size() > best->prefix.size()))
        best = &r;
    if (!best) return "";
    const std::string key = field.substr(best->prefix.size());
    const toml::node* n = best->table->get(key);
    if (!n) return "";
    const Where w = source_of(best->prefix, key, *n, best->origin);
    return w.set ? "--set: " : location(w.region);
  }
  // A field's error at its place, or (a key the text does not hold, such as a
  // missing [[vehicle]]) at least under the source's name.
  [[noreturn]] void fail(const ValidationError& e) const {
    const std::string w = where_of(e.field());
    throw InputError((w.empty() && !source.empty() ? echo(source, 200) + ": " : w) + e.what());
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
      : t_(t), prefix_(std::move(prefix)), what_(std::move(what)), ctx_(ctx), origin_(origin) {
    allowed_.reserve(8);  // one allocation, not four, a table: 10^5 [[vehicle]] tables read 18% faster
    ctx_.reads.push_back({prefix_, &t_, origin_});
  }

  const toml::node* node(const std::string& key) {
    note_allowed(key);
    return t_.get(key);
  }

  /// Declares the keys this table may hold and reports any other first, so that a
  /// misspelt required key reads "unknown key ... did you mean", not "missing".
  void allow(std::initializer_list<const char*> keys) {
    for (const char* k : keys) note_allowed(k);
    reject_unknown();
  }

  std::optional<double> maybe_number(const std::string& key) {
    const toml::node* n = node(key);
    if (!n) return std::nullopt;
    std::optional<double> v;
    if (auto d = n->value_exact<double>())
      v = *d;
    else if (auto i = n->value_exact<int64_t>())
      v = static_cast<double>(*i);
    else
      throw InputError(where(key, *n) + prefix_ + key + " = " + render(key, *n) + ": must be a number");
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
      throw InputError(where(key, *n) + prefix_ + key + " = " + render(key, *n) + ": must be an integer in [" +
                       std::to_string(lo) + ", " + std::to_string(hi) + "]");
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
    if (!v)
      throw InputError(where(key, *n) + prefix_ + key + " = " + render(key, *n) + ": must be a string (" + expected +
                       ")");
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
      if (std::find(allowed_.begin(), allowed_.end(), k.str()) != allowed_.end()) continue;
      const std::string key(k.str());
      std::vector<std::string> sorted = allowed_;
      std::sort(sorted.begin(), sorted.end());
      std::string list, nearest;
      std::size_t best = std::max<std::size_t>(2, key.size() / 3) + 1;
      for (auto& a : sorted) {
        list += (list.empty() ? "" : ", ") + a;
        if (const std::size_t d = edit_distance(key, a); d < best) best = d, nearest = a;
      }
      throw KeyError(where(key, v) + prefix_ + echo(key) + ": unknown key in " + what_ +
                     (nearest.empty() ? "" : " (did you mean \"" + nearest + "\"?)") + " (allowed here: " + list + ")");
    }
  }

 private:
  // A value's location: "--set: " if overridden, else its place in the file
  // (looked up in `origin_` when --set copied the table: copies drop their source).
  std::string where(const std::string& key, const toml::node& n) const {
    const ParseContext::Where w = ctx_.source_of(prefix_, key, n, origin_);
    return w.set ? "--set: " : location(w.region);
  }
  // A handful of keys per table: a vector is cheaper than a set (10^4 tables).
  void note_allowed(std::string_view key) {
    if (std::find(allowed_.begin(), allowed_.end(), key) == allowed_.end()) allowed_.emplace_back(key);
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
    if (auto s = n.as_string())
      os << '"' << s->get() << '"';
    else if (n.is_table())
      os << "{table}";
    else if (n.is_array())
      os << "[array]";
    else
      n.visit([&](auto&& v) { os << v; });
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
  std::vector<std::string> allowed_;
};

}  // namespace ccfm::detail
