#include "io/input_file.hpp"

#include <fstream>
#include <sstream>
#include <system_error>

#include "ccfm/core/error.hpp"

namespace ccfm::detail {

namespace fs = std::filesystem;

std::string read_input_file(const fs::path& path, const std::string& what, std::uintmax_t max_bytes) {
  const std::string name = echo(path.string(), 200) + ": ";
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  // Only a missing file is "no such file": a loop of links or a refused stat says what it is.
  if (ec && ec != std::errc::no_such_file_or_directory && ec != std::errc::not_a_directory)
    throw InputError(name + "cannot open the " + what + " (" + ec.message() + ")");
  if (ec || !fs::exists(st)) throw InputError(name + "no such " + what);
  if (fs::is_directory(st)) throw InputError(name + "is a directory, not a " + what);
  if (!fs::is_regular_file(st)) throw InputError(name + "not a regular file (a " + what + " must be one)");
  const std::uintmax_t size = fs::file_size(path, ec);
  if (!ec && size > max_bytes)
    throw InputError(name + std::to_string(size) + " bytes, more than the " + std::to_string(max_bytes >> 20) +
                     " MiB a " + what + " may have");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(name + "cannot read the " + what);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace ccfm::detail
