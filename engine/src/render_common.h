// What every backend does the same way: the scene checks before rendering and the image
// metadata after.
#pragma once

#include "volcast/renderer.h"

namespace volcast {

// Throws InputError for a scene no backend can render: no volume, invalid camera or
// settings, a label map on a float volume, or a step (or shadow step) so small a ray would
// take more than kMaxSegmentsPerRay segments. With `float_arithmetic` (the OpenCL kernel,
// the float oracle) also for what float cannot represent: more than kMaxFloatSegmentsPerRay
// segments per ray (positions t_in + k step stop being exact), an axis longer than 2^24
// voxels, or a length outside [1e-30, 1e30].
void check_renderable(const Scene& scene, bool float_arithmetic);

constexpr double kMaxSegmentsPerRay = 1e12;
constexpr double kMaxFloatSegmentsPerRay = 16777216.0;  // 2^24

// Fills image.metadata from the scene and the stats (renderer, device, step, ...).
void fill_metadata(Image& image, const Scene& scene, const RenderStats& stats, const std::string& renderer);

}  // namespace volcast
