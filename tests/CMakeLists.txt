# The doctest suite: one binary, registered with ctest, plus checks with OpenEXR's tools.
add_executable(volcast_tests
  test_main.cpp
  test_preclassification.cpp
  test_occlusion.cpp
  test_clipping.cpp
  test_host_depth.cpp
  test_transfer_2d.cpp
  test_time_series.cpp
  test_frames.cpp
  test_frame_runs.cpp
  test_edits.cpp
  test_bricks.cpp
  test_brick_modes.cpp
  test_bricks_sources.cpp
  test_brick_shadows.cpp
  test_brick_reads.cpp
  test_out_of_core.cpp
  test_image_sampler_kinds.cpp
  test_label_volume.cpp
  test_label_modes.cpp
  test_label_kinds.cpp
  test_volumes.cpp
  test_volumes_clipping.cpp
  test_volumes_shadows.cpp
  test_volumes_modes.cpp
  test_volumes_storage.cpp
  test_volumes_kinds.cpp
  test_volumes_packets.cpp
  test_api.cpp
  test_camera.cpp
  test_check.cpp
  test_compatibility.cpp
  test_pairwise.cpp
  test_extremes.cpp
  test_frame_budget.cpp
  test_opencl.cpp
  test_cli.cpp
  test_cli_look.cpp
  test_cli_movies.cpp
  test_defaults.cpp
  test_dicom.cpp
  test_image_io.cpp
  test_integrate.cpp
  test_intersect.cpp
  test_metaimage.cpp
  test_nifti.cpp
  test_paper.cpp
  test_preintegration.cpp
  test_preintegration_shaded.cpp
  test_sampling.cpp
  test_shading.cpp
  test_scene.cpp
  test_transfer.cpp
  test_transfer_table.cpp
  test_gradients.cpp
  test_host_threads.cpp
  test_skipping.cpp
  test_faults.cpp
  test_faults_outputs.cpp
  test_knobs.cpp
  test_error_estimate.cpp
  test_error_channel.cpp
  test_tolerance.cpp
  test_nrrd.cpp
  test_zarr.cpp
  test_levels.cpp
  test_program_store.cpp
)
target_include_directories(volcast_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(volcast_tests PRIVATE volcast::engine volcast::warnings doctest::doctest PNG::PNG OpenEXR::OpenEXR
                      ZLIB::ZLIB ${VOLCAST_ZSTD_LIBRARY} ${VOLCAST_BLOSC_LIBRARY})  # (test_zarr.cpp encodes its own chunks)
target_compile_definitions(volcast_tests PRIVATE VOLCAST_CLI="$<TARGET_FILE:volcast>"
                                               VOLCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                               VOLCAST_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/output")
if(VOLCAST_WITH_OPENCL)
  target_link_libraries(volcast_tests PRIVATE OpenCL::OpenCL)
endif()
add_dependencies(volcast_tests volcast)
# One ctest entry per doctest suite (each test file is one), so `ctest -j` runs them in
# parallel and a failure names its suite; the last entry fails if any case is outside them
set(VOLCAST_TEST_SUITES api bricks "brick modes" "brick sources" "brick shadows" "brick reads" "out of core" "image sampler kinds" levels camera check cli clipping compatibility defaults "error estimate" "error channel" tolerance pairwise "host depth" "host threads" "transfer 2d" "time series" frames "frame runs" edits "label volume" volumes "volumes clipping" "volumes shadows" "volumes modes" "volumes storage" "volumes kinds" "volumes packets" dicom extremes faults gradients "image io" integrate intersect knobs metaimage nifti
    nrrd occlusion opencl "program store" paper zarr preclassification preintegration sampling scene shading skipping transfer "transfer table")
foreach(suite IN LISTS VOLCAST_TEST_SUITES)
  string(REPLACE " " "_" suite_name "${suite}")
  add_test(NAME unit_${suite_name} COMMAND volcast_tests "--test-suite=${suite}")
  set_tests_properties(unit_${suite_name} PROPERTIES LABELS unit)
endforeach()
# The portability matrix and the host-depth, clipping, label and several volumes' clipping,
# shadow, modes, storage and kinds closed forms, their packets against one ray, the pairwise covering set, the bricks' modes and
# sources and the image sampler's kinds also on PoCL's `basic` device (one work-item at a time, no work-group
# vectoriser: the scheduling other drivers take) beside `pthread`; every suite runs both kernel
# drivers (tests/support/backends.h)
# (and api's OpenCL cases: under the sanitizer build, its suite on the pthread device alone ended
# in LeakSanitizer's tracer crashing at exit, "Tracer caught signal 11", after every case passed)
foreach(suite api check host_depth clipping label_volume volumes_clipping volumes_shadows volumes_modes volumes_storage
              volumes_kinds volumes_packets pairwise brick_modes brick_sources brick_shadows out_of_core image_sampler_kinds)
  set_tests_properties(unit_${suite} PROPERTIES ENVIRONMENT "POCL_DEVICES=pthread basic")
endforeach()
list(JOIN VOLCAST_TEST_SUITES "," all_suites)
add_test(NAME unit_every_case_in_a_listed_suite COMMAND volcast_tests --count "--test-suite-exclude=${all_suites}")
set_tests_properties(unit_every_case_in_a_listed_suite PROPERTIES LABELS unit
                     PASS_REGULAR_EXPRESSION "passing the current filters: 0\n")

# The EXR the CLI writes is readable by OpenEXR's own exrheader, with our metadata.
find_program(EXRHEADER exrheader)
if(EXRHEADER)
  add_test(NAME exrheader_reads_cli_output
           COMMAND sh -c "'$<TARGET_FILE:volcast>' render --size 64x48 --quiet -o exrheader_check.exr && '${EXRHEADER}' exrheader_check.exr")
  set_tests_properties(exrheader_reads_cli_output PROPERTIES
           PASS_REGULAR_EXPRESSION "volcast:renderer \\(type string\\): \"volcast (scalar reference|opencl)\"")
endif()

# An offline syntax check of the kernels with clang, for every specialisation switch, so a
# kernel typo fails without a device.
find_program(VOLCAST_CLANG NAMES clang clang-16 clang-15 clang-14)
if(VOLCAST_CLANG)
  set(cl_check ${VOLCAST_CLANG} -x cl -cl-std=CL1.2 -fsyntax-only -Werror -Xclang -finclude-default-header
      -I ${PROJECT_SOURCE_DIR}/kernels)
  foreach(dtype 0 1 2 3)
    add_test(NAME kernel_syntax_generic_dtype${dtype}
             COMMAND ${cl_check} -DVC_DTYPE=${dtype} ${PROJECT_SOURCE_DIR}/kernels/raycast.cl)
  endforeach()
  # name, then the switches: perspective trilinear labels background mode shading shadows cook-torrance
  # reflect refract quadrature optical-depth
  foreach(variant
      "composite_plain;0;0;0;0;0;0;0;0;0;0;0;0"
      "composite_lit;1;1;0;1;0;1;1;1;0;0;2;1"
      "composite_labels_lit;1;0;1;0;0;1;1;0;0;0;1;0"
      "composite_labels;1;0;1;1;0;0;0;0;0;0;0;1"
      "isosurface_whitted;1;1;0;1;1;1;1;1;1;1;0;0"
      "isosurface_plain;0;0;0;0;1;1;0;0;0;0;0;0"
      "mip;1;1;0;0;2;0;0;0;0;0;0;0"
      "minip;0;0;1;1;3;0;0;0;0;0;0;0"
      "average;1;1;0;0;4;0;0;0;0;0;0;0")
    list(GET variant 0 name)
    set(defines "")
    set(i 1)
    foreach(switch VC_PERSPECTIVE VC_TRILINEAR VC_LABELS VC_BACKGROUND VC_MODE VC_SHADING VC_SHADOWS
                   VC_COOK_TORRANCE VC_REFLECT VC_REFRACT VC_QUADRATURE VC_OPTICAL_DEPTH)
      list(GET variant ${i} value)
      list(APPEND defines -D${switch}=${value})
      math(EXPR i "${i} + 1")
    endforeach()
    # Catmull-Rom with the lit composite variant, the B-spline with the Whitted one, off elsewhere
    if(name STREQUAL "composite_lit")
      list(APPEND defines -DVC_CUBIC=1)
    elseif(name STREQUAL "isosurface_whitted")
      list(APPEND defines -DVC_CUBIC=2)
    else()
      list(APPEND defines -DVC_CUBIC=0)
    endif()
    # The transfer table with the control-point composites
    if(name STREQUAL "composite_plain" OR name STREQUAL "composite_lit")
      list(APPEND defines -DVC_TABLE=1)
    else()
      list(APPEND defines -DVC_TABLE=0)
    endif()
    # Precomputed gradients with the lit label composite and the plain isosurface
    if(name STREQUAL "composite_labels_lit" OR name STREQUAL "isosurface_plain")
      list(APPEND defines -DVC_GRADIENTS=1)
    else()
      list(APPEND defines -DVC_GRADIENTS=0)
    endif()
    # 2D boxes (model 5(f)) with the plain composite
    if(name STREQUAL "composite_plain")
      list(APPEND defines -DVC_BOXES=1)
    endif()
    # The host's depth and colour (model 10) with the Whitted isosurface and the lit composite
    if(name STREQUAL "isosurface_whitted" OR name STREQUAL "composite_lit")
      list(APPEND defines -DVC_HOST_DEPTH=1 -DVC_HOST_COLOUR=1)
    endif()
    list(APPEND defines -DVC_PREINTEGRATED=0 -DVC_SKIP=2)
    add_test(NAME kernel_syntax_specialised_${name}
             COMMAND ${cl_check} -DVC_DTYPE=0 -DVC_SPECIALISED=1 -DVC_INDEX32=1 ${defines}
                     ${PROJECT_SOURCE_DIR}/kernels/raycast.cl)
  endforeach()
  # Half storage, the sampler image, and pre-integration (specialised, on half in an image)
  add_test(NAME kernel_syntax_generic_half COMMAND ${cl_check} -DVC_DTYPE=4 ${PROJECT_SOURCE_DIR}/kernels/raycast.cl)
  # Several volumes (model 14): float32 voxels, an image a volume, and half voxels with
  # precomputed gradients
  add_test(NAME kernel_syntax_generic_volumes COMMAND ${cl_check} -DVC_DTYPE=3 -DVC_VOLUMES=1 ${PROJECT_SOURCE_DIR}/kernels/raycast.cl)
  # ... and several volumes in packets of rays (drivers/volumes_packets.cl), float32 and half, in
  # packets of 8 rays and of 16 (shared/lanes.h: the names of the 8-lane tests stay as they were)
  foreach(lanes 8 16)
    set(suffix "")
    if(lanes EQUAL 16)
      set(suffix "_lanes16")
    endif()
    add_test(NAME kernel_syntax_generic_volumes_packets${suffix}
             COMMAND ${cl_check} -DVC_DTYPE=3 -DVC_VOLUMES=1 -DVC_PACKETS=1 -DVC_LANES=${lanes} -DVC_INDEX32=1
                     ${PROJECT_SOURCE_DIR}/kernels/raycast.cl)
    add_test(NAME kernel_syntax_generic_volumes_packets_half${suffix}
             COMMAND ${cl_check} -DVC_DTYPE=4 -DVC_VOLUMES=1 -DVC_PACKETS=1 -DVC_LANES=${lanes} -DVC_INDEX32=1
                     ${PROJECT_SOURCE_DIR}/kernels/raycast.cl)
  endforeach()
  add_test(NAME kernel_syntax_generic_volumes_image
           COMMAND ${cl_check} -DVC_DTYPE=3 -DVC_VOLUMES=1 -DVC_IMAGE=1 ${PROJECT_SOURCE_DIR}/kernels/raycast.cl)
  add_test(NAME kernel_syntax_specialised_volumes_half
           COMMAND ${cl_check} -DVC_DTYPE=4 -DVC_VOLUMES=1 -DVC_SPECIALISED=1 -DVC_INDEX32=1 -DVC_PERSPECTIVE=1
                   -DVC_TRILINEAR=1 -DVC_CUBIC=0 -DVC_LABELS=0 -DVC_BACKGROUND=1 -DVC_MODE=0 -DVC_SHADING=1
                   -DVC_SHADOWS=1 -DVC_COOK_TORRANCE=0 -DVC_REFLECT=0 -DVC_REFRACT=0 -DVC_QUADRATURE=0
                   -DVC_OPTICAL_DEPTH=0 -DVC_PREINTEGRATED=0 -DVC_SKIP=0 -DVC_TABLE=0 -DVC_GRADIENTS=1
                   ${PROJECT_SOURCE_DIR}/kernels/raycast.cl)
  # A brick of a volume (model 15)
  add_test(NAME kernel_syntax_generic_brick COMMAND ${cl_check} -DVC_DTYPE=2 -DVC_BRICK=1 ${PROJECT_SOURCE_DIR}/kernels/raycast.cl)
  # A brick read through its own 3D image (model 15)
  add_test(NAME kernel_syntax_generic_brick_image
           COMMAND ${cl_check} -DVC_DTYPE=3 -DVC_BRICK=1 -DVC_IMAGE=1 ${PROJECT_SOURCE_DIR}/kernels/raycast.cl)
  add_test(NAME kernel_syntax_generic_image
           COMMAND ${cl_check} -DVC_DTYPE=1 -DVC_IMAGE=1 ${PROJECT_SOURCE_DIR}/kernels/raycast.cl)
  add_test(NAME kernel_syntax_specialised_preintegrated
           COMMAND ${cl_check} -DVC_DTYPE=4 -DVC_IMAGE=1 -DVC_SPECIALISED=1 -DVC_INDEX32=1 -DVC_PERSPECTIVE=1
                   -DVC_TRILINEAR=1 -DVC_CUBIC=0 -DVC_LABELS=0 -DVC_BACKGROUND=1 -DVC_MODE=0 -DVC_SHADING=0
                   -DVC_SHADOWS=0 -DVC_COOK_TORRANCE=0 -DVC_REFLECT=0 -DVC_REFRACT=0 -DVC_QUADRATURE=0
                   -DVC_OPTICAL_DEPTH=1 -DVC_PREINTEGRATED=1 -DVC_SKIP=0 -DVC_TABLE=0 -DVC_GRADIENTS=0 ${PROJECT_SOURCE_DIR}/kernels/raycast.cl)
  # Pre-integration shaded (model 5(c)): precomputed gradients, shadow rays and occlusion, and in a brick
  add_test(NAME kernel_syntax_specialised_preintegrated_shaded
           COMMAND ${cl_check} -DVC_DTYPE=2 -DVC_SPECIALISED=1 -DVC_INDEX32=1 -DVC_PERSPECTIVE=0
                   -DVC_TRILINEAR=1 -DVC_CUBIC=0 -DVC_LABELS=0 -DVC_BACKGROUND=0 -DVC_MODE=0 -DVC_SHADING=1
                   -DVC_SHADOWS=1 -DVC_COOK_TORRANCE=1 -DVC_REFLECT=0 -DVC_REFRACT=0 -DVC_QUADRATURE=0
                   -DVC_OPTICAL_DEPTH=0 -DVC_PREINTEGRATED=1 -DVC_SKIP=0 -DVC_TABLE=0 -DVC_GRADIENTS=1
                   -DVC_OCCLUSION=1 ${PROJECT_SOURCE_DIR}/kernels/raycast.cl)
  add_test(NAME kernel_syntax_specialised_preintegrated_shaded_brick
           COMMAND ${cl_check} -DVC_DTYPE=4 -DVC_SPECIALISED=1 -DVC_INDEX32=1 -DVC_BRICK=1 -DVC_PERSPECTIVE=1
                   -DVC_TRILINEAR=0 -DVC_CUBIC=1 -DVC_LABELS=0 -DVC_BACKGROUND=1 -DVC_MODE=0 -DVC_SHADING=1
                   -DVC_SHADOWS=0 -DVC_COOK_TORRANCE=0 -DVC_REFLECT=0 -DVC_REFRACT=0 -DVC_QUADRATURE=0
                   -DVC_OPTICAL_DEPTH=1 -DVC_PREINTEGRATED=1 -DVC_SKIP=0 -DVC_TABLE=0 -DVC_GRADIENTS=0
                   ${PROJECT_SOURCE_DIR}/kernels/raycast.cl)
  # Pre-classification (model 5(e)): opacity-weighted labels shaded with shadows, skipping along rays
  add_test(NAME kernel_syntax_specialised_preclassified
           COMMAND ${cl_check} -DVC_DTYPE=0 -DVC_SPECIALISED=1 -DVC_INDEX32=1 -DVC_PERSPECTIVE=1
                   -DVC_TRILINEAR=0 -DVC_CUBIC=0 -DVC_LABELS=1 -DVC_BACKGROUND=0 -DVC_MODE=0 -DVC_SHADING=1
                   -DVC_SHADOWS=1 -DVC_COOK_TORRANCE=1 -DVC_REFLECT=0 -DVC_REFRACT=0 -DVC_QUADRATURE=0
                   -DVC_OPTICAL_DEPTH=0 -DVC_PREINTEGRATED=0 -DVC_PRECLASSIFIED=2 -DVC_SKIP=2 -DVC_TABLE=0
                   -DVC_GRADIENTS=0 ${PROJECT_SOURCE_DIR}/kernels/raycast.cl)
  # Pre-classification through the sampler image (model 5(e)): a uint16 brick's voxels read
  # unfiltered into the value rows, shaded with shadows
  add_test(NAME kernel_syntax_specialised_preclassified_image_brick
           COMMAND ${cl_check} -DVC_DTYPE=1 -DVC_IMAGE=1 -DVC_BRICK=1 -DVC_SPECIALISED=1 -DVC_INDEX32=1
                   -DVC_PERSPECTIVE=1 -DVC_TRILINEAR=1 -DVC_CUBIC=0 -DVC_LABELS=0 -DVC_BACKGROUND=1 -DVC_MODE=0
                   -DVC_SHADING=1 -DVC_SHADOWS=1 -DVC_COOK_TORRANCE=0 -DVC_REFLECT=0 -DVC_REFRACT=0 -DVC_QUADRATURE=0
                   -DVC_OPTICAL_DEPTH=0 -DVC_PREINTEGRATED=0 -DVC_PRECLASSIFIED=1 -DVC_VALUE_ROWS=1 -DVC_SKIP=2
                   -DVC_TABLE=0 -DVC_GRADIENTS=0 ${PROJECT_SOURCE_DIR}/kernels/raycast.cl)
  # Functions by label of every kind (model 5(g)): the B-spline's label maps and 2D boxes shaded
  # with shadows in a brick; the image sampler's tabulated control points in a mip
  add_test(NAME kernel_syntax_specialised_by_label_bspline_brick
           COMMAND ${cl_check} -DVC_DTYPE=1 -DVC_SPECIALISED=1 -DVC_INDEX32=1 -DVC_BRICK=1 -DVC_PERSPECTIVE=1
                   -DVC_TRILINEAR=0 -DVC_CUBIC=2 -DVC_LABELS=0 -DVC_BY_LABEL=1 -DVC_BACKGROUND=1 -DVC_MODE=0
                   -DVC_SHADING=1 -DVC_SHADOWS=1 -DVC_COOK_TORRANCE=0 -DVC_REFLECT=0 -DVC_REFRACT=0 -DVC_QUADRATURE=0
                   -DVC_OPTICAL_DEPTH=0 -DVC_PREINTEGRATED=0 -DVC_SKIP=2 -DVC_TABLE=0 -DVC_GRADIENTS=0
                   ${PROJECT_SOURCE_DIR}/kernels/raycast.cl)
  add_test(NAME kernel_syntax_specialised_by_label_image
           COMMAND ${cl_check} -DVC_DTYPE=3 -DVC_IMAGE=1 -DVC_SPECIALISED=1 -DVC_INDEX32=1 -DVC_PERSPECTIVE=0
                   -DVC_TRILINEAR=1 -DVC_CUBIC=0 -DVC_LABELS=0 -DVC_BY_LABEL=1 -DVC_BACKGROUND=0 -DVC_MODE=2
                   -DVC_SHADING=0 -DVC_SHADOWS=0 -DVC_COOK_TORRANCE=0 -DVC_REFLECT=0 -DVC_REFRACT=0 -DVC_QUADRATURE=0
                   -DVC_OPTICAL_DEPTH=0 -DVC_PREINTEGRATED=0 -DVC_SKIP=1 -DVC_TABLE=1 -DVC_GRADIENTS=0
                   ${PROJECT_SOURCE_DIR}/kernels/raycast.cl)
  # The packet kernel, in packets of 8 rays and of 16: tabulated points shaded with shadows, and labels
  foreach(lanes 8 16)
    set(suffix "")
    if(lanes EQUAL 16)
      set(suffix "_lanes16")
    endif()
    add_test(NAME kernel_syntax_specialised_packets_points${suffix}
             COMMAND ${cl_check} -DVC_DTYPE=2 -DVC_SPECIALISED=1 -DVC_INDEX32=1 -DVC_SHORT_AXES=1 -DVC_PACKETS=1
                     -DVC_LANES=${lanes} -DVC_PERSPECTIVE=1 -DVC_TRILINEAR=1 -DVC_CUBIC=0 -DVC_LABELS=0 -DVC_BACKGROUND=1 -DVC_MODE=0
                     -DVC_SHADING=1 -DVC_SHADOWS=1 -DVC_COOK_TORRANCE=1 -DVC_REFLECT=0 -DVC_REFRACT=0 -DVC_QUADRATURE=2
                     -DVC_OPTICAL_DEPTH=0 -DVC_PREINTEGRATED=0 -DVC_SKIP=1 -DVC_TABLE=1 -DVC_GRADIENTS=1 -DVC_HOST_DEPTH=1
                     -DVC_HOST_COLOUR=1 ${PROJECT_SOURCE_DIR}/kernels/raycast.cl)
    add_test(NAME kernel_syntax_specialised_packets_labels${suffix}
             COMMAND ${cl_check} -DVC_DTYPE=0 -DVC_SPECIALISED=1 -DVC_INDEX32=1 -DVC_SHORT_AXES=1 -DVC_PACKETS=1
                     -DVC_LANES=${lanes} -DVC_PERSPECTIVE=0 -DVC_TRILINEAR=0 -DVC_CUBIC=0 -DVC_LABELS=1 -DVC_BACKGROUND=0 -DVC_MODE=0
                     -DVC_SHADING=0 -DVC_SHADOWS=0 -DVC_COOK_TORRANCE=0 -DVC_REFLECT=0 -DVC_REFRACT=0 -DVC_QUADRATURE=0
                     -DVC_OPTICAL_DEPTH=0 -DVC_PREINTEGRATED=0 -DVC_SKIP=2 -DVC_TABLE=0 -DVC_GRADIENTS=0 ${PROJECT_SOURCE_DIR}/kernels/raycast.cl)
    # The packet kernel pre-classifying (model 5(e)): opacity-weighted control points of int16, shaded
    add_test(NAME kernel_syntax_specialised_packets_preclassified${suffix}
             COMMAND ${cl_check} -DVC_DTYPE=3 -DVC_SPECIALISED=1 -DVC_INDEX32=1 -DVC_SHORT_AXES=1 -DVC_PACKETS=1
                     -DVC_LANES=${lanes} -DVC_PERSPECTIVE=1 -DVC_TRILINEAR=1 -DVC_CUBIC=0 -DVC_LABELS=0 -DVC_BACKGROUND=0 -DVC_MODE=0
                     -DVC_SHADING=1 -DVC_SHADOWS=0 -DVC_COOK_TORRANCE=0 -DVC_REFLECT=0 -DVC_REFRACT=0 -DVC_QUADRATURE=0
                     -DVC_OPTICAL_DEPTH=0 -DVC_PREINTEGRATED=0 -DVC_PRECLASSIFIED=2 -DVC_SKIP=2 -DVC_TABLE=0
                     -DVC_GRADIENTS=1 ${PROJECT_SOURCE_DIR}/kernels/raycast.cl)
  endforeach()
  add_test(NAME kernel_syntax_native_math
           COMMAND ${cl_check} -DVC_DTYPE=3 -DVC_NATIVE_MATH=1 ${PROJECT_SOURCE_DIR}/kernels/raycast.cl)
  add_test(NAME kernel_syntax_layout_probe COMMAND ${cl_check} ${PROJECT_SOURCE_DIR}/kernels/layout_probe.cl)
else()
  message(WARNING "clang not found: the offline OpenCL kernel syntax check is not registered (.ci/setup installs it)")
endif()

# volcast check end to end on this machine's devices: its exit status (0 only if every case
# of every device passes) and its PASS lines (tests/check_cli.sh)
if(VOLCAST_WITH_OPENCL)
  add_test(NAME volcast_check_cli COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_cli.sh $<TARGET_FILE:volcast>)
  set_tests_properties(volcast_check_cli PROPERTIES SKIP_RETURN_CODE 77)
endif()

# Data-parallel frames over MPI at 1 to 4 ranks against one process (where volcast has MPI)
get_property(volcast_mpi GLOBAL PROPERTY VOLCAST_WITH_MPI)
find_program(VOLCAST_MPIRUN mpirun)
if(volcast_mpi AND VOLCAST_MPIRUN)
  add_test(NAME mpi_render COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi_render.sh $<TARGET_FILE:volcast>
                                   ${CMAKE_CURRENT_BINARY_DIR}/mpi_render)
  set_tests_properties(mpi_render PROPERTIES PASS_REGULAR_EXPRESSION "mpi_render: passed" SKIP_REGULAR_EXPRESSION "no OpenCL device")
  # (Open MPI keeps its allocations to the end of the process: LeakSanitizer would report them)
  if(VOLCAST_SANITIZE)
    set_tests_properties(mpi_render PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
  endif()
elseif(VOLCAST_WITH_OPENCL)
  message(STATUS "volcast: MPI not found: the mpi_render test is not registered (.ci/setup installs Open MPI)")
endif()

# The installed package: install this build tree into a scratch prefix, build the consumer
# project against it (find_package(volcast CONFIG)), and check its image against the CLI's.
# (Not in the sanitizer build: the consumer does not carry the sanitizer flags.)
if(NOT VOLCAST_SANITIZE)
  set(install_prefix ${CMAKE_CURRENT_BINARY_DIR}/package-install)
  add_test(NAME package_install
           COMMAND ${CMAKE_COMMAND} -E rm -rf ${install_prefix} ${CMAKE_CURRENT_BINARY_DIR}/consumer-build)
  add_test(NAME package_install_tree COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${install_prefix})
  set_tests_properties(package_install PROPERTIES FIXTURES_SETUP package_clean)
  set_tests_properties(package_install_tree PROPERTIES FIXTURES_REQUIRED package_clean FIXTURES_SETUP package)
  add_test(NAME package_consumer_builds_and_renders
           COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test ${CMAKE_CURRENT_SOURCE_DIR}/consumer
                   ${CMAKE_CURRENT_BINARY_DIR}/consumer-build
                   --build-generator ${CMAKE_GENERATOR}
                   --build-options -DCMAKE_PREFIX_PATH=${install_prefix} -DCMAKE_BUILD_TYPE=Release
                                   -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
                   --test-command ${CMAKE_CURRENT_BINARY_DIR}/consumer-build/consumer
                                  ${CMAKE_CURRENT_BINARY_DIR}/consumer.exr)
  set_tests_properties(package_consumer_builds_and_renders PROPERTIES FIXTURES_REQUIRED package
                       FIXTURES_SETUP consumer_image PASS_REGULAR_EXPRESSION "rendered with backend: scalar")
  # The same scene through the installed CLI: the images agree exactly
  add_test(NAME package_consumer_matches_cli
           COMMAND sh -c "'${install_prefix}/bin/volcast' render --size 64x64 --backend scalar --quiet -o cli_64.exr && '${install_prefix}/bin/volcast' diff --max-abs 0 cli_64.exr '${CMAKE_CURRENT_BINARY_DIR}/consumer.exr'")
  set_tests_properties(package_consumer_matches_cli PROPERTIES FIXTURES_REQUIRED "package;consumer_image")
  # The installed Python module, where docs/api.md says it is
  if(TARGET volcast_python)
    add_test(NAME package_python_module
             COMMAND ${Python_EXECUTABLE} -c "import sys, volcast; assert volcast.__file__.startswith(sys.argv[1]), volcast.__file__; s = volcast.default_scene(); s.camera.width = s.camera.height = 16; assert volcast.Renderer('scalar').render(s)[..., 3].max() > 0.5; print('installed module OK')"
                     ${install_prefix}/${VOLCAST_PYTHON_INSTALL_DIR})
    set_tests_properties(package_python_module PROPERTIES FIXTURES_REQUIRED package
                         ENVIRONMENT "PYTHONPATH=${install_prefix}/${VOLCAST_PYTHON_INSTALL_DIR}"
                         PASS_REGULAR_EXPRESSION "installed module OK")
  endif()
endif()
# `pip install .` (pyproject.toml) into a new virtual environment: the module and the viewer
# without PYTHONPATH (tests/package_pip.sh; skipped, with the reason, where PyPI is out of reach)
if(TARGET volcast_python)
  add_test(NAME package_pip COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package_pip.sh ${PROJECT_SOURCE_DIR}
                                    ${CMAKE_BINARY_DIR}/package_pip)
  set_tests_properties(package_pip PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 1800)
endif()

# The Python module through pytest (Debian's python3-pytest), against the built module and CLI
if(TARGET volcast_python)
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import pytest" RESULT_VARIABLE no_pytest OUTPUT_QUIET ERROR_QUIET)
  if(no_pytest)
    message(WARNING "pytest not found for ${Python_EXECUTABLE}: the Python tests are not registered (.ci/setup installs python3-pytest)")
  else()
    add_test(NAME python COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
    set_tests_properties(python PROPERTIES TIMEOUT 600 ENVIRONMENT
      "PYTHONPATH=${PROJECT_BINARY_DIR}/python;VOLCAST_CLI=$<TARGET_FILE:volcast>;VOLCAST_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
    # The browser viewer (volcast view): its server, and the page in Debian's chromium headless
    # (tests/browser; CI=true in the environment makes a missing selenium or aiohttp a failure)
    add_test(NAME view COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/browser)
    set_tests_properties(view PROPERTIES TIMEOUT 900 ENVIRONMENT
      "PYTHONPATH=${PROJECT_BINARY_DIR}/python;VOLCAST_CLI=$<TARGET_FILE:volcast>;VOLCAST_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endif()
endif()

# Every results file that docs/ and README.md cite is a file of the repository
# (bench/doc_sources.py; needs git and a checkout, so not from a source archive)
find_program(VOLCAST_GIT git)
find_program(VOLCAST_PYTHON3 python3)
if(VOLCAST_GIT AND VOLCAST_PYTHON3 AND EXISTS ${PROJECT_SOURCE_DIR}/.git)
  add_test(NAME docs_cite_committed_results COMMAND ${VOLCAST_PYTHON3} ${PROJECT_SOURCE_DIR}/bench/doc_sources.py)
endif()

# The applications use the public API and the app-support library (engine/src/app_support.h)
# only: no other engine header
add_test(NAME apps_use_the_public_api_and_app_support
         COMMAND sh -c "! grep -n '#include \"' ${PROJECT_SOURCE_DIR}/apps/*.cpp ${PROJECT_SOURCE_DIR}/apps/*.h | grep -v '#include \"volcast/\\|#include \"volcast_\\|#include \"app_support.h\"'")
