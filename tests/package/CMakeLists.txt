# A downstream project: find_package(ccfm) and link ccfm::ccfm, or with
# -DCCFM_COMPONENTS="core;io" only the core and io libraries (which need neither
# NetCDF nor Ceres).
cmake_minimum_required(VERSION 3.22)
project(ccfm_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CCFM_COMPONENTS "" CACHE STRING "find_package(ccfm COMPONENTS ...)")
if(CCFM_COMPONENTS)
  find_package(ccfm REQUIRED COMPONENTS ${CCFM_COMPONENTS})
  set(ccfm_target ccfm::io)
else()
  find_package(ccfm REQUIRED)
  set(ccfm_target ccfm::ccfm)
endif()
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE ${ccfm_target})
