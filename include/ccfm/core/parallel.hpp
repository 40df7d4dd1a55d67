#pragma once
// Where the independent points of a study (a sweep's grid, a bifurcation
// diagram's kappas) are computed: threads in this process, or (from the CLI)
// the ranks of an MPI job. A study writes its points' results into a vector by
// index, so the outcome is that of a serial run, in the same order, whatever
// ran where.
#include <cstddef>
#include <functional>
#include <string>

namespace ccfm {

using Progress = std::function<void(std::size_t done, std::size_t total)>;

/// Runs fn(j) for j in [0, n) on `threads` threads (0: every core), pulling
/// indices one at a time (dynamic load balancing). The first exception thrown
/// by any fn is rethrown after all threads stop. `progress` is called under a
/// lock after each point.
void parallel_for(std::size_t n, unsigned threads, const std::function<void(std::size_t)>& fn,
                  const Progress& progress = {});

/// A study's points, run somewhere. compute(j) computes point j into the
/// study's own storage; a distributed executor that runs j in another process
/// sends encode(j) (text) to the reporting process, which calls decode(j, text)
/// to store it there. decode(j, encode(j)) must restore point j exactly.
class PointExecutor {
 public:
  virtual ~PointExecutor() = default;
  virtual void run(std::size_t n, const std::function<void(std::size_t)>& compute,
                   const std::function<std::string(std::size_t)>& encode,
                   const std::function<void(std::size_t, const std::string&)>& decode, const Progress& progress) = 0;
  /// Whether this process holds every point afterwards and writes the results
  /// (false on MPI ranks other than 0).
  virtual bool reports() const { return true; }
};

/// The executor of a single process: parallel_for on its threads.
class ThreadExecutor : public PointExecutor {
 public:
  explicit ThreadExecutor(unsigned threads = 0) : threads_(threads) {}
  void run(std::size_t n, const std::function<void(std::size_t)>& compute,
           const std::function<std::string(std::size_t)>&, const std::function<void(std::size_t, const std::string&)>&,
           const Progress& progress) override {
    parallel_for(n, threads_, compute, progress);
  }

 private:
  unsigned threads_;
};

}  // namespace ccfm
