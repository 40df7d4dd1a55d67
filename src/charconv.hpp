#pragma once
// Private to the library: floating-point std::to_chars / std::from_chars, or,
// where the standard library lacks them (emscripten 3.1.6's libc++, for the
// explorer's WebAssembly build), the same results through printf and strtod:
// the shortest round-trip text, printf's %.<p>g, and a whole-text parse that
// reports out-of-range values as from_chars does.
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <system_error>

namespace ccfm::detail {

#if defined(__EMSCRIPTEN__)
inline char* shortest_chars(char* first, char* last, double x) {
  char buf[40];
  int n = 0;
  for (int p = 1; p <= 17; ++p) {
    n = std::snprintf(buf, sizeof buf, "%.*g", p, x);
    if (std::strtod(buf, nullptr) == x) break;
  }
  const std::size_t len = std::min<std::size_t>(static_cast<std::size_t>(n), static_cast<std::size_t>(last - first));
  std::memcpy(first, buf, len);
  return first + len;
}
inline char* general_chars(char* first, char* last, double x, int precision) {
  char buf[40];
  const int n = std::snprintf(buf, sizeof buf, "%.*g", precision, x);
  const std::size_t len = std::min<std::size_t>(static_cast<std::size_t>(n), static_cast<std::size_t>(last - first));
  std::memcpy(first, buf, len);
  return first + len;
}
inline std::from_chars_result parse_double(const char* b, const char* e, double& out) {
  const std::string text(b, e);
  if (text.empty() || text[0] == ' ' || text[0] == '+' || text[0] == '\t') return {b, std::errc::invalid_argument};
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  const auto used = static_cast<std::ptrdiff_t>(end - text.c_str());
  if (used == 0) return {b, std::errc::invalid_argument};
  if (errno == ERANGE) return {b + used, std::errc::result_out_of_range};
  out = v;
  return {b + used, std::errc()};
}
#else
inline char* shortest_chars(char* first, char* last, double x) { return std::to_chars(first, last, x).ptr; }
inline char* general_chars(char* first, char* last, double x, int precision) {
  return std::to_chars(first, last, x, std::chars_format::general, precision).ptr;
}
inline std::from_chars_result parse_double(const char* b, const char* e, double& out) {
  return std::from_chars(b, e, out);
}
#endif

}  // namespace ccfm::detail
