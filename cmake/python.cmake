# Finds the Python for the bindings: an interpreter with NumPy, the Python headers and
# pybind11 (Debian: python3-dev python3-numpy pybind11-dev). Sets VOLCAST_PYTHON_FOUND and
# Python_EXECUTABLE. Without Python_EXECUTABLE given, the candidates are Debian's
# /usr/bin/python3 first (where the python3-* packages install), then python3 on PATH; the
# first that imports numpy is used (a pyenv or virtualenv python3 first on PATH often lacks
# NumPy).
set(VOLCAST_PYTHON_FOUND OFF)
if(NOT Python_EXECUTABLE)
  find_program(_volcast_path_python python3)
  foreach(candidate /usr/bin/python3 ${_volcast_path_python})
    if(EXISTS "${candidate}")
      execute_process(COMMAND "${candidate}" -c "import numpy" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
      if(rc EQUAL 0)
        set(Python_EXECUTABLE "${candidate}" CACHE FILEPATH "The Python of the volcast bindings")
        break()
      endif()
    endif()
  endforeach()
endif()
if(Python_EXECUTABLE)
  find_package(Python 3.7 COMPONENTS Interpreter Development.Module NumPy)
  if(Python_FOUND)
    set(PYBIND11_FINDPYTHON ON)
    find_package(pybind11 2.6 CONFIG QUIET)
    if(pybind11_FOUND)
      set(VOLCAST_PYTHON_FOUND ON)
    endif()
  endif()
endif()
if(NOT VOLCAST_PYTHON_FOUND)
  message(WARNING "volcast Python bindings not built: need a python3 with NumPy, its headers and pybind11 "
                  "(.ci/setup installs python3-dev python3-numpy pybind11-dev), or -DVOLCAST_PYTHON=OFF")
endif()
