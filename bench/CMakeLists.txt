# Benchmarks: print tables, never assert timings.
add_executable(volcast_bench_reference bench_reference.cpp)
target_link_libraries(volcast_bench_reference PRIVATE volcast::engine volcast::warnings)
