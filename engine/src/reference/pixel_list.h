// The oracle on a list of pixels instead of the whole image: what the error estimate
// (volcast/error_estimate.h) renders. Each pixel is exactly the one the scalar renderer
// draws at (x, y) of the scene's camera.
#pragma once

#include <cstdint>
#include <vector>

#include "volcast/scene.h"

namespace volcast::reference {

struct PixelAt {
  int x = 0, y = 0;
};

struct RenderedPixel {
  float rgba[4] = {0, 0, 0, 0};  // premultiplied, as the image holds it
  double transmittance = 1;      // the volume's, where its march ended (before the background)
};

// Renders `pixels` of `scene` with the scalar oracle in the scene's precision, on
// render.threads workers; `samples` (when given) gets the primary samples taken. Throws
// InputError for a scene the scalar renderer refuses, or a pixel outside the camera.
std::vector<RenderedPixel> render_pixels(const Scene& scene, const std::vector<PixelAt>& pixels,
                                         std::uint64_t* samples = nullptr);

}  // namespace volcast::reference
