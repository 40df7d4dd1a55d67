add_executable(ccfm_cli main.cpp common.cpp analyze.cpp design.cpp simulate.cpp hopf.cpp reproduce.cpp sweep.cpp
                        python_runner.cpp mpi_executor.cpp robust.cpp
                        calibrate.cpp)
set_target_properties(ccfm_cli PROPERTIES OUTPUT_NAME ccfm RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
target_link_libraries(ccfm_cli PRIVATE ccfm::ccfm CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt)
target_compile_options(ccfm_cli PRIVATE ${CCFM_WARNINGS})
# Open MPI for `mpirun ccfm sweep`; without it the binary still runs studies on threads.
find_package(MPI COMPONENTS CXX)
if(MPI_CXX_FOUND)
  target_link_libraries(ccfm_cli PRIVATE MPI::MPI_CXX)
  target_compile_definitions(ccfm_cli PRIVATE CCFM_HAVE_MPI)
endif()
install(TARGETS ccfm_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(CCFM_BUILD_PYTHON)
  # An installed ccfm finds the installed package relative to itself; a build-tree one, the build tree's.
  file(RELATIVE_PATH CCFM_PYTHON_FROM_BIN /prefix/${CMAKE_INSTALL_BINDIR} /prefix/${CCFM_PYTHON_INSTALL_DIR})
  target_compile_definitions(ccfm_cli PRIVATE CCFM_PYTHON_DIR="${CCFM_PYTHON_DIR}"
                                              CCFM_PYTHON_FROM_BIN="${CCFM_PYTHON_FROM_BIN}")
  add_dependencies(ccfm_cli _ccfm)
endif()
