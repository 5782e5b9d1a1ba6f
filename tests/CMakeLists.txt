# The doctest suite: one binary, registered with ctest, plus checks with OpenEXR's tools.
add_executable(volcast_tests
  test_main.cpp
  test_camera.cpp
  test_cli.cpp
  test_image_io.cpp
  test_integrate.cpp
  test_intersect.cpp
  test_paper.cpp
  test_sampling.cpp
  test_scene.cpp
  test_transfer.cpp
)
target_include_directories(volcast_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(volcast_tests PRIVATE volcast::engine volcast::warnings doctest::doctest PNG::PNG)
target_compile_definitions(volcast_tests PRIVATE VOLCAST_CLI="$<TARGET_FILE:volcast>"
                                               VOLCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(volcast_tests volcast)
add_test(NAME unit COMMAND volcast_tests)

# The EXR the CLI writes is readable by OpenEXR's own exrheader, with our metadata.
find_program(EXRHEADER exrheader)
if(EXRHEADER)
  add_test(NAME exrheader_reads_cli_output
           COMMAND sh -c "'$<TARGET_FILE:volcast>' render --size 64x48 --quiet -o exrheader_check.exr && '${EXRHEADER}' exrheader_check.exr")
  set_tests_properties(exrheader_reads_cli_output PROPERTIES
           PASS_REGULAR_EXPRESSION "volcast:renderer \\(type string\\): \"volcast scalar reference\"")
endif()
