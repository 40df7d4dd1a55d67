#pragma once
// The subcommands whose figures come from the ccfm Python package (matplotlib)
// run Debian's python3 on it: `reproduce`, and `sweep --plot`.
#include <string>
#include <vector>

namespace ccfm::cli {

/// The ccfm Python package to run: $CCFM_PYTHONPATH, else the one installed
/// beside this binary (<prefix>/bin/ccfm -> <prefix>/lib/ccfm/python), else the
/// build tree's.
std::string python_package_dir();

/// Runs /usr/bin/python3 -m ccfm ARGS... with the package on PYTHONPATH, passing
/// SIGINT and SIGTERM on to it and waiting for it (so that it can clean up);
/// returns its exit code (128 + signal if a signal ended it).
int run_python(const std::vector<std::string>& args);

}  // namespace ccfm::cli
