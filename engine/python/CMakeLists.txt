# The `volcast` Python module (docs/api.md, "Python"), built with pybind11 as
# ${CMAKE_BINARY_DIR}/python/volcast.*.so: PYTHONPATH=build/python python3 -c "import volcast".
pybind11_add_module(volcast_python MODULE volcast_module.cpp volcast_python_support.cpp volcast_frames.cpp
                      volcast_looks.cpp volcast_estimate.cpp)
set_target_properties(volcast_python PROPERTIES OUTPUT_NAME volcast
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(volcast_python PRIVATE volcast::engine volcast::warnings)
# Debian's layout: /usr/lib/python3/dist-packages for the system prefix, and
# lib/python3.X/dist-packages elsewhere (on sys.path for /usr/local; PYTHONPATH for others)
if(SKBUILD)
  set(python_dir .)  # pip install . (pyproject.toml): the wheel's root
elseif(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(python_dir lib/python3/dist-packages)
else()
  set(python_dir lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages)
endif()
set(VOLCAST_PYTHON_INSTALL_DIR ${python_dir} CACHE STRING
    "Where cmake --install puts the Python module, relative to the prefix")
install(TARGETS volcast_python LIBRARY DESTINATION ${VOLCAST_PYTHON_INSTALL_DIR} COMPONENT python)
# The frame batch on a Dask cluster (python3 -m volcast_batch), beside the module
configure_file(volcast_batch.py ${CMAKE_BINARY_DIR}/python/volcast_batch.py COPYONLY)
install(FILES volcast_batch.py DESTINATION ${VOLCAST_PYTHON_INSTALL_DIR} COMPONENT python)
# The browser viewer (python3 -m volcast_view, `volcast view`) and its page, beside the module
# (volcast_view_checks: a view's checks before it renders; volcast_view_guard: connections,
# Host and Origin, the log, the browser; volcast_view_source: the scene and the frames' encoding)
foreach(f volcast_view.py volcast_view_checks.py volcast_view_guard.py volcast_view_session.py volcast_view_source.py)
  configure_file(${f} ${CMAKE_BINARY_DIR}/python/${f} COPYONLY)
endforeach()
foreach(f index.html viewer.js viewer_camera.js viewer_views.js viewer_overlay.js viewer_labels.js viewer_clips.js viewer.css)
  configure_file(volcast_view_static/${f} ${CMAKE_BINARY_DIR}/python/volcast_view_static/${f} COPYONLY)
endforeach()
install(FILES volcast_view.py volcast_view_checks.py volcast_view_guard.py volcast_view_session.py volcast_view_source.py
        DESTINATION ${VOLCAST_PYTHON_INSTALL_DIR} COMPONENT python)
install(DIRECTORY volcast_view_static DESTINATION ${VOLCAST_PYTHON_INSTALL_DIR} COMPONENT python)
