// ccfm: the command line. One file per subcommand; each registers itself here.
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "ccfm/core/error.hpp"
#include "ccfm/version.hpp"
#include "common.hpp"
#include "full_binary.hpp"
#include "mpi_executor.hpp"

namespace ccfm::cli {
void register_analyze(CLI::App& app, int& exit_code);
void register_design(CLI::App& app, int& exit_code);
void register_simulate(CLI::App& app, int& exit_code);
void register_hopf(CLI::App& app, int& exit_code);
void register_bifurcation(CLI::App& app, int& exit_code);
void register_orbits(CLI::App& app, int& exit_code);
void register_reproduce(CLI::App& app, int& exit_code);
void register_sweep(CLI::App& app, int& exit_code);
void register_robust(CLI::App& app, int& exit_code);
void register_calibrate(CLI::App& app, int& exit_code);
}  // namespace ccfm::cli

int main(int argc, char** argv) {
  using namespace ccfm::cli;
#if defined(__GLIBC__)
  // No fastbins: freeing a parsed scenario of 10^4 [[vehicle]] tables (toml++
  // allocates a map per table) was 3-11 ms of glibc consolidating them, 2 ms
  // without; the parse itself takes as long either way.
  mallopt(M_MXFAST, 0);
#endif
  // Every input is recorded in the JSON outputs (provenance, messages), and JSON
  // holds only UTF-8: refuse other bytes here, shown escaped, rather than fail
  // when a file is written.
  for (int k = 1; k < argc; ++k)
    if (!ccfm::valid_utf8(argv[k])) {
      std::cerr << "ccfm: error: argument " << k << " \"" << ccfm::echo(argv[k], 200)
                << "\" is not valid UTF-8 (its bytes are shown as \\xNN); ccfm records its arguments in JSON, "
                   "which holds only UTF-8 text: rename the file or retype the value\n";
      return kUsage;
    }
  remember_argv(argv);
  if constexpr (kLight) {
    if (started_by_mpirun()) return run_full(argv, "a study under mpirun (Open MPI)");
    if (argc > 1 && std::string(argv[1]) == "calibrate") return run_full(argv, "ccfm calibrate (Ceres)");
  }
  CLI::App app{
      "ccfm: stability, convergence and simulation of car-following platoons with reaction delays\n"
      "(classical Gazis-Herman-Rothery model). Run a subcommand with --help for its options."};
  app.set_version_flag("--version", std::string("ccfm ") + ccfm::version);
  app.require_subcommand(1);
  int exit_code = kOk;  // set by the subcommand that ran
  register_analyze(app, exit_code);
  register_design(app, exit_code);
  register_simulate(app, exit_code);
  register_hopf(app, exit_code);
  register_bifurcation(app, exit_code);
  register_orbits(app, exit_code);
  register_reproduce(app, exit_code);
  register_sweep(app, exit_code);
  register_robust(app, exit_code);
  if constexpr (kLight)
    app.add_subcommand("calibrate", kCalibrateSummary)->allow_extras();  // listed here; forwarded above
  else
    register_calibrate(app, exit_code);
  // A mistyped subcommand would otherwise read as a stray argument.
  if (argc > 1 && argv[1][0] != '-') {
    const std::string given = argv[1];
    std::string nearest;
    std::size_t best = 3, known = 0;
    for (const auto* sub : app.get_subcommands({})) {
      if (sub->get_name() == given) ++known;
      if (const std::size_t d = ccfm::edit_distance(given, sub->get_name()); d < best)
        best = d, nearest = sub->get_name();
    }
    if (!known) {
      std::cerr << "ccfm: error: unknown subcommand \"" << ccfm::echo(given) << "\""
                << (nearest.empty() ? "" : " (did you mean \"" + nearest + "\"?)") << "; see ccfm --help\n";
      return kUsage;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // Worded as every other error of ccfm's, with CLI11's hint after it.
    if (reporting_rank()) std::cerr << "ccfm: error: " << e.what() << "\nRun with --help for more information.\n";
    return kUsage;
  } catch (const ccfm::InputError& e) {
    if (reporting_rank()) std::cerr << "ccfm: error: " << e.what() << "\n";
    return kUsage;
  } catch (const std::exception& e) {
    std::cerr << "ccfm: internal error: " << e.what() << "\n";
    return kInternal;
  }
  return exit_code;
}
