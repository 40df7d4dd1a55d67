#include "io/toml.hpp"

namespace ccfm::detail {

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

}  // namespace ccfm::detail
