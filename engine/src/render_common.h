// What every backend does the same way: the scene checks before rendering and the image
// metadata after.
#pragma once

#include "volcast/renderer.h"

namespace volcast {

// Throws InputError for a scene no backend can render: no volume, invalid camera or
// settings, a label map on a float volume, or a step so small a ray would take more than
// kMaxSegmentsPerRay segments.
void check_renderable(const Scene& scene);

constexpr double kMaxSegmentsPerRay = 1e12;

// Fills image.metadata from the scene and the stats (renderer, device, step, ...).
void fill_metadata(Image& image, const Scene& scene, const RenderStats& stats, const std::string& renderer);

}  // namespace volcast
