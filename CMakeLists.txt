# volcast: a volume ray caster with a scalar reference renderer and OpenCL backends.
cmake_minimum_required(VERSION 3.20)
project(volcast VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VOLCAST_BUILD_TESTS "Build the test suite" ON)
option(VOLCAST_BUILD_BENCH "Build the benchmarks" ON)
option(VOLCAST_WITH_OPENCL "Build the OpenCL backend (needs OpenCL headers, opencl.hpp and an ICD loader)" ON)
option(VOLCAST_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VOLCAST_FUZZ "Build the libFuzzer targets (clang only; tests/fuzz)" OFF)
option(VOLCAST_PYTHON "Build the Python module (pybind11, NumPy)" ON)

if(VOLCAST_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Every dependency is found once, here.
find_package(Threads REQUIRED)
find_package(OpenEXR CONFIG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PNG REQUIRED)
find_package(nlohmann_json 3.10 CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(DCMTK CONFIG REQUIRED)  # DICOM series (engine/src/io/dicom.cpp); Debian's libdcmtk-dev
# OME-Zarr chunks compressed with zstd or Blosc (engine/src/io/zarr_codecs.cpp): both required,
# Debian's libzstd-dev and libblosc-dev (.ci/setup installs them)
find_path(VOLCAST_ZSTD_INCLUDE_DIR zstd.h)
find_library(VOLCAST_ZSTD_LIBRARY zstd)
find_path(VOLCAST_BLOSC_INCLUDE_DIR blosc.h)
find_library(VOLCAST_BLOSC_LIBRARY blosc)
if(NOT VOLCAST_ZSTD_INCLUDE_DIR OR NOT VOLCAST_ZSTD_LIBRARY)
  message(FATAL_ERROR "libzstd not found (Debian's libzstd-dev; .ci/setup installs it): OME-Zarr's zstd chunks need it")
endif()
if(NOT VOLCAST_BLOSC_INCLUDE_DIR OR NOT VOLCAST_BLOSC_LIBRARY)
  message(FATAL_ERROR "libblosc not found (Debian's libblosc-dev; .ci/setup installs it): OME-Zarr's Blosc chunks need it")
endif()
if(VOLCAST_WITH_OPENCL)
  find_package(OpenCL)
  find_path(VOLCAST_OPENCL_HPP_DIR CL/opencl.hpp HINTS ${OpenCL_INCLUDE_DIRS})
  if(NOT OpenCL_FOUND OR NOT VOLCAST_OPENCL_HPP_DIR)
    message(WARNING "OpenCL or CL/opencl.hpp not found: building without the OpenCL backend")
    set(VOLCAST_WITH_OPENCL OFF)
  endif()
endif()
if(VOLCAST_BUILD_TESTS)
  find_package(doctest CONFIG REQUIRED)
endif()
if(VOLCAST_PYTHON)
  include(cmake/python.cmake)
endif()

include(cmake/warnings.cmake)
include(GNUInstallDirs)

add_subdirectory(engine)
if(VOLCAST_PYTHON AND VOLCAST_PYTHON_FOUND)
  add_subdirectory(engine/python)
endif()
add_subdirectory(apps)
if(VOLCAST_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(VOLCAST_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "VOLCAST_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # Coverage feedback from the readers themselves, not only the harness (libFuzzer links
  # in the fuzz targets; the sanitizer runtime serves the other binaries' callbacks)
  target_compile_options(volcast_engine PRIVATE -fsanitize=fuzzer-no-link)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()
if(VOLCAST_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# Installation: headers, library, CLI and a package config for find_package(volcast).
include(CMakePackageConfigHelpers)
install(TARGETS volcast_engine volcast_warnings EXPORT volcastTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY engine/include/volcast ${CMAKE_CURRENT_BINARY_DIR}/engine/include/volcast
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT volcastTargets NAMESPACE volcast::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/volcast)
configure_package_config_file(cmake/volcastConfig.cmake.in
        ${CMAKE_CURRENT_BINARY_DIR}/volcastConfig.cmake
        INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/volcast)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/volcastConfigVersion.cmake
        COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/volcastConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/volcastConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/volcast)
