#pragma once
// Writers: files appear atomically (written under a temporary name, then
// renamed), so an interrupted run leaves either nothing or a whole file.
#include <cstdio>
#include <filesystem>
#include <algorithm>
#include <string>
#include <vector>

#include "ccfm/simulate.hpp"

namespace ccfm {

class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path target);
  ~AtomicFile();  // removes the temporary file unless committed
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  std::FILE* get() const { return f_; }
  void write(const std::string& s);
  /// Flushes, syncs and renames onto the target. Throws InputError on I/O failure.
  void commit();

 private:
  std::filesystem::path target_, tmp_;
  std::FILE* f_ = nullptr;
  bool committed_ = false;
};

/// Writes `text` to `path` atomically.
void write_file_atomically(const std::filesystem::path& path, const std::string& text);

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
    const double eps = 1e-9 * every_;
    for (double t; (t = static_cast<double>(next_) * every_) <= s.t1 + eps; ++next_) emit(s, std::min(t, s.t1));
  }

 private:
  double every_;
  std::size_t next_ = 0;
};

/// Keeps the sampled trajectory in memory (for the Python package): row k of
/// each matrix is time[k], column i vehicle i (0 = leader).
class TrajectoryRecorder : public Observer {
 public:
  explicit TrajectoryRecorder(double sample_every) : clock_(sample_every) {}
  void start(const StepData& s) override;
  void step(const StepData& s) override;
  std::size_t vehicles() const { return vehicles_; }
  std::vector<double> time, position, speed, acceleration;  // row-major, time.size() x vehicles()

 private:
  void record(const StepData& s, double t);
  SampleClock clock_;
  std::size_t vehicles_ = 0;
};

/// Streams trajectory.csv: one row per (time, vehicle) every `sample_every` s,
/// columns time_s,vehicle,position_m,speed_mps,acceleration_mps2,headway_m,relative_speed_mps
/// (the leader, vehicle 0, has empty headway and relative speed).
class TrajectoryCsvWriter : public Observer {
 public:
  TrajectoryCsvWriter(const std::filesystem::path& path, double sample_every);
  void start(const StepData& s) override;
  void step(const StepData& s) override;
  /// Commits the file (call after the run unless it was interrupted).
  void commit();
  std::size_t rows() const { return rows_; }

 private:
  void write_sample(const StepData& s, double t);
  AtomicFile file_;
  SampleClock clock_;
  std::size_t rows_ = 0;
  std::string buf_;
};

}  // namespace ccfm
