# A downstream project: find_package(ccfm) and link ccfm::ccfm.
cmake_minimum_required(VERSION 3.22)
project(ccfm_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(ccfm REQUIRED)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE ccfm::ccfm)
