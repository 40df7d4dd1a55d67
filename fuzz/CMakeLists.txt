# libFuzzer targets (clang only): configure with
#   -DCMAKE_CXX_COMPILER=clang++ -DCCFM_FUZZ=ON
# scenario_fuzz: TOML scenarios; speed_table_fuzz: the leader's CSV table reader;
# override_fuzz: --set strings.
foreach(target scenario_fuzz speed_table_fuzz override_fuzz)
  add_executable(${target} ${target}.cpp)
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  target_link_libraries(${target} PRIVATE ccfm::ccfm)
  target_compile_options(${target} PRIVATE ${CCFM_WARNINGS})
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
