#pragma once
// Where a study's points run: this process's threads, or, when the process was
// started by mpirun (Open MPI sets OMPI_COMM_WORLD_SIZE) and ccfm was built
// with MPI, every rank of the job. Without mpirun nothing of MPI is touched.
#include <memory>

#include "ccfm/core/parallel.hpp"

namespace ccfm::cli {

/// True when mpirun started this process (Open MPI sets OMPI_COMM_WORLD_SIZE).
bool started_by_mpirun();
/// False on an MPI rank other than 0: what every rank would say alike (a bad
/// input) is said once, by rank 0.
bool reporting_rank();

/// The executor for this process; `threads` per process (0: every core).
std::unique_ptr<PointExecutor> make_executor(unsigned threads);

}  // namespace ccfm::cli
