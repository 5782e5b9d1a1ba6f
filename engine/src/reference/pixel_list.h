// The oracle on a list of pixels instead of the whole image: what the error estimate
// (volcast/error_estimate.h) renders. Each pixel is exactly the one the scalar renderer
// draws at (x, y) of the scene's camera.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <tuple>
#include <vector>

#include "gradient_volume.h"
#include "volcast/scene.h"

namespace volcast::reference {

struct PixelAt {
  int x = 0, y = 0;
};

struct RenderedPixel {
  float rgba[4] = {0, 0, 0, 0};  // premultiplied, as the image holds it
  double transmittance = 1;      // the volume's, where its march ended (before the background)
};

// What several renders of one scene's pixels share (the error estimate's): the volumes sampled
// (half-rounded, B-spline coefficients) by (volume, storage, interpolation), and their decoded
// gradients (one scene volume; several volumes make their own), or beyond 2^20 voxels their
// scale alone, each voxel's computed where a ray reads it (the same bits)
struct PixelCache {
  std::map<std::tuple<const Volume*, Storage, Interpolation>, std::shared_ptr<const Volume>> sampled;
  std::map<const Volume*, std::shared_ptr<const DecodedGradients>> gradients;
};

// Renders `pixels` of `scene` with the scalar oracle in the scene's precision, on
// render.threads workers; `samples` (when given) gets the primary samples taken. Throws
// InputError for a scene the scalar renderer refuses, or a pixel outside the camera.
// `cache` (when given) keeps what it makes for the next render.
std::vector<RenderedPixel> render_pixels(const Scene& scene, const std::vector<PixelAt>& pixels,
                                         std::uint64_t* samples = nullptr, PixelCache* cache = nullptr);

}  // namespace volcast::reference
