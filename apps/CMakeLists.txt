# The `volcast` command-line tool.
add_executable(volcast volcast_main.cpp)
target_link_libraries(volcast PRIVATE volcast::engine volcast::warnings CLI11::CLI11)
install(TARGETS volcast RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
