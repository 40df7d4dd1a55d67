#pragma once
// Private to the library: the cell rules every CSV input shares (a speed table,
// an observed trajectory): a cell is one number, surrounding blanks ignored,
// and a number that is not finite says so instead of reading as text.
#include <charconv>
#include <cmath>
#include <string>
#include <string_view>
#include <system_error>

#include "core/charconv.hpp"

namespace ccfm::detail {

inline std::string trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t");
  return std::string(s.substr(b, e - b + 1));
}

enum class Cell { Ok, NotNumber, NotFinite };

/// The whole cell must be one number; "nan", "inf" and overflowing values are
/// numbers that are not finite.
inline Cell parse_cell(std::string_view cell, double& out) {
  if (cell.empty()) return Cell::NotNumber;
  const char* b = cell.data();
  const char* e = b + cell.size();
  if (*b == '+') ++b;
  const auto [ptr, ec] = parse_double(b, e, out);
  if (ptr != e) return Cell::NotNumber;
  if (ec == std::errc::result_out_of_range) return Cell::NotFinite;  // 1e999, or 1e-400 read as 0
  if (ec != std::errc()) return Cell::NotNumber;
  return std::isfinite(out) ? Cell::Ok : Cell::NotFinite;
}

}  // namespace ccfm::detail
