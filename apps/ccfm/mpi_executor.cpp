#include "mpi_executor.hpp"

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include <time.h>
#include <unistd.h>

#include "ccfm/core/error.hpp"

#ifdef CCFM_HAVE_MPI
#include <mpi.h>
#endif

namespace ccfm::cli {

bool started_by_mpirun() {
  const char* size = std::getenv("OMPI_COMM_WORLD_SIZE");
  return size && *size;
}

bool reporting_rank() {
  const char* rank = std::getenv("OMPI_COMM_WORLD_RANK");
  return !started_by_mpirun() || !rank || std::strcmp(rank, "0") == 0;
}

namespace {
#ifdef CCFM_HAVE_MPI
// mpirun, interrupted, sends each rank SIGTERM (then SIGKILL): a rank ends at
// once with 130 (rank 0 says so), its temporaries left for the next run in the
// folder to remove; nothing is published, as files are committed only at the end.
volatile sig_atomic_t g_reporting = 0;
extern "C" void on_interrupt(int) {
  if (g_reporting) {
    static const char msg[] = "ccfm: interrupted (under mpirun); nothing written\n";
    (void)!::write(2, msg, sizeof msg - 1);
  }
  ::_exit(130);
}

// MPI_Init on construction, MPI_Finalize when the executor goes (before exit).
class MpiExecutor : public PointExecutor {
 public:
  explicit MpiExecutor(unsigned threads) : threads_(threads) {
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
    g_reporting = rank_ == 0;
    std::signal(SIGINT, on_interrupt);
    std::signal(SIGTERM, on_interrupt);
  }
  ~MpiExecutor() override { MPI_Finalize(); }
  bool reports() const override { return rank_ == 0; }

  // Every rank takes chunks of indices from one counter on rank 0 (an atomic
  // fetch-and-add, no coordinator: rank 0 computes too), runs them on its
  // threads, and at the end sends each result's text to rank 0, which decodes
  // the others' into its storage. A rank that fails reports why; rank 0 then
  // throws, so that nothing is written.
  void run(std::size_t n, const std::function<void(std::size_t)>& compute,
           const std::function<std::string(std::size_t)>& encode,
           const std::function<void(std::size_t, const std::string&)>& decode, const Progress& progress) override {
    // Rank 0's window: [0] the next index; [1 + r] rank r's beat, counted up at
    // every chunk it takes and set to -1 once it has no more. Rank 0, done with
    // its own chunks, waits for every rank's -1 and names a rank whose beat
    // stands still longer than the timeout (a stopped or hung process: the
    // gather below would wait for it forever).
    long* win_mem = nullptr;
    MPI_Win win;
    const MPI_Aint slots = rank_ == 0 ? 1 + size_ : 0;
    MPI_Win_allocate(slots * static_cast<MPI_Aint>(sizeof(long)), sizeof(long), MPI_INFO_NULL, MPI_COMM_WORLD, &win_mem,
                     &win);
    if (rank_ == 0)
      for (MPI_Aint k = 0; k < slots; ++k) win_mem[k] = 0;
    MPI_Barrier(MPI_COMM_WORLD);
    MPI_Win_lock_all(0, win);
    const long one = 1, done_mark = -1;
    auto beat = [&](bool done) {
      long old = 0;
      if (done)
        MPI_Fetch_and_op(&done_mark, &old, MPI_LONG, 0, 1 + rank_, MPI_REPLACE, win);
      else
        MPI_Fetch_and_op(&one, &old, MPI_LONG, 0, 1 + rank_, MPI_SUM, win);
      MPI_Win_flush(0, win);
    };
    // Small chunks keep the load balanced where points differ in cost (near a
    // boundary, a collision ends a run early): about 16 per rank, at most 64 points.
    const long chunk = std::max<long>(1, std::min<long>(64, static_cast<long>(n) / (8L * size_ * 2)));
    std::vector<std::size_t> mine;
    std::string failure;
    const char* inject = std::getenv("CCFM_SWEEP_FAIL_RANK");  // test hook: make one rank fail
    double longest_chunk = 0;
    while (failure.empty()) {
      beat(false);
      long start = 0;
      MPI_Fetch_and_op(&chunk, &start, MPI_LONG, 0, 0, MPI_SUM, win);
      MPI_Win_flush(0, win);
      if (start >= static_cast<long>(n)) break;
      const std::size_t lo = static_cast<std::size_t>(start), hi = std::min(n, static_cast<std::size_t>(start + chunk));
      const double t0 = MPI_Wtime();
      try {
        if (inject && std::atoi(inject) == rank_) throw std::runtime_error("failure injected by CCFM_SWEEP_FAIL_RANK");
        parallel_for(hi - lo, threads_, [&](std::size_t k) { compute(lo + k); });
        for (std::size_t j = lo; j < hi; ++j) mine.push_back(j);
      } catch (const std::exception& e) {
        failure = e.what();
      }
      longest_chunk = std::max(longest_chunk, MPI_Wtime() - t0);
      if (rank_ == 0 && progress) progress(hi, n);
    }
    beat(true);
    if (rank_ == 0) wait_for_ranks(win, longest_chunk);
    MPI_Win_unlock_all(win);
    MPI_Win_free(&win);
    // Results to rank 0: [index, length, text]... per rank, then who failed and why.
    std::string buf;
    if (rank_ != 0)
      for (std::size_t j : mine) {
        const std::string text = encode(j);
        const std::uint64_t head[2] = {j, text.size()};
        buf.append(reinterpret_cast<const char*>(head), sizeof head);
        buf += text;
      }
    const std::vector<std::string> bufs = gather(buf), statuses = gather(failure);
    if (rank_ != 0) return;
    for (int r = 0; r < size_; ++r)
      if (!statuses[static_cast<std::size_t>(r)].empty())
        throw InputError("sweep: MPI rank " + std::to_string(r) + " of " + std::to_string(size_) +
                         " failed: " + statuses[static_cast<std::size_t>(r)] + " (nothing written)");
    for (int r = 1; r < size_; ++r) {
      const std::string& b = bufs[static_cast<std::size_t>(r)];
      for (std::size_t at = 0; at < b.size();) {
        std::uint64_t head[2];
        std::memcpy(head, b.data() + at, sizeof head);
        at += sizeof head;
        decode(head[0], b.substr(at, head[1]));
        at += head[1];
      }
    }
  }

 private:
  // Rank 0: until every rank has marked itself done. A rank whose beat stands
  // still for longer than the timeout is named and the job aborted (exit 2,
  // nothing written): the later gather would otherwise wait for it forever.
  // The timeout is CCFM_MPI_TIMEOUT seconds (default 300), and at least ten
  // times the longest chunk rank 0 ran, so that slow points are not taken for a
  // stopped rank.
  void wait_for_ranks(MPI_Win win, double longest_chunk) const {
    double timeout = 300;
    if (const char* t = std::getenv("CCFM_MPI_TIMEOUT"); t && std::atof(t) > 0) timeout = std::atof(t);
    timeout = std::max(timeout, 10 * longest_chunk);
    std::vector<long> seen(static_cast<std::size_t>(size_), 0);
    std::vector<double> since(static_cast<std::size_t>(size_), MPI_Wtime());
    for (;;) {
      bool all_done = true;
      for (int r = 1; r < size_; ++r) {
        long now = 0;
        const long none = 0;
        MPI_Fetch_and_op(&none, &now, MPI_LONG, 0, 1 + r, MPI_NO_OP, win);
        MPI_Win_flush(0, win);
        const auto k = static_cast<std::size_t>(r);
        if (now == -1) continue;
        all_done = false;
        if (now != seen[k]) {
          seen[k] = now;
          since[k] = MPI_Wtime();
        } else if (MPI_Wtime() - since[k] > timeout) {
          std::fprintf(stderr,
                       "ccfm: error: MPI rank %d of %d has not reported for %.0f s (stopped, hung or lost; "
                       "CCFM_MPI_TIMEOUT sets the wait); ending the job, nothing written\n",
                       r, size_, MPI_Wtime() - since[k]);
          std::fflush(stderr);
          MPI_Abort(MPI_COMM_WORLD, 2);
        }
      }
      if (all_done) return;
      struct timespec pause {
        0, 50 * 1000 * 1000
      };
      nanosleep(&pause, nullptr);
    }
  }

  // Every rank's string at rank 0 (empty elsewhere).
  std::vector<std::string> gather(const std::string& s) const {
    const int len = static_cast<int>(s.size());
    std::vector<int> lens(static_cast<std::size_t>(size_)), offs(static_cast<std::size_t>(size_));
    MPI_Gather(&len, 1, MPI_INT, lens.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
    std::string all;
    if (rank_ == 0) {
      int total = 0;
      for (int r = 0; r < size_; ++r)
        offs[static_cast<std::size_t>(r)] = total, total += lens[static_cast<std::size_t>(r)];
      all.resize(static_cast<std::size_t>(total));
    }
    MPI_Gatherv(s.data(), len, MPI_CHAR, all.data(), lens.data(), offs.data(), MPI_CHAR, 0, MPI_COMM_WORLD);
    std::vector<std::string> out(static_cast<std::size_t>(size_));
    if (rank_ == 0)
      for (int r = 0; r < size_; ++r)
        out[static_cast<std::size_t>(r)] = all.substr(static_cast<std::size_t>(offs[static_cast<std::size_t>(r)]),
                                                      static_cast<std::size_t>(lens[static_cast<std::size_t>(r)]));
    return out;
  }

  unsigned threads_;
  int rank_ = 0, size_ = 1;
};
#endif
}  // namespace

std::unique_ptr<PointExecutor> make_executor(unsigned threads) {
  if (started_by_mpirun()) {
#ifdef CCFM_HAVE_MPI
    return std::make_unique<MpiExecutor>(threads);
#else
    throw InputError("this ccfm was built without MPI (install libopenmpi-dev and rebuild: scripts/setup.sh)");
#endif
  }
  return std::make_unique<ThreadExecutor>(threads);
}

}  // namespace ccfm::cli
