# Benchmarks: print tables, never assert timings.
add_executable(volcast_bench_reference bench_reference.cpp)
target_link_libraries(volcast_bench_reference PRIVATE volcast::engine volcast::warnings)

add_executable(volcast_bench_render bench_render.cpp)
target_include_directories(volcast_bench_render PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(volcast_bench_render PRIVATE volcast::engine volcast::warnings)

add_executable(volcast_bench_features bench_features.cpp)
target_link_libraries(volcast_bench_features PRIVATE volcast::engine volcast::warnings)

add_executable(volcast_bench_accuracy bench_accuracy.cpp)
target_link_libraries(volcast_bench_accuracy PRIVATE volcast::engine volcast::warnings)
