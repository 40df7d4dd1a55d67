// trajectory.nc read back with the NetCDF library itself: the values are the
// samples the in-memory recorder saw, to the digits the CSV keeps; units,
// provenance and the stop event are attributes; an interrupted run leaves no file.
#include "ccfm/io/trajectory_netcdf.hpp"

#include <gtest/gtest.h>
#include <netcdf.h>

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <string>

#include "ccfm/core/error.hpp"
#include "ccfm/io/scenario.hpp"
#include "ccfm/sim/resources.hpp"

using namespace ccfm;
namespace fs = std::filesystem;

namespace {
fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("ccfm_nc_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string text_att(int nc, int var, const char* name) {
  size_t len = 0;
  if (nc_inq_attlen(nc, var, name, &len) != NC_NOERR) return "<missing>";
  std::string s(len, '\0');
  nc_get_att_text(nc, var, name, s.data());
  return s;
}

// Runs `s`, writing trajectory.nc and recording the same samples in memory.
SimulationResult run(const Scenario& s, const fs::path& path, TrajectoryRecorder& rec) {
  TrajectoryNetcdfWriter nc(path, s.simulation.sample_every, s.platoon.size() + 1,
                            {{"scenario", to_toml(s)}, {"ccfm_version", "test"}});
  ObserverList both({&nc, &rec});
  const SimulationResult r = simulate(s, both);
  nc.commit();
  return r;
}
}  // namespace

TEST(TrajectoryNetcdf, ValuesUnitsAndProvenanceReadBack) {
  const fs::path dir = scratch("values");
  const Scenario s = default_scenario({{"simulation.duration", "30"}, {"simulation.sample_every", "0.05"}});
  TrajectoryRecorder rec(s.simulation.sample_every);
  run(s, dir / "trajectory.nc", rec);
  int nc = -1;
  ASSERT_EQ(nc_open((dir / "trajectory.nc").c_str(), NC_NOWRITE, &nc), NC_NOERR);
  int time_dim, vehicle_dim;
  size_t nt = 0, nv = 0;
  ASSERT_EQ(nc_inq_dimid(nc, "time", &time_dim), NC_NOERR);
  ASSERT_EQ(nc_inq_dimid(nc, "vehicle", &vehicle_dim), NC_NOERR);
  nc_inq_dimlen(nc, time_dim, &nt);
  nc_inq_dimlen(nc, vehicle_dim, &nv);
  ASSERT_EQ(nt, rec.time.size());
  ASSERT_EQ(nv, rec.vehicles());
  // Kept to the CSV's significant digits (12 for positions and speeds, 10 for
  // accelerations), so within 10^(1 - digits) of each value.
  struct Var {
    const char* name;
    const std::vector<double>* want;
    int digits;
  };
  for (const Var& v :
       {Var{"position", &rec.position, 12}, Var{"speed", &rec.speed, 12}, Var{"acceleration", &rec.acceleration, 10}}) {
    int var;
    ASSERT_EQ(nc_inq_varid(nc, v.name, &var), NC_NOERR) << v.name;
    std::vector<double> got(nt * nv);
    ASSERT_EQ(nc_get_var_double(nc, var, got.data()), NC_NOERR);
    double worst = 0;
    for (std::size_t j = 0; j < got.size(); ++j)
      worst = std::max(worst, std::abs(got[j] - (*v.want)[j]) / std::max(std::abs((*v.want)[j]), 1e-300));
    EXPECT_LE(worst, std::pow(10.0, 1 - v.digits)) << v.name;
    EXPECT_GT(worst, 0.0) << v.name << ": quantised, so not bit for bit";
    EXPECT_NE(text_att(nc, var, "units"), "<missing>") << v.name;
  }
  // Headway of vehicle 3 = x_2 - x_3, the leader's NaN.
  int hv;
  ASSERT_EQ(nc_inq_varid(nc, "headway", &hv), NC_NOERR);
  std::vector<double> h(nt * nv);
  nc_get_var_double(nc, hv, h.data());
  EXPECT_TRUE(std::isnan(h[0]));
  const std::size_t k = nt / 2;
  const double hw = rec.position[k * nv + 2] - rec.position[k * nv + 3];
  EXPECT_NEAR(h[k * nv + 3], hw, 1e-11 * hw);
  EXPECT_EQ(text_att(nc, hv, "units"), "m");
  EXPECT_EQ(text_att(nc, NC_GLOBAL, "scenario"), to_toml(s));
  EXPECT_EQ(text_att(nc, NC_GLOBAL, "status"), "completed");
  EXPECT_EQ(text_att(nc, NC_GLOBAL, "stop_message"), "<missing>");
  nc_close(nc);
  fs::remove_all(dir);
}

TEST(TrajectoryNetcdf, AStoppedRunHoldsWhatWasComputedAndSaysWhy) {
  const fs::path dir = scratch("stopped");
  const Scenario s = load_scenario(fs::path(CCFM_TEST_DATA_DIR) / "collision.toml");
  TrajectoryRecorder rec(s.simulation.sample_every);
  const SimulationResult r = run(s, dir / "trajectory.nc", rec);
  ASSERT_EQ(r.stop.cause, StopCause::Collision);
  int nc = -1;
  ASSERT_EQ(nc_open((dir / "trajectory.nc").c_str(), NC_NOWRITE, &nc), NC_NOERR);
  int time_dim;
  size_t nt = 0;
  nc_inq_dimid(nc, "time", &time_dim);
  nc_inq_dimlen(nc, time_dim, &nt);
  EXPECT_EQ(nt, rec.time.size());
  EXPECT_LT(rec.time.back(), s.simulation.duration);
  EXPECT_EQ(text_att(nc, NC_GLOBAL, "status"), "collision");
  EXPECT_EQ(text_att(nc, NC_GLOBAL, "stop_message"), r.stop.message);
  double t = 0;
  EXPECT_EQ(nc_get_att_double(nc, NC_GLOBAL, "stop_time_s", &t), NC_NOERR);
  EXPECT_DOUBLE_EQ(t, r.stop.time);
  nc_close(nc);
  fs::remove_all(dir);
}

TEST(TrajectoryNetcdf, AnInterruptedRunLeavesNoFile) {
  const fs::path dir = scratch("interrupted");
  std::atomic<bool> cancel{false};
  struct CancelAt : Observer {
    std::atomic<bool>* c;
    void step(const StepData& s) override {
      if (s.t1 > 50) *c = true;
    }
  } stopper;
  stopper.c = &cancel;
  {
    TrajectoryNetcdfWriter nc(dir / "trajectory.nc", 0.1, 5, {});
    ObserverList both({&nc, &stopper});
    const SimulationResult r = simulate(default_scenario(), both, &cancel);
    EXPECT_EQ(r.stop.cause, StopCause::Interrupted);
  }  // never committed
  EXPECT_TRUE(fs::is_empty(dir));
  fs::remove_all(dir);
}

TEST(TrajectoryNetcdf, TheDiskEstimateIsAnUpperBoundAndNamesTheFile) {
  const fs::path dir = scratch("estimate");
  const Scenario s = default_scenario({{"simulation.duration", "100"}, {"simulation.output", "netcdf"}});
  TrajectoryRecorder rec(s.simulation.sample_every);
  run(s, dir / "trajectory.nc", rec);
  const ResourceEstimate e = estimate_resources(s);
  const double actual = static_cast<double>(fs::file_size(dir / "trajectory.nc"));
  EXPECT_GE(e.trajectory_bytes, actual);
  EXPECT_LT(e.trajectory_bytes, 40.0 * actual);  // a bound, not a wild one
  try {
    check_resources(s, e, {1e12, 0.5 * e.trajectory_bytes}, false, true);
    FAIL();
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("trajectory.nc would take at most"), std::string::npos) << err.what();
  }
  fs::remove_all(dir);
}
