#pragma once
// toml++, header-only: the same parser code in every build, sanitised and
// fuzzed with ours. Every use of it includes this header.
#define TOML_HEADER_ONLY 1
// Floats through std::from_chars (correctly rounded, as the stream it uses
// otherwise, and several times faster: a platoon of 10^4 [[vehicle]] tables
// spent most of its parse there). toml++ assumes GCC lacks it; libstdc++ has it
// since GCC 11. Emscripten's libc++ does not.
#if !defined(__EMSCRIPTEN__) && !defined(TOML_FLOAT_CHARCONV)
#define TOML_FLOAT_CHARCONV 1
#endif
#include <toml++/toml.h>

#include <string>

namespace ccfm::detail {

/// The text with every code point that trips toml++ 3.3.0's whitespace check
/// (undefined behaviour) replaced by a harmless one of the same UTF-8 length.
std::string defuse_toml_parser_trap(std::string text);
/// A string value that held such a code point (it cannot be given back faithfully).
bool holds_defused(const std::string& v);

}  // namespace ccfm::detail
