# Two executables from these sources (apps/ccfm/full_binary.hpp): ccfm-full
# with everything, and ccfm without NetCDF, Ceres and Open MPI, whose shared
# libraries dominated a short run's time; ccfm hands calibrate, NetCDF output
# and mpirun's runs to ccfm-full. The sources that do not differ are built once.
add_library(ccfm_cli_shared OBJECT common.cpp analyze.cpp design.cpp hopf.cpp orbits.cpp reproduce.cpp sweep.cpp python_runner.cpp
                                   robust.cpp full_binary.cpp)
target_link_libraries(ccfm_cli_shared PRIVATE ccfm::io CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt-header-only)
target_compile_options(ccfm_cli_shared PRIVATE ${CCFM_WARNINGS})
set_target_properties(ccfm_cli_shared PROPERTIES UNITY_BUILD ${CCFM_UNITY_BUILD})
file(RELATIVE_PATH CCFM_FULL_FROM_BIN /prefix/${CMAKE_INSTALL_BINDIR} /prefix/${CMAKE_INSTALL_LIBEXECDIR}/ccfm/ccfm-full)
file(RELATIVE_PATH CCFM_BIN_FROM_FULL /prefix/${CMAKE_INSTALL_LIBEXECDIR}/ccfm /prefix/${CMAKE_INSTALL_BINDIR})
target_compile_definitions(ccfm_cli_shared PRIVATE CCFM_FULL_FROM_BIN="${CCFM_FULL_FROM_BIN}"
                                                   CCFM_BIN_FROM_FULL="${CCFM_BIN_FROM_FULL}")

add_executable(ccfm_cli main.cpp simulate.cpp mpi_executor.cpp $<TARGET_OBJECTS:ccfm_cli_shared>)
set_target_properties(ccfm_cli PROPERTIES OUTPUT_NAME ccfm RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
target_compile_definitions(ccfm_cli PRIVATE CCFM_CLI_LIGHT)
# The C++ runtime is linked in (fmt is compiled in, header-only, everywhere), so
# that a run does not spend a millisecond relocating libstdc++ at each start.
target_link_options(ccfm_cli PRIVATE -Wl,--as-needed -static-libstdc++ -static-libgcc)

add_executable(ccfm_cli_full main.cpp simulate.cpp mpi_executor.cpp calibrate.cpp $<TARGET_OBJECTS:ccfm_cli_shared>)
set_target_properties(ccfm_cli_full PROPERTIES OUTPUT_NAME ccfm-full RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# Open MPI for `mpirun ccfm sweep`; without it the binary still runs studies on threads.
find_package(MPI COMPONENTS CXX)
if(MPI_CXX_FOUND)
  target_link_libraries(ccfm_cli_full PRIVATE MPI::MPI_CXX)
  target_compile_definitions(ccfm_cli_full PRIVATE CCFM_HAVE_MPI)
endif()
# ccfm links the core and io libraries only (no NetCDF, no Ceres); ccfm-full all of it.
target_link_libraries(ccfm_cli PRIVATE ccfm::io)
target_link_libraries(ccfm_cli_full PRIVATE ccfm::ccfm)
foreach(cli ccfm_cli ccfm_cli_full)
  target_link_libraries(${cli} PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt-header-only)
  target_compile_options(${cli} PRIVATE ${CCFM_WARNINGS})
endforeach()
# Either is built with the other: ccfm alone cannot calibrate.
add_dependencies(ccfm_cli ccfm_cli_full)
install(TARGETS ccfm_cli_full RUNTIME DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/ccfm)
install(TARGETS ccfm_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(CCFM_BUILD_PYTHON)
  # An installed ccfm finds the installed package relative to itself; a build-tree one, the build tree's.
  file(RELATIVE_PATH CCFM_PYTHON_FROM_BIN /prefix/${CMAKE_INSTALL_BINDIR} /prefix/${CCFM_PYTHON_INSTALL_DIR})
  target_compile_definitions(ccfm_cli_shared PRIVATE CCFM_PYTHON_DIR="${CCFM_PYTHON_DIR}"
                                                     CCFM_PYTHON_FROM_BIN="${CCFM_PYTHON_FROM_BIN}")
  add_dependencies(ccfm_cli _ccfm)
endif()
