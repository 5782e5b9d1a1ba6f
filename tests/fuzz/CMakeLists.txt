# libFuzzer targets for every header parser, the scene JSON reader (issue 7), the EXR
# reader and tiny renders of fuzzed scenes on both renderers (issues 18, 19), built
# with -DVOLCAST_FUZZ=ON by clang (configure the whole build with clang and sanitizers:
# .ci/fuzz). Each ctest run is bounded by VOLCAST_FUZZ_SECONDS; its corpus starts from the
# seeds in tests/fuzz/seeds/<target> and grows in the build directory; the random seed is
# fixed, so a run explores the same inputs as any longer run before it. An input that ever
# crashed a target is added to its seeds, where every run replays it.
set(VOLCAST_FUZZ_SECONDS 30 CACHE STRING "seconds per bounded fuzz run")
foreach(target nrrd metaimage nifti nifti_gz dicom zarr scene render exr)
  add_executable(fuzz_${target} fuzz_reader.cpp)
  target_include_directories(fuzz_${target} PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${target} PRIVATE volcast::engine nlohmann_json::nlohmann_json)
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/corpus/${target})
  add_test(NAME fuzz_${target}
           COMMAND fuzz_${target} -seed=1 -max_total_time=${VOLCAST_FUZZ_SECONDS} -rss_limit_mb=1024 -timeout=10
                   -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/crash-${target}-
                   ${CMAKE_CURRENT_BINARY_DIR}/corpus/${target} ${CMAKE_CURRENT_SOURCE_DIR}/seeds/${target})
  set_tests_properties(fuzz_${target} PROPERTIES LABELS fuzz TIMEOUT 600)
endforeach()
target_compile_definitions(fuzz_nrrd PRIVATE VOLCAST_FUZZ_EXTENSION=".nrrd")
target_compile_definitions(fuzz_metaimage PRIVATE VOLCAST_FUZZ_EXTENSION=".mha")
target_compile_definitions(fuzz_nifti PRIVATE VOLCAST_FUZZ_EXTENSION=".nii")
target_compile_definitions(fuzz_nifti_gz PRIVATE VOLCAST_FUZZ_EXTENSION=".nii.gz")
# (one DICOM slice: the series of one file in its scratch directory; DCMTK parses it)
target_compile_definitions(fuzz_dicom PRIVATE VOLCAST_FUZZ_EXTENSION=".dcm")
# (an OME-Zarr store's .zattrs and level 0's .zarray, split at the first NUL byte)
target_compile_definitions(fuzz_zarr PRIVATE VOLCAST_FUZZ_ZARR=1)
target_compile_definitions(fuzz_scene PRIVATE VOLCAST_FUZZ_SCENE=1)
# (the scene reader's inputs, each rendered tiny on the scalar and the OpenCL renderer:
# issues 18 and 19; PoCL's compiler allocations are not leaks of ours, lsan_pocl.supp)
target_compile_definitions(fuzz_render PRIVATE VOLCAST_FUZZ_RENDER=1)
set_tests_properties(fuzz_render PROPERTIES
                     ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan_pocl.supp")
target_compile_definitions(fuzz_exr PRIVATE VOLCAST_FUZZ_EXTENSION=".exr" VOLCAST_FUZZ_EXR=1)
