// The error estimate's pixels (docs/model.md section 18, "The rays"): one in each cell of a grid
// over the image, uniformly in its cell, or with a frame drawn where the frame changes most,
// each with the weight that keeps the estimate unbiased.
#pragma once

#include <cstdint>
#include <vector>

#include "reference/pixel_list.h"
#include "volcast/image.h"

namespace volcast::estimate {

struct PixelSample {
  std::vector<reference::PixelAt> pixels;
  std::vector<double> weights;  // the pixels each stands for: its cell's mass over its density
};

// About `rays` pixels of a width x height image (every pixel when it has no more); `frame`
// (null: none) of the same size guides the draw inside each cell
PixelSample sample_pixels(int width, int height, int rays, std::uint32_t seed, const Image* frame);

}  // namespace volcast::estimate
