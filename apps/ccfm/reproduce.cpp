// ccfm reproduce: every figure of the paper, reproduced and corrected, with an
// index.html. The figures are the Python package's (matplotlib), so this runs
// Debian's python3 on the package built beside this binary.
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "ccfm/error.hpp"
#include "common.hpp"

#ifndef CCFM_PYTHON_DIR
#define CCFM_PYTHON_DIR ""
#endif
#ifndef CCFM_PYTHON_FROM_BIN
#define CCFM_PYTHON_FROM_BIN ""
#endif

namespace ccfm::cli {

namespace {
volatile sig_atomic_t g_child = 0, g_pending = 0;
extern "C" void forward_signal(int sig) {
  if (g_child > 0)
    ::kill(static_cast<pid_t>(g_child), sig);
  else
    g_pending = sig;
}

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
// The ccfm Python package to run: $CCFM_PYTHONPATH, else the one installed
// beside this binary (<prefix>/bin/ccfm -> <prefix>/lib/ccfm/python), else the
// build tree's.
std::string python_package_dir() {
  if (const char* env = std::getenv("CCFM_PYTHONPATH"); env && *env) return env;
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec && *CCFM_PYTHON_FROM_BIN) {
    const fs::path installed = (exe.parent_path() / CCFM_PYTHON_FROM_BIN).lexically_normal();
    if (fs::exists(installed / "ccfm" / "__init__.py", ec)) return installed.string();
  }
  return CCFM_PYTHON_DIR;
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
    std::string path = python_package_dir();
    if (const char* old = std::getenv("PYTHONPATH"); old && *old) path += std::string(":") + old;
    std::vector<std::string> args{"/usr/bin/python3", "-m", "ccfm", "reproduce", "--out", *out};
    if (*quiet) args.push_back("--quiet");
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    check_output_dir(*out);
    std::cout.flush();
    // The child is told of SIGINT/SIGTERM and waited for: it removes its staging
    // directory, so the output is either whole or untouched.
    g_child = 0;
    std::signal(SIGINT, forward_signal);
    std::signal(SIGTERM, forward_signal);
    const pid_t pid = fork();
    if (pid < 0) throw InputError(std::string("reproduce: cannot start python3: ") + std::strerror(errno));
    if (pid == 0) {
      std::signal(SIGINT, SIG_DFL);
      std::signal(SIGTERM, SIG_DFL);
      setenv("PYTHONPATH", path.c_str(), 1);
      setenv("MPLBACKEND", "Agg", 0);
      execv(argv[0], argv.data());
      std::cerr << "ccfm: error: cannot run /usr/bin/python3 (" << std::strerror(errno)
                << "); run scripts/setup.sh to install it\n";
      _exit(127);
    }
    g_child = pid;
    if (g_pending) ::kill(pid, g_pending);
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  });
}

}  // namespace ccfm::cli
