# Benchmarks (not tests): `ccfm_bench` mirrors ../shared/baselines/ccfm_euler.py on
# exactly its platoon; `ccfm_microbench` (Google Benchmark) times the analyses.
add_executable(ccfm_bench ccfm_bench.cpp)
target_link_libraries(ccfm_bench PRIVATE ccfm::ccfm)
target_compile_options(ccfm_bench PRIVATE ${CCFM_WARNINGS})
set_target_properties(ccfm_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

find_package(benchmark REQUIRED)
add_executable(ccfm_microbench microbench.cpp)
target_link_libraries(ccfm_microbench PRIVATE ccfm::ccfm benchmark::benchmark_main)
# The private lanes helper it measures is named from src/, as in the library.
target_include_directories(ccfm_microbench PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_options(ccfm_microbench PRIVATE ${CCFM_WARNINGS})
set_target_properties(ccfm_microbench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

add_executable(ccfm_accuracy_cost accuracy_cost.cpp)
target_link_libraries(ccfm_accuracy_cost PRIVATE ccfm::ccfm)
target_compile_options(ccfm_accuracy_cost PRIVATE ${CCFM_WARNINGS})
set_target_properties(ccfm_accuracy_cost PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
