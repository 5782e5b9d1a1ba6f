# Benchmarks: print tables, never assert timings.
add_executable(volcast_bench_reference bench_reference.cpp)
target_link_libraries(volcast_bench_reference PRIVATE volcast::engine volcast::warnings)

add_executable(volcast_bench_render bench_render.cpp)
target_include_directories(volcast_bench_render PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(volcast_bench_render PRIVATE volcast::engine volcast::warnings)

add_executable(volcast_bench_features bench_features.cpp)
target_link_libraries(volcast_bench_features PRIVATE volcast::engine volcast::warnings)

# The analytic references use the oracle's steps (engine/src/reference/reference.h)
add_executable(volcast_bench_accuracy bench_accuracy.cpp analytic_reference.h)
target_include_directories(volcast_bench_accuracy PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(volcast_bench_accuracy PRIVATE volcast::engine volcast::warnings)

# Raw volume + scene JSON of the paper scene for bench/run_vtk_compare.sh
add_executable(volcast_export_volume export_volume.cpp)
target_link_libraries(volcast_export_volume PRIVATE volcast::engine volcast::warnings)

add_executable(volcast_bench_scaling bench_scaling.cpp)
target_include_directories(volcast_bench_scaling PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(volcast_bench_scaling PRIVATE volcast::engine volcast::warnings)

# Per-frame cost for a host application with one renderer (docs/api.md)
add_executable(volcast_bench_frames bench_frames.cpp)
target_link_libraries(volcast_bench_frames PRIVATE volcast::engine volcast::warnings)

# The per-pixel cost of sort-last compositing ("over" and Z), for docs/scaling.md's model
add_executable(volcast_bench_composite bench_composite.cpp)
target_link_libraries(volcast_bench_composite PRIVATE volcast::warnings)

# What a transfer-function edit makes again on the host: the table, the blocks' flags and the
# octants' skip distances, each timed alone (docs/performance.md, "A transfer-function edit")
add_executable(volcast_bench_edit_plan bench_edit_plan.cpp)
target_include_directories(volcast_bench_edit_plan PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(volcast_bench_edit_plan PRIVATE volcast::engine volcast::warnings)

# The error estimate against the true error and its cost (docs/accuracy.md, "The error estimate")
add_executable(volcast_bench_error_estimate bench_error_estimate.cpp)
target_link_libraries(volcast_bench_error_estimate PRIVATE volcast::engine volcast::warnings)
# A tolerance's choice against the true error and the cheapest step (docs/accuracy.md, "A tolerance")
add_executable(volcast_bench_tolerance bench_tolerance.cpp)
target_link_libraries(volcast_bench_tolerance PRIVATE volcast::engine volcast::warnings)
