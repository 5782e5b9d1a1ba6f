# The `volcast` command-line tool.
add_executable(volcast volcast_main.cpp volcast_render.cpp volcast_render_flags.cpp volcast_render_look.cpp volcast_commands.cpp volcast_movie.cpp volcast_estimate.cpp)
target_link_libraries(volcast PRIVATE volcast::engine volcast::warnings CLI11::CLI11)
# The volume writers of `volcast convert` are engine internals (engine/src/io)
target_include_directories(volcast PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
# Data-parallel frames over MPI (mpirun -np N volcast render, docs/scaling.md): where MPI and
# OpenCL are found; without MPI the same volcast, which refuses to run under mpirun
option(VOLCAST_MPI "build MPI data-parallel rendering into volcast when MPI is found" ON)
if(VOLCAST_MPI AND VOLCAST_WITH_OPENCL)
  set(MPI_CXX_SKIP_MPICXX ON)  # (the C API from C++, not the deprecated C++ bindings)
  find_package(MPI COMPONENTS CXX QUIET)
  if(MPI_CXX_FOUND)
    target_sources(volcast PRIVATE volcast_mpi.cpp)
    target_link_libraries(volcast PRIVATE MPI::MPI_CXX)
    target_compile_definitions(volcast PRIVATE VOLCAST_WITH_MPI=1)
    message(STATUS "volcast: MPI data-parallel rendering (${MPI_CXX_LIBRARIES})")
    set_property(GLOBAL PROPERTY VOLCAST_WITH_MPI ON)
  endif()
endif()
# `volcast view` runs the browser viewer (engine/python/volcast_view.py) with the Python that
# the module was built for, from the build tree or, installed, from the install tree
if(TARGET volcast_python)
  target_compile_definitions(volcast PRIVATE
    VOLCAST_PYTHON_EXECUTABLE="${Python_EXECUTABLE}"
    VOLCAST_PYTHON_BUILD_DIR="${CMAKE_BINARY_DIR}/python"
    VOLCAST_PYTHON_INSTALLED_DIR="${CMAKE_INSTALL_PREFIX}/${VOLCAST_PYTHON_INSTALL_DIR}"
    VOLCAST_INSTALLED_BIN_DIR="${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}")
endif()
install(TARGETS volcast RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# volcast-mpirun -np N ARGS: `volcast ARGS` over N MPI ranks with the flags this machine needs
configure_file(volcast-mpirun.sh ${CMAKE_CURRENT_BINARY_DIR}/volcast-mpirun COPYONLY)
install(PROGRAMS volcast-mpirun.sh DESTINATION ${CMAKE_INSTALL_BINDIR} RENAME volcast-mpirun)

# The example host application of docs/api.md: an orbit of frames with one renderer. It
# uses only the installed headers (volcast/volcast.h), as a host application would.
add_executable(volcast_orbit orbit_example.cpp)
target_link_libraries(volcast_orbit PRIVATE volcast::engine volcast::warnings)
install(TARGETS volcast_orbit RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
