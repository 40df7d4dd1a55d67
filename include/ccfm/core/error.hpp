#pragma once
// Errors that reach the user. Every invalid input names the field, the value
// and what is allowed, so that the CLI can print it verbatim.
#include <stdexcept>
#include <string>
#include <string_view>

namespace ccfm {

/// A parameter outside its allowed range, a malformed scenario, a missing file.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

/// A key the scenario has no place for: unknown (with the nearest known one),
/// malformed, or a vehicle index beyond the platoon. Its own type because no
/// value can mend it: a sweep over such a key is refused as a whole.
class KeyError : public InputError {
 public:
  using InputError::InputError;
};

/// A value that fails validation: "[where]<field> = <value>: <allowed>".
class ValidationError : public InputError {
 public:
  /// `where` ("file:line:col: ", "--set: ") leads the message when the value's origin is known.
  ValidationError(std::string field, std::string value, std::string allowed, const std::string& where = "");
  const std::string& field() const noexcept { return field_; }
  const std::string& value() const noexcept { return value_; }
  const std::string& allowed() const noexcept { return allowed_; }
  /// The same error with its field placed under a parent ("vehicle.2." + field).
  ValidationError under(const std::string& prefix) const;

 private:
  std::string field_, value_, allowed_;
};

/// User text as it may appear in a message: valid UTF-8 is kept, control
/// characters and invalid bytes become \\xNN (\\n, \\t as such), and text longer
/// than `max_bytes` is cut with a note of its full length, so that a message
/// stays one readable line whatever the input held.
std::string echo(std::string_view text, std::size_t max_bytes = 80);

/// Whether `text` is valid UTF-8 (shortest forms, no surrogates, at most U+10FFFF).
bool valid_utf8(std::string_view text);

/// Levenshtein distance, for "did you mean" suggestions.
std::size_t edit_distance(std::string_view a, std::string_view b);

/// Formats a double the way messages and reports show it (shortest round-trip).
std::string format_number(double x);

/// Four significant digits, for numbers in sentences people read (warnings,
/// reasons): the JSON documents give the same numbers at full precision.
std::string format_brief(double x);

/// Throws ValidationError unless x is finite and lo <(=) x <(=) hi.
/// Bounds may be +-infinity; `lo_open`/`hi_open` select strict inequalities.
void require_range(const std::string& field, double x, double lo, bool lo_open, double hi, bool hi_open);

}  // namespace ccfm
