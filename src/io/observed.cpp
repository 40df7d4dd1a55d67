// Observed trajectories from CSV: ccfm's own trajectory.csv, NGSIM's
// vehicle-trajectory table, or one pair per file. Every cell is checked where it
// is read, so that an error names the file, line and column.
#include "ccfm/io/observed.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include "ccfm/core/error.hpp"
#include "io/csv_cells.hpp"
#include "io/input_file.hpp"

namespace ccfm {

namespace {
constexpr std::uintmax_t kMaxBytes = 4ull << 30;  // 4 GiB: NGSIM's whole US-101 table is 1.5 GB
constexpr double kFeet = 0.3048;                  // m per ft (NGSIM's unit)
constexpr double kGapFactor = 1.5;                // a step over 1.5 median steps is a missing sample

struct Columns {
  std::vector<std::string> names;           // the format's columns, in the order asked
  std::vector<std::vector<double>> values;  // values[c][row]
  std::vector<int> line;                    // each row's line in the file
  std::vector<std::size_t> index;           // each asked column's position in the header
  std::vector<std::vector<int>> column;     // values' 1-based character column, per cell
};

std::vector<std::string_view> split(std::string_view line, std::vector<int>& starts) {
  std::vector<std::string_view> cells;
  starts.clear();
  std::size_t b = 0;
  for (;;) {
    const std::size_t e = line.find(',', b);
    cells.push_back(line.substr(b, e == std::string_view::npos ? std::string_view::npos : e - b));
    starts.push_back(static_cast<int>(b) + 1);
    if (e == std::string_view::npos) break;
    b = e + 1;
  }
  return cells;
}

struct Lines {
  std::string_view text;
  std::size_t pos = 0;
  int number = 0;
  bool next(std::string_view& out) {
    if (pos >= text.size()) return false;
    const std::size_t e = text.find('\n', pos);
    out = text.substr(pos, e == std::string_view::npos ? std::string_view::npos : e - pos);
    pos = e == std::string_view::npos ? text.size() : e + 1;
    ++number;
    if (number == 1 && out.substr(0, 3) == "\xEF\xBB\xBF") out.remove_prefix(3);  // a UTF-8 byte-order mark
    if (!out.empty() && out.back() == '\r') out.remove_suffix(1);
    return true;
  }
};

std::vector<std::string> header_names(std::string_view line) {
  std::vector<int> starts;
  std::vector<std::string> names;
  for (auto c : split(line, starts)) names.push_back(detail::trim(c));
  return names;
}

bool has(const std::vector<std::string>& h, std::initializer_list<const char*> names) {
  return std::all_of(names.begin(), names.end(),
                     [&](const char* n) { return std::find(h.begin(), h.end(), n) != h.end(); });
}

const std::vector<const char*>& required(ObservedFormat f) {
  static const std::vector<const char*> ccfm{"time_s", "vehicle", "position_m", "speed_mps"};
  static const std::vector<const char*> ngsim{"Vehicle_ID", "Frame_ID", "Global_Time", "Local_Y", "v_Vel", "Preceding"};
  static const std::vector<const char*> pairs{"time_s", "leader_position_m", "leader_speed_mps", "follower_position_m",
                                              "follower_speed_mps"};
  return f == ObservedFormat::Ngsim ? ngsim : f == ObservedFormat::Pairs ? pairs : ccfm;
}

ObservedFormat detect(const std::vector<std::string>& h, const std::string& source) {
  if (has(h, {"Vehicle_ID", "Frame_ID", "Preceding"})) return ObservedFormat::Ngsim;
  if (has(h, {"leader_position_m", "follower_position_m"})) return ObservedFormat::Pairs;
  if (has(h, {"time_s", "vehicle", "position_m"})) return ObservedFormat::Ccfm;
  throw InputError(source + ":1: cannot tell the format from the header (expected ccfm's 'time_s,vehicle,position_m," +
                   "speed_mps', NGSIM's 'Vehicle_ID,Frame_ID,...,Preceding' or 'time_s,leader_position_m,...'); " +
                   "give --format ccfm|ngsim|pairs");
}

Columns read_columns(Lines& lines, const std::vector<std::string>& header, ObservedFormat f, const std::string& source,
                     int header_line) {
  Columns c;
  for (const char* n : required(f)) {
    const auto it = std::find(header.begin(), header.end(), n);
    if (it == header.end())
      throw InputError(source + ":" + std::to_string(header_line) + ": the header has no column '" + n + "' (format " +
                       to_string(f) + " needs " +
                       [&] {
                         std::string all;
                         for (const char* r : required(f)) all += (all.empty() ? "" : ", ") + std::string(r);
                         return all;
                       }() +
                       ")");
    c.names.push_back(n);
    c.index.push_back(static_cast<std::size_t>(it - header.begin()));
  }
  c.values.resize(c.names.size());
  c.column.resize(c.names.size());
  std::string_view line;
  std::vector<int> starts;
  while (lines.next(line)) {
    const std::string t = detail::trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::string where = source + ":" + std::to_string(lines.number) + ":";
    const auto cells = split(line, starts);
    if (cells.size() < header.size())
      throw InputError(where + " " + std::to_string(cells.size()) + " cells, the header has " +
                       std::to_string(header.size()));
    for (std::size_t k = 0; k < c.names.size(); ++k) {
      const std::size_t j = c.index[k];
      double v = 0;
      const detail::Cell r = detail::parse_cell(detail::trim(cells[j]), v);
      const std::string at = where + std::to_string(starts[j]) + ": " + c.names[k] + " = '" + echo(cells[j]) + "'";
      if (r == detail::Cell::NotFinite) throw InputError(at + ": not a finite number");
      if (r == detail::Cell::NotNumber) throw InputError(at + ": not a number");
      c.values[k].push_back(v);
      c.column[k].push_back(starts[j]);
    }
    c.line.push_back(lines.number);
  }
  if (c.line.empty()) throw InputError(source + ": no data rows after the header");
  return c;
}

std::string located(const std::string& source, const Columns& c, std::size_t k, std::size_t row) {
  return source + ":" + std::to_string(c.line[row]) + ":" + std::to_string(c.column[k][row]) + ": ";
}

std::int64_t vehicle_number(const std::string& source, const Columns& c, std::size_t k, std::size_t row) {
  const double v = c.values[k][row];
  if (v != std::floor(v) || std::abs(v) > 9e15)
    throw InputError(located(source, c, k, row) + c.names[k] + " = " + format_number(v) + ": must be an integer");
  return static_cast<std::int64_t>(v);
}

// Keeps the longest stretch without a missing sample, saying what it cut.
void keep_longest_stretch(ObservedPair& p) {
  const std::size_t n = p.time.size();
  if (n < 3) return;
  std::vector<double> dt(n - 1);
  for (std::size_t k = 0; k + 1 < n; ++k) dt[k] = p.time[k + 1] - p.time[k];
  std::vector<double> sorted = dt;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
  const double median = sorted[sorted.size() / 2];
  std::size_t best_b = 0, best_e = 0, b = 0, gaps = 0;
  for (std::size_t k = 0; k <= dt.size(); ++k) {
    if (k == dt.size() || dt[k] > kGapFactor * median) {
      if (k < dt.size()) ++gaps;
      if (k + 1 - b > best_e - best_b) best_b = b, best_e = k + 1;
      b = k + 1;
    }
  }
  if (!gaps) return;
  auto cut = [&](std::vector<double>& v) {
    v = std::vector<double>(v.begin() + static_cast<std::ptrdiff_t>(best_b),
                            v.begin() + static_cast<std::ptrdiff_t>(best_e));
  };
  p.notes.push_back(std::to_string(gaps) + " sampling gap(s) (steps over 1.5x the median " + format_number(median) +
                    " s): fitted on the longest gap-free stretch, t = " + format_number(p.time[best_b]) + " to " +
                    format_number(p.time[best_e - 1]) + " s");
  for (auto* v : {&p.time, &p.leader_position, &p.leader_speed, &p.follower_position, &p.follower_speed}) cut(*v);
}

ObservedTrajectories from_ccfm(const Columns& c, const std::string& source) {
  // Per vehicle, its rows in file order, times increasing.
  std::map<std::int64_t, std::vector<std::size_t>> rows;
  for (std::size_t r = 0; r < c.line.size(); ++r) {
    const std::int64_t v = vehicle_number(source, c, 1, r);
    if (v < 0)
      throw InputError(located(source, c, 1, r) + "vehicle = " + std::to_string(v) + ": must be >= 0 (0 leads)");
    auto& list = rows[v];
    if (!list.empty() && !(c.values[0][r] > c.values[0][list.back()]))
      throw InputError(located(source, c, 0, r) + "time_s = " + format_number(c.values[0][r]) +
                       " is not after vehicle " + std::to_string(v) + "'s previous time " +
                       format_number(c.values[0][list.back()]) + " (line " + std::to_string(c.line[list.back()]) +
                       "): times must increase");
    list.push_back(r);
  }
  ObservedTrajectories out;
  for (const auto& [v, mine] : rows) {
    if (v == 0) continue;
    const std::string label = "vehicle " + std::to_string(v);
    const auto lead = rows.find(v - 1);
    if (lead == rows.end()) {
      out.skipped.push_back({label, "its leader, vehicle " + std::to_string(v - 1) + ", is not in the file"});
      continue;
    }
    ObservedPair p;
    p.label = label;
    p.follower = v;
    p.leader = v - 1;
    // The times both vehicles have (ccfm writes every vehicle at every sample time).
    std::size_t j = 0;
    const auto& theirs = lead->second;
    for (std::size_t r : mine) {
      while (j < theirs.size() && c.values[0][theirs[j]] < c.values[0][r]) ++j;
      if (j == theirs.size()) break;
      if (c.values[0][theirs[j]] != c.values[0][r]) continue;
      p.time.push_back(c.values[0][r]);
      p.follower_position.push_back(c.values[2][r]);
      p.follower_speed.push_back(c.values[3][r]);
      p.leader_position.push_back(c.values[2][theirs[j]]);
      p.leader_speed.push_back(c.values[3][theirs[j]]);
    }
    keep_longest_stretch(p);
    out.pairs.push_back(std::move(p));
  }
  return out;
}

ObservedTrajectories from_pairs(const Columns& c, const std::string& source) {
  ObservedPair p;
  p.label = "vehicle 1";
  for (std::size_t r = 0; r < c.line.size(); ++r) {
    if (r > 0 && !(c.values[0][r] > c.values[0][r - 1]))
      throw InputError(located(source, c, 0, r) + "time_s = " + format_number(c.values[0][r]) +
                       " is not after the previous time " + format_number(c.values[0][r - 1]) +
                       ": times must increase");
    p.time.push_back(c.values[0][r]);
    p.leader_position.push_back(c.values[1][r]);
    p.leader_speed.push_back(c.values[2][r]);
    p.follower_position.push_back(c.values[3][r]);
    p.follower_speed.push_back(c.values[4][r]);
  }
  keep_longest_stretch(p);
  ObservedTrajectories out;
  out.pairs.push_back(std::move(p));
  return out;
}

ObservedTrajectories from_ngsim(const Columns& c, const std::string& source) {
  enum { Id, Frame, Time, Y, V, Preceding };
  std::map<std::int64_t, std::vector<std::size_t>> rows;  // per vehicle, frames increasing
  double t_ref = c.values[Time][0];
  for (std::size_t r = 0; r < c.line.size(); ++r) {
    const std::int64_t id = vehicle_number(source, c, Id, r);
    vehicle_number(source, c, Frame, r);
    vehicle_number(source, c, Preceding, r);
    t_ref = std::min(t_ref, c.values[Time][r]);
    auto& list = rows[id];
    if (!list.empty() && !(c.values[Frame][r] > c.values[Frame][list.back()]))
      throw InputError(located(source, c, Frame, r) + "Frame_ID = " + format_number(c.values[Frame][r]) +
                       " is not after vehicle " + std::to_string(id) + "'s previous frame " +
                       format_number(c.values[Frame][list.back()]) + " (line " + std::to_string(c.line[list.back()]) +
                       "): frames must increase");
    list.push_back(r);
  }
  auto row_at = [&](std::int64_t id, double frame) -> std::optional<std::size_t> {
    const auto it = rows.find(id);
    if (it == rows.end()) return std::nullopt;
    const auto& list = it->second;
    const auto k = std::lower_bound(list.begin(), list.end(), frame,
                                    [&](std::size_t r, double f) { return c.values[Frame][r] < f; });
    if (k == list.end() || c.values[Frame][*k] != frame) return std::nullopt;
    return *k;
  };
  ObservedTrajectories out;
  for (const auto& [id, mine] : rows) {
    std::optional<ObservedPair> run;
    double prev_frame = -2;
    auto finish = [&](double last_frame) {
      if (!run) return;
      const double first_frame = last_frame - static_cast<double>(run->time.size()) + 1;
      run->label = "vehicle " + std::to_string(run->follower) + " behind " + std::to_string(run->leader) + ", frames " +
                   format_number(first_frame) + "-" + format_number(last_frame);
      if (run->time.size() < 2)
        out.skipped.push_back({run->label, "one frame only"});
      else
        out.pairs.push_back(std::move(*run));
      run.reset();
    };
    for (std::size_t r : mine) {
      const double frame = c.values[Frame][r];
      const auto lead_id = static_cast<std::int64_t>(c.values[Preceding][r]);
      std::optional<std::size_t> lead_row;
      if (lead_id != 0) lead_row = row_at(lead_id, frame);
      const bool continues = run && lead_id == run->leader && frame == prev_frame + 1 && lead_row;
      if (!continues) finish(prev_frame);
      if (lead_row) {
        if (!run) {
          run.emplace();
          run->follower = id;
          run->leader = lead_id;
        }
        run->time.push_back((c.values[Time][r] - t_ref) / 1000.0);  // ms -> s from the file's first time
        run->follower_position.push_back(kFeet * c.values[Y][r]);
        run->follower_speed.push_back(kFeet * c.values[V][r]);
        run->leader_position.push_back(kFeet * c.values[Y][*lead_row]);
        run->leader_speed.push_back(kFeet * c.values[V][*lead_row]);
      }
      prev_frame = frame;
    }
    finish(prev_frame);
  }
  for (auto& p : out.pairs) {
    for (std::size_t k = 1; k < p.time.size(); ++k)
      if (!(p.time[k] > p.time[k - 1]))
        throw InputError(source + ": " + p.label + ": Global_Time does not increase with Frame_ID");
    keep_longest_stretch(p);
  }
  return out;
}
}  // namespace

ObservedFormat parse_trajectory_format(std::string_view name) {
  if (name == "auto") return ObservedFormat::Auto;
  if (name == "ccfm") return ObservedFormat::Ccfm;
  if (name == "ngsim") return ObservedFormat::Ngsim;
  if (name == "pairs") return ObservedFormat::Pairs;
  throw InputError("--format = \"" + echo(name) + "\": must be one of ccfm, ngsim, pairs (or auto)");
}

std::string to_string(ObservedFormat f) {
  switch (f) {
    case ObservedFormat::Auto: return "auto";
    case ObservedFormat::Ccfm: return "ccfm";
    case ObservedFormat::Ngsim: return "ngsim";
    case ObservedFormat::Pairs: return "pairs";
  }
  return "auto";
}

ObservedTrajectories parse_observed(std::string_view text, const std::string& source, ObservedFormat format) {
  Lines lines{text};
  std::string_view line;
  std::vector<std::string> header;
  while (lines.next(line)) {
    const std::string t = detail::trim(line);
    if (t.empty() || t[0] == '#') continue;
    header = header_names(line);
    break;
  }
  if (header.empty()) throw InputError(source + ": empty (expected a header line naming the columns)");
  const int header_line = lines.number;
  if (format == ObservedFormat::Auto) format = detect(header, source);
  const Columns c = read_columns(lines, header, format, source, header_line);
  ObservedTrajectories out = format == ObservedFormat::Ngsim   ? from_ngsim(c, source)
                             : format == ObservedFormat::Pairs ? from_pairs(c, source)
                                                               : from_ccfm(c, source);
  out.format = format;
  return out;
}

ObservedTrajectories read_observed(const std::filesystem::path& path, ObservedFormat format) {
  const std::string text = detail::read_input_file(path, "trajectory file", kMaxBytes);
  return parse_observed(text, echo(path.string(), 200), format);
}

}  // namespace ccfm
