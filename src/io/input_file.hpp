#pragma once
// Private to the library: reading a user's input file (a scenario, a speed
// table) only when it is what such a file can be, with a message naming what
// it is instead (not found, a directory, not a regular file, too large).
#include <cstdint>
#include <filesystem>
#include <string>

namespace ccfm::detail {

/// The file's bytes; InputError "<path>: <what> ..." otherwise. `what` names the
/// file's role in messages ("scenario file", "leader speed table").
std::string read_input_file(const std::filesystem::path& path, const std::string& what, std::uintmax_t max_bytes);

}  // namespace ccfm::detail
