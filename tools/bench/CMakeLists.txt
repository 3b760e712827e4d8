# SPDX-License-Identifier: GPL-3.0-or-later
# Benchmarks (not tests): run them with tools/bench-force-loop.
find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
    message(STATUS "Google Benchmark not found: benchmarks are not built")
    return()
endif()
add_executable(dustgrow_bench_force_loop force_loop_benchmark.cpp)
target_link_libraries(dustgrow_bench_force_loop PRIVATE dustgrow_dem benchmark::benchmark)
target_include_directories(dustgrow_bench_force_loop PRIVATE "${PROJECT_SOURCE_DIR}/tests/support")
set_source_files_properties(force_loop_benchmark.cpp PROPERTIES COMPILE_OPTIONS "-O3")

add_executable(dustgrow_bench_metrics metrics_benchmark.cpp)
target_link_libraries(dustgrow_bench_metrics PRIVATE dustgrow_archive dustgrow_metrics
    benchmark::benchmark)
target_include_directories(dustgrow_bench_metrics PRIVATE "${PROJECT_SOURCE_DIR}/tests/support")

add_executable(dustgrow_bench_step step_benchmark.cpp)
target_link_libraries(dustgrow_bench_step PRIVATE dustgrow_archive dustgrow_dem benchmark::benchmark)
target_compile_definitions(dustgrow_bench_step PRIVATE
    DUSTGROW_BENCH_STATES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/states")
