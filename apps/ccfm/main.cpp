// ccfm: the command line. One file per subcommand; each registers itself here.
#include <cstdio>
#include <exception>
#include <iostream>

#include <CLI/CLI.hpp>

#include "ccfm/error.hpp"
#include "ccfm/version.hpp"
#include "common.hpp"

namespace ccfm::cli {
void register_analyze(CLI::App& app, int& exit_code);
void register_design(CLI::App& app, int& exit_code);
void register_simulate(CLI::App& app, int& exit_code);
void register_hopf(CLI::App& app, int& exit_code);
void register_bifurcation(CLI::App& app, int& exit_code);
void register_reproduce(CLI::App& app, int& exit_code);
}  // namespace ccfm::cli

int main(int argc, char** argv) {
  using namespace ccfm::cli;
  CLI::App app{"ccfm: stability, convergence and simulation of car-following platoons with reaction delays\n"
               "(classical Gazis-Herman-Rothery model). Run a subcommand with --help for its options."};
  app.set_version_flag("--version", std::string("ccfm ") + ccfm::version);
  app.require_subcommand(1);
  int exit_code = kOk;  // set by the subcommand that ran
  register_analyze(app, exit_code);
  register_design(app, exit_code);
  register_simulate(app, exit_code);
  register_hopf(app, exit_code);
  register_bifurcation(app, exit_code);
  register_reproduce(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kUsage;
  } catch (const ccfm::InputError& e) {
    std::cerr << "ccfm: error: " << e.what() << "\n";
    return kUsage;
  } catch (const std::exception& e) {
    std::cerr << "ccfm: internal error: " << e.what() << "\n";
    return kInternal;
  }
  return exit_code;
}
