#include "ccfm/core/error.hpp"
#include "core/charconv.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

namespace ccfm {

ValidationError::ValidationError(std::string field, std::string value, std::string allowed, const std::string& where)
    : InputError(where + field + " = " + value + ": " + allowed),
      field_(std::move(field)),
      value_(std::move(value)),
      allowed_(std::move(allowed)) {}

ValidationError ValidationError::under(const std::string& prefix) const {
  return ValidationError(prefix + field_, value_, allowed_);
}

namespace {
// The length of the whole, shortest-form UTF-8 sequence (not a surrogate, at
// most U+10FFFF) starting at text[k] (a byte >= 0x80), or 0 if there is none.
std::size_t utf8_sequence_length(std::string_view text, std::size_t k) {
  const auto c = static_cast<unsigned char>(text[k]);
  const std::size_t len = c >= 0xC2 && c < 0xE0 ? 2 : c >= 0xE0 && c < 0xF0 ? 3 : c >= 0xF0 && c < 0xF5 ? 4 : 0;
  bool whole = len > 0 && k + len <= text.size();
  for (std::size_t j = 1; whole && j < len; ++j) whole = (static_cast<unsigned char>(text[k + j]) & 0xC0) == 0x80;
  if (whole && len == 3) {
    const auto c1 = static_cast<unsigned char>(text[k + 1]);
    whole = !(c == 0xE0 && c1 < 0xA0) && !(c == 0xED && c1 >= 0xA0);  // overlong, surrogate
  }
  if (whole && len == 4) {
    const auto c1 = static_cast<unsigned char>(text[k + 1]);
    whole = !(c == 0xF0 && c1 < 0x90) && !(c == 0xF4 && c1 >= 0x90);
  }
  return whole ? len : 0;
}
}  // namespace

bool valid_utf8(std::string_view text) {
  for (std::size_t k = 0; k < text.size();) {
    if (static_cast<unsigned char>(text[k]) < 0x80) {
      ++k;
      continue;
    }
    const std::size_t len = utf8_sequence_length(text, k);
    if (len == 0) return false;
    k += len;
  }
  return true;
}

std::string echo(std::string_view text, std::size_t max_bytes) {
  std::string out;
  const std::size_t n = std::min(text.size(), max_bytes);
  auto hex = [&out](unsigned char c) {
    static const char* digits = "0123456789ABCDEF";
    out += "\\x";
    out += digits[c >> 4];
    out += digits[c & 15];
  };
  for (std::size_t k = 0; k < n;) {
    const auto c = static_cast<unsigned char>(text[k]);
    if (c == '\n') {
      out += "\\n";
      ++k;
      continue;
    }
    if (c == '\t') {
      out += "\\t";
      ++k;
      continue;
    }
    if (c < 0x20 || c == 0x7F) {
      hex(c);
      ++k;
      continue;
    }
    if (c < 0x80) {
      out += static_cast<char>(c);
      ++k;
      continue;
    }
    // A whole, shortest-form UTF-8 sequence is kept; anything else is shown byte by byte.
    const std::size_t len = utf8_sequence_length(text.substr(0, n), k);
    const bool whole = len > 0;
    if (!whole) {
      hex(c);
      ++k;
      continue;
    }
    out.append(text.substr(k, len));
    k += len;
  }
  if (text.size() > n) out += "... (" + std::to_string(text.size()) + " bytes in all)";
  return out;
}

std::string format_brief(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", x);
  return buf;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string format_number(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  char buf[64];
  return std::string(buf, detail::shortest_chars(buf, buf + sizeof buf, x));
}

void require_range(const std::string& field, double x, double lo, bool lo_open, double hi, bool hi_open) {
  const bool ok = std::isfinite(x) && (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi);
  if (ok) return;
  std::string allowed;
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && has_hi) {
    allowed = std::string("must be in ") + (lo_open ? "(" : "[") + format_number(lo) + ", " + format_number(hi) +
              (hi_open ? ")" : "]");
  } else if (has_lo) {
    allowed = std::string("must be ") + (lo_open ? "> " : ">= ") + format_number(lo);
  } else if (has_hi) {
    allowed = std::string("must be ") + (hi_open ? "< " : "<= ") + format_number(hi);
  } else {
    allowed = "must be finite";
  }
  if (!std::isfinite(x) && (has_lo || has_hi)) allowed = "must be finite and " + allowed.substr(8);
  throw ValidationError(field, format_number(x), allowed);
}

}  // namespace ccfm
