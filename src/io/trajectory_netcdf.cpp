#include "ccfm/io/trajectory_netcdf.hpp"

#include <netcdf.h>

#include <limits>

#include "ccfm/core/error.hpp"

namespace ccfm {

namespace {
constexpr std::size_t kBlock = 256;        // samples per write and per chunk along time
constexpr std::size_t kVehicleChunk = 64;  // vehicles per chunk
constexpr int kDeflateLevel = 1;           // zlib: most of the gain, little of the cost
struct VarSpec {
  const char* name;
  const char* units;
  const char* long_name;
  int digits;
};
constexpr VarSpec kVars[5] = {
    {"position", "m", "position along the road (the leader at 0 m at t = 0)", 12},
    {"speed", "m s-1", "speed", 12},
    {"acceleration", "m s-2", "acceleration", 10},
    {"headway", "m", "spacing to the vehicle ahead (NaN for the leader)", 12},
    {"relative_speed", "m s-1", "speed of the vehicle ahead minus own speed (NaN for the leader)", 10},
};
}  // namespace

void TrajectoryNetcdfWriter::check(int status, const char* what) const {
  if (status != NC_NOERR)
    throw InputError(file_.target().string() + ": NetCDF " + what + " failed (" + nc_strerror(status) + ")");
}

TrajectoryNetcdfWriter::TrajectoryNetcdfWriter(const std::filesystem::path& path, double sample_every,
                                               std::size_t vehicles,
                                               const std::vector<std::pair<std::string, std::string>>& attributes)
    : TrajectoryWriter(sample_every), file_(path, /*external=*/true), vehicles_(vehicles) {
  check(nc_create(file_.temporary().c_str(), NC_NETCDF4 | NC_CLOBBER, &ncid_), "create");
  int dims[2];
  check(nc_def_dim(ncid_, "time", NC_UNLIMITED, &dims[0]), "def_dim");
  check(nc_def_dim(ncid_, "vehicle", vehicles_, &dims[1]), "def_dim");
  check(nc_def_var(ncid_, "time", NC_DOUBLE, 1, &dims[0], &time_var_), "def_var");
  const size_t time_chunk = kBlock;
  check(nc_def_var_chunking(ncid_, time_var_, NC_CHUNKED, &time_chunk), "def_var_chunking");
  check(nc_put_att_text(ncid_, time_var_, "units", 1, "s"), "put_att");
  check(nc_put_att_text(ncid_, time_var_, "long_name", 24, "time since the run start"), "put_att");
  int vehicle_var;
  check(nc_def_var(ncid_, "vehicle", NC_INT, 1, &dims[1], &vehicle_var), "def_var");
  const std::string vlong = "vehicle index (0 = the leader)";
  check(nc_put_att_text(ncid_, vehicle_var, "long_name", vlong.size(), vlong.c_str()), "put_att");
  const size_t chunks[2] = {kBlock, std::min(kVehicleChunk, vehicles_)};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int k = 0; k < 5; ++k) {
    check(nc_def_var(ncid_, kVars[k].name, NC_DOUBLE, 2, dims, &vars_[k]), "def_var");
    check(nc_def_var_chunking(ncid_, vars_[k], NC_CHUNKED, chunks), "def_var_chunking");
    check(nc_def_var_quantize(ncid_, vars_[k], NC_QUANTIZE_GRANULARBR, kVars[k].digits), "def_var_quantize");
    check(nc_def_var_deflate(ncid_, vars_[k], 1, 1, kDeflateLevel), "def_var_deflate");
    check(nc_def_var_fill(ncid_, vars_[k], 0, &nan), "def_var_fill");
    check(nc_put_att_text(ncid_, vars_[k], "units", std::string(kVars[k].units).size(), kVars[k].units), "put_att");
    check(nc_put_att_text(ncid_, vars_[k], "long_name", std::string(kVars[k].long_name).size(), kVars[k].long_name),
          "put_att");
  }
  for (const auto& [key, value] : attributes)
    check(nc_put_att_text(ncid_, NC_GLOBAL, key.c_str(), value.size(), value.c_str()), "put_att");
  check(nc_enddef(ncid_), "enddef");
  std::vector<int> index(vehicles_);
  for (std::size_t i = 0; i < vehicles_; ++i) index[i] = static_cast<int>(i);
  check(nc_put_var_int(ncid_, vehicle_var, index.data()), "put_var");
  for (auto& d : data_) d.reserve(kBlock * vehicles_);
}

TrajectoryNetcdfWriter::~TrajectoryNetcdfWriter() {
  if (ncid_ >= 0) nc_close(ncid_);  // an unfinished run: the AtomicFile then removes the file
}

void TrajectoryNetcdfWriter::record(const StepData& s, double t) {
  time_.push_back(t);
  StepData::Point ahead{};
  for (std::size_t i = 0; i < vehicles_; ++i) {
    const StepData::Point p = s.at(i, t);
    data_[0].push_back(p.x);
    data_[1].push_back(p.u);
    data_[2].push_back(p.a);
    if (i > 0) {  // the leader's column stays the fill value, NaN: it has no vehicle ahead
      data_[3].push_back(ahead.x - p.x);
      data_[4].push_back(ahead.u - p.u);
    }
    ahead = p;
  }
  if (time_.size() == kBlock) write_block();
}

void TrajectoryNetcdfWriter::write_block() {
  if (time_.empty()) return;
  const size_t start[2] = {written_, 0}, count[2] = {time_.size(), vehicles_};
  const size_t start_f[2] = {written_, 1}, count_f[2] = {time_.size(), vehicles_ - 1};  // followers only
  check(nc_put_vara_double(ncid_, time_var_, start, count, time_.data()), "put_vara");
  for (int k = 0; k < 5; ++k)
    check(k < 3 ? nc_put_vara_double(ncid_, vars_[k], start, count, data_[k].data())
                : nc_put_vara_double(ncid_, vars_[k], start_f, count_f, data_[k].data()),
          "put_vara");
  written_ += time_.size();
  time_.clear();
  for (auto& d : data_) d.clear();
}

void TrajectoryNetcdfWriter::start(const StepData& s) {
  clock_.start(s, [this](const StepData& st, double t) { record(st, t); });
  sync_plan();
}

void TrajectoryNetcdfWriter::step(const StepData& s) {
  clock_.step(s, [this](const StepData& st, double t) { record(st, t); });
}

void TrajectoryNetcdfWriter::finish(const StopEvent& e) {
  if (ncid_ < 0) return;
  write_block();
  // The run's outcome beside the provenance: a stopped run is never mistaken for traffic.
  check(nc_redef(ncid_), "redef");
  const std::string status = to_string(e.cause);
  check(nc_put_att_text(ncid_, NC_GLOBAL, "status", status.size(), status.c_str()), "put_att");
  if (e.cause != StopCause::Completed) {
    check(nc_put_att_double(ncid_, NC_GLOBAL, "stop_time_s", NC_DOUBLE, 1, &e.time), "put_att");
    const int vehicle = static_cast<int>(e.vehicle);
    check(nc_put_att_int(ncid_, NC_GLOBAL, "stop_vehicle", NC_INT, 1, &vehicle), "put_att");
    check(nc_put_att_text(ncid_, NC_GLOBAL, "stop_message", e.message.size(), e.message.c_str()), "put_att");
  }
  check(nc_enddef(ncid_), "enddef");
}

void TrajectoryNetcdfWriter::flush() {
  if (ncid_ < 0) return;
  write_block();
  const int id = ncid_;
  ncid_ = -1;
  check(nc_close(id), "close");
}

}  // namespace ccfm
