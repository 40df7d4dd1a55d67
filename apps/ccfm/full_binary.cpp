#include "full_binary.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>
#include <system_error>

#include "common.hpp"

namespace ccfm::cli {

namespace {
char** g_argv = nullptr;
}

void remember_argv(char** argv) { g_argv = argv; }
char** remembered_argv() { return g_argv; }

int run_full(char** argv, const char* why) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec), dir = self.parent_path();
  // Next to ccfm in the build tree; where `cmake --install` puts it otherwise.
  const fs::path candidates[] = {dir / "ccfm-full", dir / CCFM_FULL_FROM_BIN};
  for (const fs::path& p : candidates)
    if (!ec && ::access(p.c_str(), X_OK) == 0) {
      ::execv(p.c_str(), argv);
      std::cerr << "ccfm: error: " << why << " runs in " << p.string() << ", which failed to start ("
                << std::strerror(errno) << ")\n";
      return kInternal;
    }
  std::cerr << "ccfm: error: " << why << " runs in ccfm-full, installed with ccfm (looked in " << candidates[0].string()
            << " and " << candidates[1].lexically_normal().string() << "); build it with scripts/setup.sh\n";
  return kInternal;
}

}  // namespace ccfm::cli
