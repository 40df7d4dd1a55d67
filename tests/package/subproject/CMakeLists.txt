# ccfm as a subdirectory of another project (configured only, by
# tests/package/subproject.sh): its tests, benchmarks, Python package and
# explorer are off by default there, and ccfm::io is there to link.
cmake_minimum_required(VERSION 3.22)
project(ccfm_as_subproject LANGUAGES CXX)
set(CCFM_SOURCE "" CACHE PATH "The ccfm source tree")
add_subdirectory(${CCFM_SOURCE} ccfm)
add_executable(consumer ../consumer.cpp)
target_link_libraries(consumer PRIVATE ccfm::io)
foreach(option CCFM_BUILD_TESTS CCFM_BUILD_BENCH CCFM_BUILD_PYTHON CCFM_BUILD_EXPLORER)
  message(STATUS "subproject: ${option}=${${option}}")
endforeach()
