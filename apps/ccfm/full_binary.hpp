#pragma once
// Two executables, one command line: `ccfm` links only what most runs need
// (no NetCDF, Ceres or Open MPI: their 70 shared libraries took 15 ms to load,
// more than a 1000-vehicle simulation), and hands the rest - calibrate, a
// NetCDF trajectory, a run under mpirun - to `ccfm-full`, the same program with
// everything, by exec (same process, arguments and environment).
namespace ccfm::cli {

/// True in the `ccfm` that forwards (built with CCFM_CLI_LIGHT).
constexpr bool kLight =
#ifdef CCFM_CLI_LIGHT
    true;
#else
    false;
#endif

/// Replaces this process with ccfm-full and the same arguments; `why` names the
/// feature in the error when ccfm-full cannot be run (then it returns kInternal).
int run_full(char** argv, const char* why);

/// The arguments of this process, for run_full from inside a subcommand.
void remember_argv(char** argv);
char** remembered_argv();

}  // namespace ccfm::cli
