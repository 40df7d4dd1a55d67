// ccfm reproduce: every figure of the paper, reproduced and corrected, with an
// index.html. The figures are the Python package's (matplotlib), so this runs
// Debian's python3 on the package built beside this binary.
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include "ccfm/error.hpp"
#include "common.hpp"

#ifndef CCFM_PYTHON_DIR
#define CCFM_PYTHON_DIR ""
#endif

namespace ccfm::cli {

void register_reproduce(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("reproduce", "Make every figure of the paper, reproduced and corrected, and an "
                                              "index.html (the main job)");
  auto out = std::make_shared<std::string>("results");
  auto quiet = std::make_shared<bool>(false);
  cmd->add_option("--out", *out, "Output directory")->capture_default_str();
  cmd->add_flag("--quiet,-q", *quiet, "No progress on stderr");
  cmd->footer("Runs /usr/bin/python3 -m ccfm reproduce with the ccfm Python package (set CCFM_PYTHONPATH to use "
              "another copy).");
  cmd->callback([out, quiet, &exit_code] {
    const char* env = std::getenv("CCFM_PYTHONPATH");
    std::string path = env ? env : CCFM_PYTHON_DIR;
    if (const char* old = std::getenv("PYTHONPATH"); old && *old) path += std::string(":") + old;
    std::vector<std::string> args{"/usr/bin/python3", "-m", "ccfm", "reproduce", "--out", *out};
    if (*quiet) args.push_back("--quiet");
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    std::cout.flush();
    const pid_t pid = fork();
    if (pid < 0) throw InputError(std::string("reproduce: cannot start python3: ") + std::strerror(errno));
    if (pid == 0) {
      setenv("PYTHONPATH", path.c_str(), 1);
      setenv("MPLBACKEND", "Agg", 0);
      execv(argv[0], argv.data());
      std::cerr << "ccfm: error: cannot run /usr/bin/python3 (" << std::strerror(errno)
                << "); run scripts/setup.sh to install it\n";
      _exit(127);
    }
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  });
}

}  // namespace ccfm::cli
