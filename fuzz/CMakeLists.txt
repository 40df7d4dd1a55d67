# libFuzzer on the scenario parser (clang only): configure with
#   -DCMAKE_CXX_COMPILER=clang++ -DCCFM_FUZZ=ON
add_executable(scenario_fuzz scenario_fuzz.cpp)
set_target_properties(scenario_fuzz PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
target_link_libraries(scenario_fuzz PRIVATE ccfm::ccfm)
target_link_options(scenario_fuzz PRIVATE -fsanitize=fuzzer)
