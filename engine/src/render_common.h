// What every backend does the same way: the scene checks before rendering and the image
// metadata after.
#pragma once

#include "volcast/renderer.h"

namespace volcast {

// Throws InputError for a scene no backend can render: no volume, invalid camera or
// settings, a label map on a float volume, or a step (or shadow step) so small a ray would
// take more than kMaxSegmentsPerRay segments. With `float_arithmetic` (the OpenCL kernel,
// the float oracle) also for what float cannot represent: an axis longer than 2^24 voxels,
// or a length outside [1e-30, 1e30].
void check_renderable(const Scene& scene, bool float_arithmetic);

// Throws InputError when the frame's own buffers (frame_budget.h, frame_buffers: the scalar
// renderer's, or with `device_copies` the OpenCL renderer's) do not fit the memory budget
// (check_fits_in_memory); without `device_copies` (the scalar renderer's call) also when
// its samples exceed the cap (check_frame_cost). Defined in frame_budget.cpp.
void check_frame_memory(const Scene& scene, bool device_copies);
// InputError for a scene holding one brick of a larger volume (Scene::brick_of): only a
// data-parallel frame renders it
void refuse_brick_scene(const Scene& scene);
// InputError for a scene whose volume stays in its file (Scene::streamed, docs/model.md 15.1)
// on a path that reads the volume whole (`what`: "the scalar renderer"), naming the file, its
// bytes, the memory budget and what to do
void refuse_streamed_scene(const Scene& scene, const std::string& what);

// Both renderers take at most 2^24 segments per ray: float places no more exactly, and the
// double oracle at that many already takes hours for a full image
constexpr double kMaxSegmentsPerRay = 16777216.0;

// The last guard (issue 19): throws RuntimeError when the image holds a NaN or infinite
// colour or alpha, or a NaN depth, with the count and the first pixel; validation should
// have refused the input, so this names the renderer for the report.
void check_finite_image(const Image& image, const std::string& renderer);

// Fills image.metadata from the scene and the stats (renderer, device, step, ...).
void fill_metadata(Image& image, const Scene& scene, const RenderStats& stats, const std::string& renderer);

}  // namespace volcast
