# The explorer's WebAssembly core, built with Debian's emscripten (em++) as an
# external project of the main build (its own toolchain): ccfm's sources but
# the parts a page cannot use (NetCDF files, Ceres' calibration).
cmake_minimum_required(VERSION 3.22)
project(ccfm_explorer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CCFM_SOURCE_DIR "" CACHE PATH "The ccfm source tree")
set(CCFM_GENERATED_DIR "" CACHE PATH "The main build's generated headers (version, default scenario)")
set(CCFM_EXPLORER_OUT "" CACHE PATH "Where ccfm_core.js and index.html go")
# Header-only libraries from /usr/include, without the rest of /usr/include
# (glibc's headers must not shadow emscripten's).
set(inc ${CMAKE_BINARY_DIR}/host_headers)
file(MAKE_DIRECTORY ${inc})
foreach(dir nlohmann fmt toml++ eigen3)
  if(NOT EXISTS ${inc}/${dir})
    file(CREATE_LINK /usr/include/${dir} ${inc}/${dir} SYMBOLIC)
  endif()
endforeach()
# The library's core and io targets, from the lists the main build uses (no
# NetCDF, no Ceres: a page writes no trajectory.nc and fits nothing), compiled by em++.
include(${CCFM_SOURCE_DIR}/src/sources.cmake)
set(lib_sources ${CCFM_CORE_SOURCES} ${CCFM_IO_SOURCES})
list(TRANSFORM lib_sources PREPEND ${CCFM_SOURCE_DIR}/src/)
add_library(ccfm_lib STATIC ${lib_sources})
# One compilation per batch of sources instead of per file: em++ parses the
# heavy headers (Eigen, nlohmann/json, fmt) once per batch (76 s to build
# instead of 124 s on two cores). The page's numbers are the same code's.
set_target_properties(ccfm_lib PROPERTIES UNITY_BUILD ON)
target_include_directories(ccfm_lib PUBLIC ${CCFM_SOURCE_DIR}/include ${CCFM_GENERATED_DIR}
                           PRIVATE ${CCFM_SOURCE_DIR}/src)
target_include_directories(ccfm_lib SYSTEM PUBLIC ${inc} ${inc}/eigen3)
target_compile_definitions(ccfm_lib PUBLIC FMT_HEADER_ONLY)
target_compile_options(ccfm_lib PRIVATE -O2 -fexceptions)
add_executable(ccfm_core ${CCFM_SOURCE_DIR}/explorer/core.cpp)
target_link_libraries(ccfm_core PRIVATE ccfm_lib)
target_compile_options(ccfm_core PRIVATE -O2 -fexceptions)
target_link_options(ccfm_core PRIVATE -O2 -fexceptions -lembind -sSINGLE_FILE=1 -sMODULARIZE=1
                    -sEXPORT_NAME=createCcfmCore -sALLOW_MEMORY_GROWTH=1 -sENVIRONMENT=web,node)
set_target_properties(ccfm_core PROPERTIES SUFFIX ".js" RUNTIME_OUTPUT_DIRECTORY ${CCFM_EXPLORER_OUT})
# The page is copied whenever it changes, not only when the core relinks (an
# edit of index.html alone once left the old page in place).
add_custom_command(OUTPUT ${CCFM_EXPLORER_OUT}/index.html
                   COMMAND ${CMAKE_COMMAND} -E copy ${CCFM_SOURCE_DIR}/explorer/index.html ${CCFM_EXPLORER_OUT}/index.html
                   DEPENDS ${CCFM_SOURCE_DIR}/explorer/index.html)
add_custom_target(explorer_page ALL DEPENDS ${CCFM_EXPLORER_OUT}/index.html)
