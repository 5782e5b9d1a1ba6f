# A host application built against the *installed* volcast package, as docs/api.md tells a
# new user to write it. tests/CMakeLists.txt installs the build tree and builds this with
# ctest --build-and-test, so a broken install or package config fails the suite.
cmake_minimum_required(VERSION 3.20)
project(volcast_consumer LANGUAGES CXX)

find_package(volcast 0.1 CONFIG REQUIRED)

add_executable(consumer main.cpp)
target_compile_features(consumer PRIVATE cxx_std_17)
target_link_libraries(consumer PRIVATE volcast::engine)
