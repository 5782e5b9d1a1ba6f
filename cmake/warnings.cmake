# One INTERFACE target that carries the project's warning flags.
add_library(volcast_warnings INTERFACE)
add_library(volcast::warnings ALIAS volcast_warnings)
target_compile_options(volcast_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion>)
