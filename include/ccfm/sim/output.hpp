#pragma once
// Writers: files appear atomically (written under a temporary name, then
// renamed), so an interrupted run leaves either nothing or a whole file.
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "ccfm/sim/block_observer.hpp"
#include "ccfm/sim/simulate.hpp"

namespace ccfm {

class AtomicFile {
 public:
  /// With `external`, only the temporary name is reserved: a library that writes
  /// its own files (NetCDF) writes temporary(), and finish() syncs it.
  explicit AtomicFile(std::filesystem::path target, bool external = false);
  ~AtomicFile();  // removes the temporary file unless committed
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  void write(const std::string& s);
  /// Flushes, syncs and closes the temporary file (once; later calls do nothing).
  /// Throws InputError on I/O failure.
  void finish();
  /// finish(), then renames onto the target.
  void commit();
  const std::filesystem::path& target() const { return target_; }
  const std::filesystem::path& temporary() const { return tmp_; }
  /// Called by OutputSet once it has renamed the file into place.
  void mark_committed() { committed_ = true; }

 private:
  std::filesystem::path target_, tmp_;
  std::FILE* f_ = nullptr;
  std::size_t unsynced_ = 0;  // bytes written since the disk was last asked to catch up
  bool external_ = false, committed_ = false, finished_ = false;
};

/// Removes the temporary files (".NAME.tmp.PID...") that processes no longer
/// running left in `dir` (a run killed by SIGKILL cannot remove its own); a
/// live process's are kept. Returns how many were removed.
std::size_t remove_dead_temporaries(const std::filesystem::path& dir);

/// Writes `text` to `path` atomically.
void write_file_atomically(const std::filesystem::path& path, const std::string& text);

/// The files of one run in one directory, committed as a set: each is written
/// under a temporary name; commit() renames them all into place, and if one
/// rename fails the earlier ones are undone (the previous files restored), so
/// the directory holds either the old run's files or the new run's, never a mix.
/// The directory is locked (flock) for the set's lifetime: a second writer is
/// refused at once with a message, instead of interleaving its files.
class OutputSet {
 public:
  /// Creates `dir` if needed and locks it; InputError if it is not a writable
  /// directory or another process holds the lock.
  explicit OutputSet(std::filesystem::path dir, std::string what = "--out");
  ~OutputSet();
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;
  const std::filesystem::path& dir() const { return dir_; }
  /// A file this run writes (not owned; it must outlive commit()).
  void add(AtomicFile& f) { files_.push_back(&f); }
  /// A file of an earlier run that this run does not write: removed on commit,
  /// so that it is never mistaken for this run's.
  void remove_stale(const std::string& name) { stale_.push_back(dir_ / name); }
  void commit();

 private:
  std::filesystem::path dir_;
  std::string what_;
  int lock_fd_ = -1;
  std::vector<AtomicFile*> files_;
  std::vector<std::filesystem::path> stale_;
};

/// The sample times k * every of a run: start() gives t = 0, step(s) the times in (t0, t1].
class SampleClock {
 public:
  explicit SampleClock(double every) : every_(every) {}
  template <class Emit>
  void start(const StepData& s, Emit&& emit) {
    emit(s, 0.0);
    next_ = 1;
  }
  template <class Emit>
  void step(const StepData& s, Emit&& emit) {
    for (double t; due(t = static_cast<double>(next_) * every_, s.t1); ++next_) emit(s, std::min(t, s.t1));
  }
  /// Whether a step ending at t1 holds a sample time; moves past them as step() would, without emitting.
  bool take(double t1) {
    bool any = false;
    for (; due(static_cast<double>(next_) * every_, t1); ++next_) any = true;
    return any;
  }

 private:
  bool due(double t, double t1) const { return t <= t1 + 1e-9 * every_; }
  double every_;
  std::size_t next_ = 0;
};

/// An observer that looks only at the steps that hold its sample times (the
/// trajectory writers). Under the block protocol it keeps, of each vehicle's
/// rows, the two ends of those steps, and on commit passes them to step() as
/// whole-platoon StepData, exactly as the row-by-row engine would.
class SampledObserver : public BlockObserver {
 public:
  explicit SampledObserver(double sample_every);
  ~SampledObserver() override;
  /// Two open blocks (simulate on two threads): each keeps its own picks, and
  /// the commit, from one thread, writes the oldest.
  bool takes_two_open_blocks() const override { return true; }
  void begin_block(const BlockInfo& b) override;
  void vehicle_block(const VehicleBlock& v) override;
  void commit_block() override;
  void discard_block() override;

 protected:
  SampleClock clock_;  // at the committed rows (step() emits by it)
  /// For start(): the first open block plans from the committed clock.
  void sync_plan() { plan_ = clock_; }
  /// From now on a committed block's samples go to step() on a thread of this
  /// observer's own, in order, while the engine steps the next blocks (at most
  /// two blocks wait; the engine waits for more). Samples the row-by-row engine
  /// passes to step() directly stay on its thread.
  void emit_behind();
  /// Returns once every committed sample has been through step(), rethrowing
  /// what step() threw there.
  void wait_behind();
  /// Stops the thread, dropping what waits; a derived class that called
  /// emit_behind() calls this in its destructor, before its members go.
  void stop_behind();
  /// Runs `task` on the thread once every committed sample has been emitted
  /// (at once, here, without one); wait_behind() waits for it too.
  void then_behind(std::function<void()> task);

 private:
  struct Behind;
  struct Open {  // one open block
    std::size_t vehicles = 0;
    bool held_acceleration = false;
    const LeaderProfile* leader = nullptr;
    std::vector<double> t;       // per picked step: t[k-1], t[k] (the engine's times change with its next block)
    std::vector<double> ends;    // per vehicle, per picked step: x0, u0, a0, x1, u1, a1
    std::vector<std::size_t> k;  // the picked steps
  };
  // Passes a block's picked steps to step() (platoon-major StepData, from `ends`' layout).
  void emit_picked(const std::vector<double>& t, const std::vector<double>& ends, std::size_t picked, std::size_t n1,
                   const LeaderProfile* leader, std::vector<double>& rows);
  SampleClock plan_;          // advanced by begin_block over every begun block
  std::vector<double> rows_;  // emit_picked's, on the engine's thread
  Open open_[2];              // by the block's parity
  std::atomic<std::size_t> committed_{0};
  std::unique_ptr<Behind> behind_;
};

/// Keeps the sampled trajectory in memory (for the Python package): row k of
/// each matrix is time[k], column i vehicle i (0 = leader).
class TrajectoryRecorder : public SampledObserver {
 public:
  explicit TrajectoryRecorder(double sample_every) : SampledObserver(sample_every) {}
  void start(const StepData& s) override;
  void step(const StepData& s) override;
  std::size_t vehicles() const { return vehicles_; }
  /// Room for a run's samples up front: growing the vectors as the run goes held
  /// up to three times the trajectory at once (the old and the doubled storage).
  void reserve(std::size_t rows, std::size_t vehicles);
  std::vector<double> time, position, speed, acceleration;  // row-major, time.size() x vehicles()

 private:
  void record(const StepData& s, double t);
  std::size_t vehicles_ = 0;
};

/// A trajectory file written as the run goes, committed by the caller (alone
/// or in an OutputSet) once the run is over; an uncommitted one leaves nothing.
class TrajectoryWriter : public SampledObserver {
 public:
  explicit TrajectoryWriter(double sample_every) : SampledObserver(sample_every) {}
  /// Writes what is buffered and closes the file, leaving the commit to an OutputSet.
  virtual void flush() = 0;
  /// Begins flush()'s work where it can go on while the caller does other
  /// things (the file's sync, on the writer's own thread); flush() still waits.
  virtual void start_flush() {}
  virtual AtomicFile& file() = 0;
  /// flush(), then commit the file on its own.
  void commit() {
    flush();
    file().commit();
  }
};

/// Streams trajectory.csv: one row per (time, vehicle) every `sample_every` s,
/// columns time_s,vehicle,position_m,speed_mps,acceleration_mps2,headway_m,relative_speed_mps
/// (the leader, vehicle 0, has empty headway and relative speed).
class TrajectoryCsvWriter : public TrajectoryWriter {
 public:
  /// `behind`: format and write on a thread of the writer's own (emit_behind),
  /// overlapping the simulation; the same file either way.
  TrajectoryCsvWriter(const std::filesystem::path& path, double sample_every, bool behind = false);
  ~TrajectoryCsvWriter() override;
  void start(const StepData& s) override;
  void step(const StepData& s) override;
  void flush() override;
  void start_flush() override;
  AtomicFile& file() override { return file_; }

 private:
  void write_sample(const StepData& s, double t);
  AtomicFile file_;
  std::string buf_;
};

}  // namespace ccfm
