// The leader's (time, speed) table from a CSV file. Reads only what a table
// can be (a regular file of bounded size), and names what is wrong with one
// that is not a table: not a regular file, empty, no data rows, a bad cell.
#include <sstream>

#include "ccfm/core/error.hpp"
#include "ccfm/io/speed_table.hpp"
#include "io/csv_cells.hpp"
#include "io/input_file.hpp"

namespace ccfm {

namespace fs = std::filesystem;
using detail::Cell;
using detail::parse_cell;
using detail::trim;

namespace {
constexpr std::uintmax_t kMaxTableBytes = 64ull << 20;  // 64 MiB: millions of rows
}  // namespace

SpeedTable read_speed_table(const fs::path& path) {
  const std::string name = echo(path.string(), 200);
  const std::string text = detail::read_input_file(path, "leader speed table", kMaxTableBytes);
  if (text.empty()) throw InputError(name + ": leader speed table is empty (expected rows 'time_s,speed_mps')");
  std::istringstream in(text);
  std::error_code ec;
  SpeedTable tab;
  tab.file = fs::absolute(path, ec).string();  // absolute: provenance must not depend on the working directory
  std::string line;
  bool header_seen = false;
  for (int lineno = 1; std::getline(in, line); ++lineno) {
    if (lineno == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);  // a UTF-8 byte-order mark
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::string where = name + ":" + std::to_string(lineno) + ": ";
    const auto comma = t.find(',');
    double time = 0, speed = 0;
    const Cell ct = comma == std::string::npos ? Cell::NotNumber : parse_cell(trim(t.substr(0, comma)), time);
    const Cell cs = comma == std::string::npos ? Cell::NotNumber : parse_cell(trim(t.substr(comma + 1)), speed);
    if (ct == Cell::NotFinite || cs == Cell::NotFinite)
      throw InputError(where + "a value is not a finite number (or is too large or too small to represent) in '" +
                       echo(line) + "'");
    if (ct != Cell::Ok || cs != Cell::Ok) {
      // The first non-blank line may be a header; everything after it must be data.
      if (tab.time.empty() && !header_seen) {
        header_seen = true;
        continue;
      }
      throw InputError(where + "expected two numbers 'time_s,speed_mps', got '" + echo(line) + "'");
    }
    tab.time.push_back(time);
    tab.speed.push_back(speed);
  }
  if (tab.time.empty())
    throw InputError(name + ": leader speed table has no data rows (expected rows 'time_s,speed_mps')");
  return tab;
}

}  // namespace ccfm
