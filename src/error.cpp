#include "ccfm/error.hpp"

#include <charconv>
#include <cmath>
#include <limits>

namespace ccfm {

ValidationError::ValidationError(std::string field, std::string value, std::string allowed)
    : InputError(field + " = " + value + ": " + allowed),
      field_(std::move(field)),
      value_(std::move(value)),
      allowed_(std::move(allowed)) {}

ValidationError ValidationError::under(const std::string& prefix) const {
  return ValidationError(prefix + field_, value_, allowed_);
}

std::string format_number(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, res.ptr);
}

void require_range(const std::string& field, double x, double lo, bool lo_open, double hi,
                   bool hi_open) {
  const bool ok = std::isfinite(x) && (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi);
  if (ok) return;
  std::string allowed;
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && has_hi) {
    allowed = std::string("must be in ") + (lo_open ? "(" : "[") + format_number(lo) + ", " +
              format_number(hi) + (hi_open ? ")" : "]");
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
