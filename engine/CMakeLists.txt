# volcast::engine: volume, transfer function, camera, scene, images and the renderers.
add_library(volcast_engine STATIC
  src/camera.cpp
  src/check/cases.cpp
  src/check/compare.cpp
  src/check/portability.cpp
  src/frames.cpp
  src/frame_runs.cpp
  src/passes.cpp
  src/bricks.cpp
  src/generators.cpp
  src/memory_budget.cpp
  src/image.cpp
  src/json_read.cpp
  src/io/output_files.cpp
  src/io/temporaries.cpp
  src/io/dicom.cpp
  src/io/dicom_slices.cpp
  src/io/exr.cpp
  src/io/metaimage.cpp
  src/io/nifti.cpp
  src/io/nrrd.cpp
  src/io/nrrd_header.cpp
  src/io/volume_box.cpp
  src/io/png.cpp
  src/io/srgb.cpp
  src/io/raw_file.cpp
  src/io/volume_file.cpp
  src/io/volume_io.cpp
  src/io/volume_write.cpp
  src/io/zarr.cpp
  src/io/zarr_codecs.cpp
  src/io/zarr_meta.cpp
  src/io/zarr_write.cpp
  src/lighting.cpp
  src/reference/reference_renderer.cpp
  src/reference/pixel_list.cpp
  src/estimate/error_estimate.cpp
  src/estimate/estimate_pixels.cpp
  src/estimate/tolerance.cpp
  src/preintegration.cpp
  src/transfer_table.cpp
  src/label_slots.cpp
  src/gradient_volume.cpp
  src/block_distance.cpp
  src/render_common.cpp
  src/frame_budget.cpp
  src/sampled_volume.cpp
  src/renderer.cpp
  src/scene.cpp
  src/scene_view.cpp
  src/scene_files.cpp
  src/scene_sources.cpp
  src/scene_state.cpp
  src/scene_transfer.cpp
  src/scene_volume.cpp
  src/scene_stream.cpp
  src/settings.cpp
  src/settings_table.cpp
  src/settings_keys.cpp
  src/levels.cpp
  src/scene_levels.cpp
  src/compatibility.cpp
  src/transfer_function.cpp
  src/transfer_presets.cpp
  src/colormaps.cpp
  src/colour_tables.cpp
  src/views.cpp
  src/defaults.cpp
  src/volume.cpp
  # (the OpenCL backend's parts that need no OpenCL: built and tested in every build)
  src/opencl/bands.cpp
  src/opencl/kernel_params.cpp
  src/opencl/skipping.cpp
  src/opencl/transfer_buffers.cpp
)
add_library(volcast::engine ALIAS volcast_engine)
set_target_properties(volcast_engine PROPERTIES OUTPUT_NAME volcast EXPORT_NAME engine
                      POSITION_INDEPENDENT_CODE ON)
# volcast/version.h, from the project version
configure_file(${PROJECT_SOURCE_DIR}/cmake/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/volcast/version.h @ONLY)
target_include_directories(volcast_engine
  PUBLIC  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
          $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(volcast_engine
  PUBLIC Threads::Threads
  PRIVATE volcast::warnings OpenEXR::OpenEXR OpenEXR::OpenEXRCore PNG::PNG ZLIB::ZLIB nlohmann_json::nlohmann_json
          DCMTK::dcmdata DCMTK::dcmjpeg DCMTK::dcmjpls  # DICOM: parsing, RLE; JPEG; JPEG-LS decoders
          ${VOLCAST_ZSTD_LIBRARY} ${VOLCAST_BLOSC_LIBRARY})  # OME-Zarr chunks: zstd, Blosc (engine/src/io/zarr_codecs.cpp)
target_include_directories(volcast_engine PRIVATE ${VOLCAST_ZSTD_INCLUDE_DIR} ${VOLCAST_BLOSC_INCLUDE_DIR})

# The OpenCL backend, with the kernels embedded in the library at build time
set(VOLCAST_KERNELS raycast.cl layout_probe.cl gradients.cl)
# The files raycast.cl includes, one a stage (kernels/stages/) or a driver (kernels/drivers/)
set(VOLCAST_KERNEL_PARTS shared/raycast_params.h shared/lanes.h
    stages/config.cl stages/sample.cl stages/classify.cl stages/intervals.cl stages/shade.cl stages/isosurface.cl
    stages/accumulate.cl stages/march.cl stages/project.cl
    drivers/bricks.cl drivers/one_ray.cl drivers/volumes.cl drivers/volumes_modes.cl drivers/packets_sample.cl
    drivers/packets_classify.cl drivers/packets_shade.cl drivers/packets_march.cl drivers/volumes_packets.cl)
set(VOLCAST_KERNEL_DEPENDS "")
foreach(k IN LISTS VOLCAST_KERNELS VOLCAST_KERNEL_PARTS)
  list(APPEND VOLCAST_KERNEL_DEPENDS ${PROJECT_SOURCE_DIR}/kernels/${k})
endforeach()
# Comma-separated: a CMake list would split into separate command arguments
string(REPLACE ";" "," VOLCAST_KERNEL_LIST "${VOLCAST_KERNELS}")
if(VOLCAST_WITH_OPENCL)
  add_custom_command(
    OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/kernel_sources.cpp
    COMMAND ${CMAKE_COMMAND} -DKERNEL_DIR=${PROJECT_SOURCE_DIR}/kernels
            -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/kernel_sources.cpp
            -DKERNELS=${VOLCAST_KERNEL_LIST} -P ${PROJECT_SOURCE_DIR}/cmake/embed_kernels.cmake
    DEPENDS ${VOLCAST_KERNEL_DEPENDS} ${PROJECT_SOURCE_DIR}/cmake/embed_kernels.cmake
    COMMENT "Embedding OpenCL kernels" VERBATIM)
  target_sources(volcast_engine PRIVATE
    src/opencl/cl_error.cpp
    src/opencl/device.cpp
    src/opencl/device_volume.cpp
    src/opencl/layout_probe.cpp
    src/opencl/multi_device.cpp
    src/opencl/data_parallel.cpp
    src/opencl/opencl_renderer.cpp
    src/opencl/bricked_frames.cpp
    src/opencl/streamed_bricks.cpp
    src/opencl/several_volumes.cpp
    src/opencl/program_cache.cpp
    src/opencl/program_store.cpp
    src/opencl/device_gradients.cpp
    ${CMAKE_CURRENT_BINARY_DIR}/kernel_sources.cpp)
  target_link_libraries(volcast_engine PRIVATE OpenCL::OpenCL)
  target_compile_definitions(volcast_engine PUBLIC VOLCAST_WITH_OPENCL=1)
else()
  target_sources(volcast_engine PRIVATE src/opencl/no_opencl.cpp)
endif()
