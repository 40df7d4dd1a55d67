# The library's sources by target, one list for the main build and the
# explorer's WebAssembly build (explorer/CMakeLists.txt). Paths are relative
# to src/; the folders are the layers (docs/architecture.md).
#   ccfm_core         the computations: core, numerics, model, linear, sim,
#                     nonlinear, studies (no file formats)
#   ccfm_io           scenario files, observed records, speed tables, reports
#   ccfm_netcdf       trajectory.nc (libnetcdf)
#   ccfm_calibration  fitting observed records (Ceres)
set(CCFM_CORE_SOURCES
  core/error.cpp
  core/parallel.cpp
  core/expression.cpp
  numerics/lambert_w.cpp
  numerics/spectrum.cpp
  numerics/normal_form.cpp
  model/platoon.cpp
  model/ring.cpp
  model/custom_law.cpp
  model/leader.cpp
  sim/equilibrium.cpp
  linear/delay_loop.cpp
  linear/linear.cpp
  linear/string_stability.cpp
  linear/design.cpp
  nonlinear/operating_range.cpp
  nonlinear/law_operating_range.cpp
  linear/law_analysis.cpp
  linear/law_critical.cpp
  linear/law_design.cpp
  linear/law_linearisation.cpp
  linear/ring_analysis.cpp
  sim/simulation_settings.cpp
  sim/history.cpp
  sim/simulate.cpp
  sim/resources.cpp
  sim/integrate.cpp
  sim/stepper_rk.cpp
  sim/stepper_ring.cpp
  sim/wavefront/engine.cpp
  sim/wavefront/plan.cpp
  sim/wavefront/kernels.cpp
  sim/wavefront/pipeline.cpp
  sim/stepper_euler.cpp
  sim/metrics.cpp
  sim/ring_metrics.cpp
  sim/plausibility.cpp
  sim/output.cpp
  nonlinear/boundary.cpp
  nonlinear/law_boundary.cpp
  nonlinear/ring_boundary.cpp
  nonlinear/ring_system.cpp
  nonlinear/periodic_orbit.cpp
  nonlinear/orbits.cpp
  nonlinear/sweep.cpp
  studies/uncertainty.cpp
  studies/robust.cpp
  studies/robust_sampled.cpp
  studies/parameter_sweep.cpp
  studies/ensemble.cpp
  studies/replay.cpp
  studies/law_replay.cpp
  studies/observed_pair.cpp
)
set(CCFM_IO_SOURCES
  io/scenario.cpp
  io/scenario_edits.cpp
  io/toml_halves.cpp
  io/toml_defuse.cpp
  io/input_file.cpp
  io/scenario_writer.cpp
  io/scenario_apply.cpp
  io/scenario_uncertain.cpp
  io/speed_table.cpp
  io/observed.cpp
  io/report.cpp
  io/orbits_report.cpp
)
set(CCFM_NETCDF_SOURCES io/trajectory_netcdf.cpp)
set(CCFM_CALIBRATION_SOURCES studies/calibration.cpp studies/calibration_fit.cpp studies/law_calibration.cpp
    io/calibration_report.cpp)
