// A long scenario (a platoon written out as [[vehicle]] tables) parsed as two
// documents at once, split at a [[vehicle]] header near the middle. toml++
// takes 3 us a table (10^4 followers: 30 ms, the largest fixed cost of a run);
// the halves take half as long on two cores. The second half's tables are the
// ones the whole document's parse would append to the same array, so the two
// documents merge into the whole one's tree, sources and all (its lines are
// kept by starting it with as many empty lines as the first half has; only a
// table's or an array's end, which nothing reads, is its half's).
//
// Only where that is sure: no multi-line strings (a header line could be
// inside one), the first half's `vehicle` an array of [[vehicle]] tables, and
// no other top-level key in both halves (a table continued or redefined across
// the split). Anything else, or a syntax error in either half, returns nothing:
// the caller parses the whole document, which gives the usual errors.
#include <algorithm>
#include <future>
#include <system_error>

#include "io/scenario_internal.hpp"

namespace ccfm::detail {

namespace {
constexpr std::size_t kMinBytes = std::size_t{128} << 10;  // ~2500 followers; at 1000 the halves gained nothing

// Where a line that is only a [[vehicle]] header (and a comment) begins, at or after `from`.
std::size_t header_line(const std::string& text, std::size_t from) {
  static constexpr std::string_view header = "\n[[vehicle]]";
  for (std::size_t at = text.find(header, from); at != std::string::npos; at = text.find(header, at + 1)) {
    const std::size_t after = at + header.size();
    const char c = after < text.size() ? text[after] : '\n';
    if (c == '\n' || c == '\r' || c == ' ' || c == '\t' || c == '#') return at + 1;
  }
  return std::string::npos;
}
}  // namespace

std::optional<toml::table> parse_toml_halves(const std::string& text, const std::string& source) {
#if defined(__EMSCRIPTEN__)
  (void)text, (void)source;
  return std::nullopt;  // the explorer's page has one thread
#else
  if (text.size() < kMinBytes || text.find("\"\"\"") != std::string::npos || text.find("'''") != std::string::npos)
    return std::nullopt;
  const std::size_t split = header_line(text, text.size() / 2);
  if (split == std::string::npos) return std::nullopt;
  std::string rear_text(static_cast<std::size_t>(std::count(text.begin(), text.begin() + split, '\n')), '\n');
  rear_text.append(text, split);
  const std::string_view front_text(text.data(), split);
  std::optional<toml::table> front, rear;
  try {
    auto later = std::async(std::launch::async, [&] { return toml::parse(rear_text, source); });
    try {
      front = toml::parse(front_text, source);
    } catch (const toml::parse_error&) {
      later.wait();  // its error, if any, goes with the future
      return std::nullopt;
    }
    rear = later.get();
  } catch (const toml::parse_error&) {
    return std::nullopt;
  } catch (const std::system_error&) {  // no thread to be had
    return std::nullopt;
  }
  toml::array* va = front->get_as<toml::array>("vehicle");
  toml::array* vb = rear->get_as<toml::array>("vehicle");
  // A static `vehicle = [...]` cannot take [[vehicle]] tables: only a header's table begins with "[[".
  if (!va || !vb || va->empty() || !va->back().is_table()) return std::nullopt;
  const std::size_t at = byte_of_position(text, va->back().source().begin);
  if (at >= text.size() || text.compare(at, 2, "[[") != 0) return std::nullopt;
  for (const auto& [key, node] : *rear)
    if (key != "vehicle" && front->contains(key.str())) return std::nullopt;
  va->reserve(va->size() + vb->size());
  for (toml::node& t : *vb) va->push_back(std::move(*t.as_table()));
  for (auto& [key, node] : *rear)
    if (key != "vehicle") front->insert(key, std::move(node));
  return front;
#endif
}

}  // namespace ccfm::detail
