# The `volcast` Python module (docs/api.md, "Python"), built with pybind11 as
# ${CMAKE_BINARY_DIR}/python/volcast.*.so: PYTHONPATH=build/python python3 -c "import volcast".
pybind11_add_module(volcast_python MODULE volcast_module.cpp)
set_target_properties(volcast_python PROPERTIES OUTPUT_NAME volcast
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(volcast_python PRIVATE volcast::engine volcast::warnings)
# Debian's layout for modules outside the system Python's own packages
set(VOLCAST_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
    "Where cmake --install puts the Python module, relative to the prefix")
install(TARGETS volcast_python LIBRARY DESTINATION ${VOLCAST_PYTHON_INSTALL_DIR})
