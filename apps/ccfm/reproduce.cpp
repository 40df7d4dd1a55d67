// ccfm reproduce: every figure of the paper, reproduced and corrected, with an
// index.html. The figures are the Python package's (matplotlib), so this runs
// Debian's python3 on the package built beside this binary.
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "ccfm/core/error.hpp"
#include "common.hpp"
#include "python_runner.hpp"

namespace ccfm::cli {

namespace {
// --out must be a directory we can write, or a path whose parent we can write.
void check_output_dir(const std::string& out) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path p = fs::absolute(out, ec);
  if (fs::exists(p, ec) && !fs::is_directory(p, ec))
    throw InputError("--out " + out + ": exists and is not a directory");
  fs::path existing = p;
  while (!existing.empty() && !fs::exists(existing, ec)) existing = existing.parent_path();
  // The staging directory goes beside `out`, so its parent must be writable too.
  const fs::path parent = fs::exists(p, ec) ? p.parent_path() : existing;
  for (const fs::path& d : {existing, parent})
    if (!d.empty() && ::access(d.c_str(), W_OK | X_OK) != 0)
      throw InputError("--out " + out + ": " + d.string() + " is not writable (" + std::strerror(errno) + ")");
}
}  // namespace

void register_reproduce(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("reproduce",
                                 "Make every figure of the paper, reproduced and corrected, and an "
                                 "index.html (the main job)");
  auto out = std::make_shared<std::string>("results");
  auto quiet = std::make_shared<bool>(false);
  cmd->add_option("--out", *out, "Output directory")->capture_default_str();
  cmd->add_flag("--quiet,-q", *quiet, "No progress on stderr");
  cmd->footer("Runs /usr/bin/python3 -m ccfm reproduce with the ccfm Python package in " + python_package_dir() +
              " (set CCFM_PYTHONPATH to use another copy).");
  cmd->callback([out, quiet, &exit_code] {
    check_output_dir(*out);
    // The child is told of SIGINT/SIGTERM and waited for: it removes its staging
    // directory, so the output is either whole or untouched.
    std::vector<std::string> args{"reproduce", "--out", *out};
    if (*quiet) args.push_back("--quiet");
    exit_code = run_python(args);
  });
}

}  // namespace ccfm::cli
