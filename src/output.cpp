#include "ccfm/output.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

#include "ccfm/error.hpp"

namespace ccfm {

namespace fs = std::filesystem;

AtomicFile::AtomicFile(fs::path target) : target_(std::move(target)) {
  // Built by appending: GCC 12 warns falsely (-Wrestrict, bug 105329) on "." + std::string.
  std::string name(1, '.');
  name.append(target_.filename().string()).append(".tmp.").append(std::to_string(::getpid()));
  tmp_ = target_.parent_path() / name;
  f_ = std::fopen(tmp_.c_str(), "wb");
  if (!f_) throw InputError(tmp_.string() + ": cannot create (" + std::strerror(errno) + ")");
}

AtomicFile::~AtomicFile() {
  if (f_) std::fclose(f_);
  if (!committed_) {
    std::error_code ec;
    fs::remove(tmp_, ec);
  }
}

void AtomicFile::write(const std::string& s) {
  if (std::fwrite(s.data(), 1, s.size(), f_) != s.size())
    throw InputError(tmp_.string() + ": write failed (" + std::strerror(errno) + ")");
}

void AtomicFile::commit() {
  if (committed_) return;
  const bool ok = std::fflush(f_) == 0 && ::fsync(fileno(f_)) == 0;
  const int closed = std::fclose(f_);
  f_ = nullptr;
  if (!ok || closed != 0) throw InputError(tmp_.string() + ": write failed (" + std::strerror(errno) + ")");
  std::error_code ec;
  fs::rename(tmp_, target_, ec);
  if (ec) throw InputError(target_.string() + ": cannot rename into place (" + ec.message() + ")");
  committed_ = true;
}

void write_file_atomically(const fs::path& path, const std::string& text) {
  AtomicFile f(path);
  f.write(text);
  f.commit();
}

void TrajectoryRecorder::record(const StepData& s, double t) {
  vehicles_ = s.vehicles;
  time.push_back(t);
  for (std::size_t i = 0; i < s.vehicles; ++i) {
    const StepData::Point p = s.at(i, t);
    position.push_back(p.x);
    speed.push_back(p.u);
    acceleration.push_back(p.a);
  }
}

void TrajectoryRecorder::start(const StepData& s) {
  clock_.start(s, [this](const StepData& st, double t) { record(st, t); });
}

void TrajectoryRecorder::step(const StepData& s) {
  clock_.step(s, [this](const StepData& st, double t) { record(st, t); });
}

TrajectoryCsvWriter::TrajectoryCsvWriter(const fs::path& path, double sample_every) : file_(path), clock_(sample_every) {
  file_.write("time_s,vehicle,position_m,speed_mps,acceleration_mps2,headway_m,relative_speed_mps\n");
}

void TrajectoryCsvWriter::write_sample(const StepData& s, double t) {
  auto out = std::back_inserter(buf_);
  StepData::Point lead = s.at(0, t);
  fmt::format_to(out, "{:.10g},0,{:.12g},{:.12g},{:.10g},,\n", t, lead.x, lead.u, lead.a);
  for (std::size_t i = 1; i < s.vehicles; ++i) {
    const StepData::Point p = s.at(i, t);
    fmt::format_to(out, "{:.10g},{},{:.12g},{:.12g},{:.10g},{:.12g},{:.10g}\n", t, i, p.x, p.u, p.a, lead.x - p.x,
                   lead.u - p.u);
    lead = p;
  }
  rows_ += s.vehicles;
  if (buf_.size() > (1u << 20)) {
    file_.write(buf_);
    buf_.clear();
  }
}

void TrajectoryCsvWriter::commit() {
  file_.write(buf_);
  buf_.clear();
  file_.commit();
}

void TrajectoryCsvWriter::start(const StepData& s) {
  clock_.start(s, [this](const StepData& st, double t) { write_sample(st, t); });
}

void TrajectoryCsvWriter::step(const StepData& s) {
  // Sample times k * every in (t0, t1], interpolated on the step's dense output.
  clock_.step(s, [this](const StepData& st, double t) { write_sample(st, t); });
  if (!buf_.empty() && buf_.size() > (1u << 16)) {
    file_.write(buf_);
    buf_.clear();
  }
}

}  // namespace ccfm
