#include "python_runner.hpp"

#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>

#include "ccfm/core/error.hpp"

#ifndef CCFM_PYTHON_DIR
#define CCFM_PYTHON_DIR ""
#endif
#ifndef CCFM_PYTHON_FROM_BIN
#define CCFM_PYTHON_FROM_BIN ""
#endif
#ifndef CCFM_BIN_FROM_FULL
#define CCFM_BIN_FROM_FULL "."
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
}  // namespace

std::string python_package_dir() {
  if (const char* env = std::getenv("CCFM_PYTHONPATH"); env && *env) return env;
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec && *CCFM_PYTHON_FROM_BIN)
    // ccfm is in bin; ccfm-full (apps/ccfm/full_binary.hpp) in libexec/ccfm, CCFM_BIN_FROM_FULL from bin.
    for (const fs::path& bin : {exe.parent_path(), exe.parent_path() / CCFM_BIN_FROM_FULL}) {
      const fs::path installed = (bin / CCFM_PYTHON_FROM_BIN).lexically_normal();
      if (fs::exists(installed / "ccfm" / "__init__.py", ec)) return installed.string();
    }
  return CCFM_PYTHON_DIR;
}

int run_python(const std::vector<std::string>& module_args) {
  std::string path = python_package_dir();
  if (const char* old = std::getenv("PYTHONPATH"); old && *old) path += std::string(":") + old;
  std::vector<std::string> args{"/usr/bin/python3", "-m", "ccfm"};
  args.insert(args.end(), module_args.begin(), module_args.end());
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::cout.flush();
  g_child = 0;
  g_pending = 0;
  std::signal(SIGINT, forward_signal);
  std::signal(SIGTERM, forward_signal);
  const pid_t parent = ::getpid();
  const std::string parent_text = std::to_string(parent);
  const pid_t pid = fork();
  if (pid < 0) throw InputError(std::string("cannot start python3: ") + std::strerror(errno));
  if (pid == 0) {
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    // The child dies with its parent: a SIGKILLed ccfm sends it SIGTERM, which
    // its handler turns into "nothing written" (it once went on and published
    // into the folder 10 s later). The check after it covers a parent that died
    // before the request was made.
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) _exit(130);
    // Also told to the child, which checks before it publishes anything.
    setenv("CCFM_PARENT_PID", parent_text.c_str(), 1);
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
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace ccfm::cli
