// The parse of a long scenario in two halves (src/io/toml_halves.cpp) against
// toml++'s parse of the whole document: the same tree, value for value and
// source position for source position (the positions are what error messages
// name), or no result where the halves cannot be sure of that, in which case
// the caller's whole parse gives the usual error or tree.
#include <gtest/gtest.h>

#include <random>
#include <string>

#include "io/scenario_internal.hpp"

namespace {

using ccfm::detail::parse_toml_halves;

// Values and sources of every node, recursively; a message naming the first
// difference, or empty. The sources the parser uses: where each node begins
// (messages name it) and where a value ends (they quote its text). A table's
// or an array's end is where the half it was last added to ends.
std::string difference(const toml::node& a, const toml::node& b, const std::string& path) {
  if (a.type() != b.type()) return path + ": types differ";
  const bool same_path = a.source().path == b.source().path ||
                         (a.source().path && b.source().path && *a.source().path == *b.source().path);
  if (a.source().begin != b.source().begin || !same_path) return path + ": sources differ";
  if (a.is_value() && a.source().end != b.source().end) return path + ": the value's ends differ";
  if (const toml::table* ta = a.as_table()) {
    const toml::table& tb = *b.as_table();
    if (ta->size() != tb.size()) return path + ": sizes differ";
    for (const auto& [k, v] : *ta) {
      const toml::node* w = tb.get(k.str());
      if (!w) return path + "." + std::string(k.str()) + ": missing";
      if (k.source().begin != tb.find(k.str())->first.source().begin)
        return path + "." + std::string(k.str()) + ": key sources differ";
      if (auto d = difference(v, *w, path + "." + std::string(k.str())); !d.empty()) return d;
    }
    return "";
  }
  if (const toml::array* aa = a.as_array()) {
    const toml::array& ab = *b.as_array();
    if (aa->size() != ab.size()) return path + ": lengths differ";
    for (std::size_t j = 0; j < aa->size(); ++j)
      if (auto d = difference((*aa)[j], ab[j], path + "[" + std::to_string(j) + "]"); !d.empty()) return d;
    return "";
  }
  bool same = false;
  switch (a.type()) {
    case toml::node_type::string: same = a.value<std::string>() == b.value<std::string>(); break;
    case toml::node_type::integer: same = a.value<std::int64_t>() == b.value<std::int64_t>(); break;
    case toml::node_type::floating_point: same = a.value<double>() == b.value<double>(); break;
    case toml::node_type::boolean: same = a.value<bool>() == b.value<bool>(); break;
    default: return path + ": a type these documents do not have";
  }
  return same ? "" : path + ": values differ";
}

// A platoon of n followers as the CLI's users write it, with optional pieces around and inside it.
struct Doc {
  std::size_t n = 4000;
  bool crlf = false, table_after = false, comments = false, leader_after = false;
  std::string text() const {
    std::mt19937_64 rng(n);
    std::uniform_real_distribution<double> a(0.1, 0.3), t(0.2, 0.6);
    const std::string nl = crlf ? "\r\n" : "\n";
    std::string s = "m = 2.0" + nl + "l = 1.0" + nl;
    if (!leader_after) s += "[leader]" + nl + "speed = 10.0" + nl + "profile = \"sine\"" + nl;
    for (std::size_t k = 0; k < n; ++k) {
      s += (comments && k % 7 == 0 ? "[[vehicle]] # car " + std::to_string(k) : std::string("[[vehicle]]")) + nl;
      s += "alpha = " + std::to_string(a(rng)) + nl + "tau = " + std::to_string(t(rng)) + nl;
      s += "headway = 20.0" + std::string(comments && k % 5 == 0 ? "  # m" : "") + nl;
      if (comments && k % 11 == 0) s += nl + "# a comment line" + nl + nl;
    }
    if (table_after) s += "[simulation]" + nl + "duration = 5.0" + nl + "step = 0.01" + nl;
    if (leader_after) s += "[leader]" + nl + "speed = 10.0" + nl + "profile = \"sine\"" + nl;
    return s;
  }
};

toml::table whole(const std::string& text) { return toml::parse(text, std::string("doc.toml")); }

TEST(TomlHalves, LongPlatoonsGiveTheWholeDocumentsTree) {
  for (const bool crlf : {false, true})
    for (const bool after : {false, true})
      for (const bool comments : {false, true})
        for (const std::size_t n : {std::size_t{3000}, std::size_t{4001}, std::size_t{9000}}) {
          const Doc d{n, crlf, after, comments, after && comments};
          const std::string text = d.text();
          SCOPED_TRACE(std::to_string(n) + " followers, crlf " + std::to_string(crlf) + ", tables after " +
                       std::to_string(after) + ", comments " + std::to_string(comments));
          const auto halves = parse_toml_halves(text, "doc.toml");
          ASSERT_TRUE(halves.has_value());  // these are the documents it is for: a test that it was used
          EXPECT_EQ(difference(*halves, whole(text), "root"), "");
          EXPECT_EQ(halves->at_path("vehicle").as_array()->size(), n);
        }
}

// Where the halves are not the whole, nothing: the caller's whole parse decides.
TEST(TomlHalves, WhatTheHalvesCannotBeSureOfIsLeftToTheWholeParse) {
  const std::string base = Doc{}.text();
  const std::size_t mid = base.find("\n[[vehicle]]", base.size() / 2) + 1;
  auto with = [&](std::size_t at, const std::string& piece) { return base.substr(0, at) + piece + base.substr(at); };
  const std::size_t late = base.find("\n[[vehicle]]", mid + 1) + 1;           // a header in the rear half
  const std::size_t early = base.find("\n[[vehicle]]", base.size() / 4) + 1;  // one in the front half
  // The front half parses alone (an array of inline tables); the rear's headers cannot append to it.
  std::string static_then_headers = "vehicle = [\n";
  for (int k = 0; k < 3000; ++k) static_then_headers += "  {alpha = 0.2, tau = 0.4, headway = 20.0},\n";
  const std::size_t first = base.find("[[vehicle]]");
  static_then_headers += "]\n" + base.substr(first, base.find("\n[[vehicle]]", first + base.size() / 4) + 1 - first);
  struct Case {
    std::string what, text;
    bool valid;  // whether the whole document is TOML at all
  };
  const std::vector<Case> cases = {
      {"short", Doc{500}.text(), true},
      {"a multi-line string", with(early, "[notes]\ntext = \"\"\"\n[[vehicle]]\n\"\"\"\n"), true},
      {"a literal multi-line string", with(early, "[notes]\ntext = '''\nx\n'''\n"), true},
      {"a table in both halves", with(late, "[leader.extra]\nx = 1\n"), true},
      {"a table redefined across the split", with(late, "[leader]\nspeed = 3.0\n"), false},
      {"a static array, then headers", static_then_headers, false},
      {"an array open across the split", with(mid, "[x]\nv = [\n1,\n"), false},
      {"a syntax error in the rear half", with(late, "[[vehicle]]\nalpha = = 1\n"), false},
      {"a syntax error in the front half", with(early, "[[vehicle]]\nalpha = 0.2x\n"), false},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    bool whole_ok = true;
    try {
      whole(c.text);
    } catch (const toml::parse_error&) {
      whole_ok = false;
    }
    EXPECT_EQ(whole_ok, c.valid);  // the case is what it says
    EXPECT_FALSE(parse_toml_halves(c.text, "doc.toml").has_value());
  }
  // A table that only the rear half has is the whole's, moved over.
  const std::string after = Doc{4000, false, true}.text();
  const auto h = parse_toml_halves(after, "doc.toml");
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(difference(*h, whole(after), "root"), "");
}

}  // namespace
