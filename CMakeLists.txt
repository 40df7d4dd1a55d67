cmake_minimum_required(VERSION 3.22)
project(ccfm VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Classical car-following model with reaction delays: analysis and simulation")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# As another project's subdirectory (add_subdirectory, FetchContent) ccfm builds
# its libraries and CLI only: the tests, benchmarks, Python package and explorer
# default to ON only when ccfm is the top-level project.
option(CCFM_BUILD_TESTS "Build the tests" ${PROJECT_IS_TOP_LEVEL})
option(CCFM_BUILD_BENCH "Build the benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(CCFM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CCFM_FUZZ "Build the libFuzzer target (needs clang)" OFF)
option(CCFM_BUILD_PYTHON "Build the Python package (pybind11)" ${PROJECT_IS_TOP_LEVEL})

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)
find_package(netCDF REQUIRED)  # trajectory.nc (libnetcdf-dev)
find_package(Ceres 2.1 REQUIRED)  # calibration's bounded least squares (libceres-dev)

set(CCFM_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(CCFM_FUZZ)
  # Coverage instrumentation everywhere; only the fuzz target links the fuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(CCFM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

configure_file(cmake/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/ccfm/version.hpp @ONLY)
# The embedded default scenario is examples/paper_platoon.toml itself (one copy).
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/examples/paper_platoon.toml CCFM_DEFAULT_SCENARIO)
configure_file(cmake/default_scenario.inc.in ${CMAKE_CURRENT_BINARY_DIR}/generated/default_scenario.inc @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS examples/paper_platoon.toml)

# Four libraries and an umbrella (src/sources.cmake): ccfm::core computes,
# ccfm::io reads and writes files (scenarios, records, reports); neither needs
# NetCDF or Ceres, which ccfm::netcdf and ccfm::calibration add; ccfm::ccfm is
# all four. The source folders are the layers (docs/architecture.md).
include(src/sources.cmake)
foreach(part CORE IO NETCDF CALIBRATION)
  list(TRANSFORM CCFM_${part}_SOURCES PREPEND src/)
endforeach()
add_library(ccfm_core ${CCFM_CORE_SOURCES})
add_library(ccfm_io ${CCFM_IO_SOURCES})
add_library(ccfm_netcdf ${CCFM_NETCDF_SOURCES})
add_library(ccfm_calibration ${CCFM_CALIBRATION_SOURCES})
target_include_directories(ccfm_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(ccfm_core PUBLIC Eigen3::Eigen Threads::Threads nlohmann_json::nlohmann_json
                                PRIVATE fmt::fmt-header-only)
# toml++ is used header-only (see src/io/toml.hpp); the package only provides its headers.
target_link_libraries(ccfm_io PUBLIC ccfm_core PRIVATE fmt::fmt-header-only)
target_link_libraries(ccfm_netcdf PUBLIC ccfm_io PRIVATE netCDF::netcdf)
target_link_libraries(ccfm_calibration PUBLIC ccfm_io PRIVATE fmt::fmt-header-only Ceres::ceres)
foreach(lib core io netcdf calibration)
  # The library's private headers are named from src/ by their layer ("sim/integrate.hpp").
  target_include_directories(ccfm_${lib} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_compile_options(ccfm_${lib} PRIVATE ${CCFM_WARNINGS})
  set_target_properties(ccfm_${lib} PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME ${lib})
  add_library(ccfm::${lib} ALIAS ccfm_${lib})
endforeach()
# The wavefront engine's loops vectorise a comparison (the clamp in
# tanh_vectorisable, core/vector_math.hpp) only where comparisons may be assumed
# not to trap (no value changes: ccfm never enables floating-point traps). Its
# AVX-512 copies (target_clones) must not contract a * b + c into an FMA, which
# rounds once instead of twice: the copies and the row-by-row steppers then
# give the same bits.
set(CCFM_WAVEFRONT_SOURCES ${CCFM_CORE_SOURCES})
list(FILTER CCFM_WAVEFRONT_SOURCES INCLUDE REGEX "^src/sim/wavefront/")
set_source_files_properties(${CCFM_WAVEFRONT_SOURCES} PROPERTIES COMPILE_OPTIONS "-fno-trapping-math;-ffp-contract=off")
# A unity build (several sources compiled as one) parses the heavy headers
# (Eigen, nlohmann/json, fmt, Ceres) once per batch instead of once per file:
# for the sanitized CI build. Off by default: the release build's objects stay
# one per file, as measured and benchmarked. The wavefront engine's sources
# keep their own options, so they stay out.
option(CCFM_UNITY_BUILD "Compile the libraries as unity builds (faster to build)" OFF)
if(CCFM_UNITY_BUILD)
  set_target_properties(ccfm_core ccfm_io ccfm_netcdf ccfm_calibration PROPERTIES UNITY_BUILD ON)
  set_source_files_properties(${CCFM_WAVEFRONT_SOURCES} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
endif()
add_library(ccfm INTERFACE)
target_link_libraries(ccfm INTERFACE ccfm_core ccfm_io ccfm_netcdf ccfm_calibration)
add_library(ccfm::ccfm ALIAS ccfm)

if(CCFM_BUILD_TESTS)
  enable_testing()
endif()
if(CCFM_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# The explorer (explorer/index.html and its WebAssembly core), into the Python
# package, which `ccfm reproduce` copies into results/. Built by Debian's
# emscripten as its own CMake project; its tools run on node and find Debian's
# node modules (acorn) through NODE_PATH.
option(CCFM_BUILD_EXPLORER "Build the explorer page (needs emscripten)" ${PROJECT_IS_TOP_LEVEL})
if(CCFM_BUILD_EXPLORER AND CCFM_BUILD_PYTHON)
  find_program(CCFM_EMCMAKE emcmake)
  find_path(CCFM_NODE_MODULES acorn PATHS /usr/share/nodejs /usr/lib/nodejs NO_DEFAULT_PATH)
  if(CCFM_EMCMAKE AND CCFM_NODE_MODULES)
    include(ExternalProject)
    set(node_env ${CMAKE_COMMAND} -E env NODE_PATH=${CCFM_NODE_MODULES})
    ExternalProject_Add(ccfm_explorer
      SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/explorer
      BINARY_DIR ${CMAKE_BINARY_DIR}/explorer-build
      CONFIGURE_COMMAND ${node_env} ${CCFM_EMCMAKE} ${CMAKE_COMMAND} -S <SOURCE_DIR> -B <BINARY_DIR>
                        -DCMAKE_BUILD_TYPE=Release -DCCFM_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
                        -DCCFM_GENERATED_DIR=${CMAKE_CURRENT_BINARY_DIR}/generated
                        -DCCFM_EXPLORER_OUT=${CCFM_PYTHON_DIR}/ccfm/explorer
      BUILD_COMMAND ${node_env} ${CMAKE_COMMAND} --build <BINARY_DIR> --parallel 2
      INSTALL_COMMAND ""
      BUILD_ALWAYS ON)
    install(DIRECTORY ${CCFM_PYTHON_DIR}/ccfm/explorer DESTINATION ${CCFM_PYTHON_INSTALL_DIR}/ccfm OPTIONAL)
  else()
    message(STATUS "explorer: not built (emscripten or Debian's node modules missing; scripts/setup.sh installs them)")
  endif()
endif()
add_subdirectory(apps/ccfm)

# The documentation site (cmake/docs.cmake): `cmake --build build --target docs`.
option(CCFM_BUILD_DOCS "Build the documentation site (Sphinx, Doxygen; executes the tutorials)" OFF)
if(CCFM_BUILD_DOCS AND CCFM_BUILD_PYTHON)
  include(cmake/docs.cmake)
endif()

if(CCFM_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(CCFM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(CCFM_FUZZ)
  add_subdirectory(fuzz)
endif()

# The CMake package: find_package(ccfm) then link ccfm::ccfm.
install(TARGETS ccfm ccfm_core ccfm_io ccfm_netcdf ccfm_calibration EXPORT ccfmTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ccfm DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/generated/ccfm/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ccfm)
install(EXPORT ccfmTargets NAMESPACE ccfm:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ccfm)
configure_package_config_file(cmake/ccfmConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/ccfmConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ccfm)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/ccfmConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/ccfmConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/ccfmConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ccfm)
