# volcast::engine: volume, transfer function, camera, scene, images and the renderers.
add_library(volcast_engine STATIC
  src/camera.cpp
  src/generators.cpp
  src/image.cpp
  src/io/atomic_file.cpp
  src/io/exr.cpp
  src/io/png.cpp
  src/reference/reference_renderer.cpp
  src/renderer.cpp
  src/scene.cpp
  src/settings.cpp
  src/transfer_function.cpp
  src/volume.cpp
)
add_library(volcast::engine ALIAS volcast_engine)
set_target_properties(volcast_engine PROPERTIES OUTPUT_NAME volcast EXPORT_NAME engine
                      POSITION_INDEPENDENT_CODE ON)
target_include_directories(volcast_engine
  PUBLIC  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(volcast_engine
  PUBLIC Threads::Threads
  PRIVATE volcast::warnings OpenEXR::OpenEXR PNG::PNG nlohmann_json::nlohmann_json)
