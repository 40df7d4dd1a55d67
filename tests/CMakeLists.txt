find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(ccfm_tests
  lambert_w_test.cpp
  spectrum_test.cpp
  parameter_sweep_test.cpp
  robust_test.cpp
  lag_analysis_test.cpp
  lag_boundary_test.cpp
  linear_test.cpp
  string_stability_test.cpp
  design_test.cpp
  leader_test.cpp
  scenario_test.cpp
  toml_halves_test.cpp
  simulate_test.cpp
  wavefront_test.cpp
  ensemble_test.cpp
  calibration_test.cpp
  observed_test.cpp
  output_format_test.cpp
  numeric/order_test.cpp
  numeric/lag_simulation_test.cpp
  baseline_checksum_test.cpp
  boundary_test.cpp
  boundary_simulation_test.cpp
  regression/reliability_test.cpp
  operating_range_test.cpp
  plausibility_test.cpp
  model_test.cpp
  history_test.cpp
  metrics_test.cpp
  report_test.cpp
  trajectory_netcdf_test.cpp
  linear/law_linearisation_test.cpp
)
target_link_libraries(ccfm_tests PRIVATE ccfm::ccfm GTest::gtest_main netCDF::netcdf)
target_compile_options(ccfm_tests PRIVATE ${CCFM_WARNINGS})
target_compile_definitions(ccfm_tests PRIVATE CCFM_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples"
                                              CCFM_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
                                              CCFM_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
# Labels: `ctest -L unit` runs in seconds; numeric (orders, simulation against the
# normal form), cli, python, package and golden are the slower or wider ones.
set(CCFM_NUMERIC_TESTS "Order.*:CalibrationNumeric.*:LagSimulation.*:LagAnalysis.*:LagBoundary.*:BoundarySimulation.*:Stability.BoundaryMatchesArgumentPrincipleCrossing")
gtest_discover_tests(ccfm_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "-${CCFM_NUMERIC_TESTS}" PROPERTIES LABELS unit)
gtest_discover_tests(ccfm_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "${CCFM_NUMERIC_TESTS}" PROPERTIES LABELS numeric)

add_subdirectory(cli)

# The CMake package, consumed as a downstream user would.
add_test(NAME package.find_package COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/run.sh ${PROJECT_BINARY_DIR})
set_tests_properties(package.find_package PROPERTIES PASS_REGULAR_EXPRESSION "critical vehicle 3" TIMEOUT 300
                     LABELS package)

# Every subcommand's machine output on the default and the examples against
# the committed goldens (behaviour unchanged by refactoring; see golden.py).
add_test(NAME golden.outputs COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/golden/golden.py
         $<TARGET_FILE:ccfm_cli> ${PROJECT_SOURCE_DIR})
set_tests_properties(golden.outputs PROPERTIES TIMEOUT 300 LABELS golden)
if(CCFM_BUILD_PYTHON)
  add_test(NAME package.installed_reproduce COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/installed_reproduce.sh
           ${PROJECT_BINARY_DIR})
  set_tests_properties(package.installed_reproduce PROPERTIES PASS_REGULAR_EXPRESSION "installed reproduce: ok"
                       TIMEOUT 600 LABELS package)
endif()
