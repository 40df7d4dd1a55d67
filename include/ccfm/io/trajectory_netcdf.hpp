#pragma once
// trajectory.nc: the sampled trajectory as NetCDF4 (HDF5), time x vehicle, for
// runs too large for long-format CSV. Opens with xarray (`ccfm.open_trajectory`).
#include <cstddef>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "ccfm/sim/output.hpp"

namespace ccfm {

/// Dimensions `time` (unlimited: a stopped run holds what was computed) and
/// `vehicle` (0 = the leader); coordinate variables `time` (s) and `vehicle`;
/// data variables `position` (m), `speed` (m s-1), `acceleration` (m s-2),
/// `headway` (m) and `relative_speed` (m s-1), each (time, vehicle) with `units`
/// and `long_name`, NaN (the fill value) for the leader's headway and relative
/// speed. Values keep the digits the CSV prints (12 significant for positions,
/// speeds and headways, 10 for accelerations and relative speeds: Granular
/// BitRound quantisation), then deflate (level 1) with shuffle, in chunks of
/// 256 samples x 64 vehicles so that one
/// vehicle's series and one instant's profile both read few chunks. `attributes`
/// become global attributes (the provenance); the run's status and stop event
/// are added when it ends. Written under a temporary name like every output.
class TrajectoryNetcdfWriter : public TrajectoryWriter {
 public:
  TrajectoryNetcdfWriter(const std::filesystem::path& path, double sample_every, std::size_t vehicles,
                         const std::vector<std::pair<std::string, std::string>>& attributes);
  ~TrajectoryNetcdfWriter() override;
  void start(const StepData& s) override;
  void step(const StepData& s) override;
  void finish(const StopEvent& e) override;
  void flush() override;
  AtomicFile& file() override { return file_; }

 private:
  void record(const StepData& s, double t);
  void write_block();
  void check(int status, const char* what) const;

  AtomicFile file_;
  std::size_t vehicles_, written_ = 0;
  int ncid_ = -1, time_var_ = -1, vars_[5] = {-1, -1, -1, -1, -1};
  std::vector<double> time_, data_[5];  // the samples not yet written, row-major block x vehicles
};

}  // namespace ccfm
