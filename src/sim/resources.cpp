#include "ccfm/sim/resources.hpp"

#include <sys/statvfs.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <thread>

#include <fmt/format.h>

#include "ccfm/core/error.hpp"

namespace ccfm {

namespace {
std::string bytes(double b) {
  const char* unit[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB"};
  int k = 0;
  while (b >= 1024 && k < 5) b /= 1024, ++k;
  return fmt::format("{:.3g} {}", b, unit[k]);
}
}  // namespace

ResourceEstimate estimate_resources(const SimulationCase& s) {
  const SimulationSettings& sim = s.simulation;
  const double n1 = static_cast<double>(s.platoon.size()) + 1;
  ResourceEstimate e;
  e.steps = std::ceil(sim.duration / sim.step);
  e.vehicle_steps = e.steps * (n1 - 1);
  // Per step a fixed cost (delayed lookups, checks, observers) and a cost per
  // vehicle; Euler's per-vehicle rate is bench/ccfm_bench's 3e8 vehicle-steps/s,
  // RK4 about 3.7x and Dormand-Prince about 9x its cost per step.
  const double per_vehicle = sim.method == Method::Euler ? 3.3e-9 : sim.method == Method::Rk4 ? 1.2e-8 : 3e-8;
  e.seconds = e.steps * (2e-7 + per_vehicle * (n1 - 1));
  // Rows back to t - tau_max, five doubles per vehicle and row (x, u, a and two
  // interpolation columns) plus the time; the ring buffer may double on growth.
  const double rows = std::ceil(s.platoon.max_tau() / sim.step) + 4;
  e.history_bytes = 2.0 * rows * (n1 * 5 + 1) * 8.0;
  e.sample_rows = (std::floor(sim.duration / sim.sample_every) + 1) * n1;
  // NetCDF: five doubles a row before compression, an upper bound (about 0.15x of it is written).
  e.trajectory_bytes = (sim.output == TrajectoryFormat::NetCdf ? 40.0 : 90.0) * e.sample_rows;
  // Three doubles a row (position, speed, acceleration) reserved up front, and the time.
  e.recorded_bytes = 24.0 * e.sample_rows + 8.0 * (std::floor(sim.duration / sim.sample_every) + 2);
  return e;
}

void StudyEstimate::add_simulations(const ResourceEstimate& e, double count, bool recording) {
  if (!(count > 0)) return;
  runs += count;
  vehicle_steps += e.vehicle_steps * count;
  cpu_seconds += e.seconds * count;
  run_bytes = std::max(run_bytes, e.history_bytes);
  if (recording) kept_bytes += e.recorded_bytes * count;
}

double StudyEstimate::memory_bytes() const {
  return kept_bytes + run_bytes * std::min(std::max(runs, 0.0), static_cast<double>(workers));
}

StudyEstimate estimate_platoon_report(std::size_t followers) {
  StudyEstimate e;
  e.serial_seconds = 4e-5 * static_cast<double>(followers);
  e.kept_bytes = 9e3 * static_cast<double>(followers);
  return e;
}

unsigned study_workers(unsigned threads) {
  return threads ? threads : std::max(1u, std::thread::hardware_concurrency());
}

void check_study(const std::string& what, const StudyEstimate& e, const MachineLimits& lim, const std::string& shrink,
                 const std::string& force) {
  const std::string runs =
      e.runs > 0 ? fmt::format(" ({:.3g} simulations, {:.3g} vehicle-steps)", e.runs, e.vehicle_steps) : "";
  if (e.seconds() > lim.seconds)
    throw InputError(fmt::format(
        "{} would take about {:.2g} h on {} thread{}{}, more than the {:.2g} h allowed: {}; "
        "{} to run it anyway",
        what, e.seconds() / 3600, e.workers, e.workers == 1 ? "" : "s", runs, lim.seconds / 3600, shrink, force));
  if (e.memory_bytes() > lim.memory_bytes)
    throw InputError(fmt::format("{} needs about {} of memory{}, more than the {} available: {}; {} to run it anyway",
                                 what, bytes(e.memory_bytes()), runs, bytes(lim.memory_bytes), shrink, force));
  if (e.disk_bytes > lim.disk_bytes)
    throw InputError(
        fmt::format("{} would write about {}, more than the {} free where it goes: {}; {} to run it anyway", what,
                    bytes(e.disk_bytes), bytes(lim.disk_bytes), shrink, force));
}

std::size_t recorded_rows(double duration, double every) {
  const double rows = std::floor(duration / every) + 2;
  // Beyond what memory could hold the estimate refuses the run first; this only keeps the cast defined.
  constexpr std::size_t kCap = std::numeric_limits<std::size_t>::max() / 64;
  return rows < static_cast<double>(kCap) ? static_cast<std::size_t>(rows) : kCap;
}

void check_study(const std::string& what, const StudyEstimate& e, const std::string& shrink, const std::string& force) {
  check_study(what, e, {available_memory_bytes(), std::numeric_limits<double>::infinity()}, shrink, force);
}

double available_memory_bytes() {
  std::ifstream in("/proc/meminfo");
  // Line by line: some lines have no unit, so token triples would drift.
  for (std::string line; std::getline(in, line);)
    if (line.rfind("MemAvailable:", 0) == 0) return 0.5 * std::stod(line.substr(13)) * 1024.0;  // kB
  return 4.0 * 1024 * 1024 * 1024;
}

double free_disk_bytes(const std::string& dir) {
  // A folder not made yet: the file system of its nearest existing parent (the
  // check comes before anything is created, so that a refused run makes nothing).
  std::filesystem::path at = std::filesystem::absolute(dir);
  std::error_code ec;
  while (!std::filesystem::exists(at, ec) && at.has_parent_path() && at.parent_path() != at) at = at.parent_path();
  struct statvfs st {};
  if (::statvfs(at.c_str(), &st) != 0) return std::numeric_limits<double>::infinity();
  return static_cast<double>(st.f_bavail) * static_cast<double>(st.f_frsize);
}

void check_resources(const SimulationCase& s, const ResourceEstimate& e, const MachineLimits& lim, bool recording,
                     bool writing_trajectory) {
  const std::string size = fmt::format("{} follower{}, simulation.duration = {} s, simulation.step = {} s",
                                       s.platoon.size(), s.platoon.size() == 1 ? "" : "s",
                                       format_number(s.simulation.duration), format_number(s.simulation.step));
  const std::string force = "; pass --force to run it anyway";
  if (e.seconds > lim.seconds)
    throw InputError(
        fmt::format("the run would take about {:.2g} h ({:.3g} steps, {:.3g} vehicle-steps: {}), more "
                    "than the {:.2g} h allowed: shorten simulation.duration, lengthen simulation.step or "
                    "use fewer followers{}",
                    e.seconds / 3600, e.steps, e.vehicle_steps, size, lim.seconds / 3600, force));
  const double memory = e.history_bytes + (recording ? e.recorded_bytes : 0.0);
  if (memory > lim.memory_bytes)
    throw InputError(
        fmt::format("the run needs about {} of memory (the history back to the longest delay, {:.6g} s, "
                    "at simulation.step = {} s{}), more than the {} available: lengthen "
                    "simulation.step{}{}",
                    bytes(memory), s.platoon.max_tau(), format_number(s.simulation.step),
                    recording ? ", and the sampled trajectory" : "", bytes(lim.memory_bytes),
                    recording ? " or simulation.sample_every" : "", force));
  const bool netcdf = s.simulation.output == TrajectoryFormat::NetCdf;
  if (writing_trajectory && e.trajectory_bytes > lim.disk_bytes)
    throw InputError(
        fmt::format("{} would take {} {} ({:.3g} rows at simulation.sample_every = {} s), "
                    "more than the {} free where it goes: raise simulation.sample_every{}, or pass "
                    "--no-trajectory{}",
                    netcdf ? "trajectory.nc" : "trajectory.csv", netcdf ? "at most" : "about",
                    bytes(e.trajectory_bytes), e.sample_rows, format_number(s.simulation.sample_every),
                    bytes(lim.disk_bytes), netcdf ? "" : ", write --format netcdf (several times smaller)", force));
}

}  // namespace ccfm
