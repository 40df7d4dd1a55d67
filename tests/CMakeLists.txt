find_package(GTest REQUIRED)
include(GoogleTest)

# A test's label is its folder: tests/numeric/ holds the slow numerical ones
# (orders, statistics of fits, simulations against the normal form, root counts),
# every other GoogleTest file is a unit test (`ctest -L unit` runs in seconds).
# Each label is one executable, so a new file lands where its folder says.
file(GLOB CCFM_NUMERIC_TEST_SOURCES CONFIGURE_DEPENDS numeric/*_test.cpp)
file(GLOB_RECURSE CCFM_UNIT_TEST_SOURCES CONFIGURE_DEPENDS *_test.cpp)
list(FILTER CCFM_UNIT_TEST_SOURCES EXCLUDE REGEX "/tests/(numeric|cli|package|golden)/")
foreach(label unit numeric)
  string(TOUPPER ${label} upper)
  set(target ccfm_${label}_tests)
  add_executable(${target} ${CCFM_${upper}_TEST_SOURCES})
  # Private headers of the library (a few tests reach them) are named from src/.
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(${target} PRIVATE ccfm::ccfm GTest::gtest_main netCDF::netcdf)
  target_compile_options(${target} PRIVATE ${CCFM_WARNINGS})
  # The tests' own code compiled at -O1: the library they exercise keeps the
  # build's optimisation, and the tests' checks take little time of their own.
  target_compile_options(${target} PRIVATE $<$<CONFIG:Release>:-O1>)
  # Under clang every test file parses GoogleTest and most the scenario and
  # report headers (nlohmann/json, Eigen through the analyses): parsed once per
  # target (CI's sanitized tests: 131 s -> 99 s; under g++ no faster, 126 s against 122 s).
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    target_precompile_headers(${target} PRIVATE <gtest/gtest.h> <cmath> <numbers> <random> <string> <vector>
                              <nlohmann/json.hpp> <Eigen/Dense> <ccfm/io/scenario.hpp> <ccfm/linear/linear.hpp>)
  endif()
  target_compile_definitions(${target} PRIVATE CCFM_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples"
                                               CCFM_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
                                               CCFM_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${label})
endforeach()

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
# Every include of the library points down the layers (docs/architecture.md).
add_test(NAME layers.includes COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_layers.py
         ${PROJECT_SOURCE_DIR})
set_tests_properties(layers.includes PROPERTIES LABELS unit)

# ccfm as another project's subdirectory: configured only (seconds), its own extras off.
add_test(NAME package.subproject COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/subproject.sh)
set_tests_properties(package.subproject PROPERTIES LABELS package TIMEOUT 120
                     PASS_REGULAR_EXPRESSION "TESTS=OFF.*BENCH=OFF.*PYTHON=OFF.*EXPLORER=OFF")
if(CCFM_BUILD_PYTHON)
  add_test(NAME package.installed_reproduce COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/installed_reproduce.sh
           ${PROJECT_BINARY_DIR})
  set_tests_properties(package.installed_reproduce PROPERTIES PASS_REGULAR_EXPRESSION "installed reproduce: ok"
                       TIMEOUT 600 LABELS package)
endif()

# The documentation: the site's build (warnings as errors, its command outputs
# run, its tutorials executed: cmake/docs.cmake), and what that build cannot
# see (the README's length and links, a page per subcommand).
add_test(NAME docs.readme COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_docs.py
         ${PROJECT_SOURCE_DIR} $<TARGET_FILE:ccfm_cli>)
set_tests_properties(docs.readme PROPERTIES LABELS docs)
if(TARGET docs)
  add_test(NAME docs.site COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target docs)
  set_tests_properties(docs.site PROPERTIES LABELS docs TIMEOUT 900)
endif()
