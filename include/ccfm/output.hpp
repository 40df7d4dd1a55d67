#pragma once
// Writers: files appear atomically (written under a temporary name, then
// renamed), so an interrupted run leaves either nothing or a whole file.
#include <cstdio>
#include <filesystem>
#include <string>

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
  double every_;
  std::size_t next_ = 0, rows_ = 0;
  std::string buf_;
};

}  // namespace ccfm
