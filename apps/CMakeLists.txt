# The `volcast` command-line tool.
add_executable(volcast volcast_main.cpp)
target_link_libraries(volcast PRIVATE volcast::engine volcast::warnings CLI11::CLI11)
# The volume writers of `volcast convert` are engine internals (engine/src/io)
target_include_directories(volcast PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
install(TARGETS volcast RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The example host application of docs/api.md: an orbit of frames with one renderer. It
# uses only the installed headers (volcast/volcast.h), as a host application would.
add_executable(volcast_orbit orbit_example.cpp)
target_link_libraries(volcast_orbit PRIVATE volcast::engine volcast::warnings)
install(TARGETS volcast_orbit RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
