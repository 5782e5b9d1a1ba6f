// Image storage and comparison.
#include "volcast/image.h"

#include <cmath>
#include <limits>
#include <string>

#include "volcast/error.h"

namespace volcast {

Image::Image(int width, int height)
    : width_(width),
      height_(height),
      rgba_(4 * static_cast<std::size_t>(width) * height, 0.0f),
      depth_(static_cast<std::size_t>(width) * height, std::numeric_limits<float>::infinity()) {}

ImageDiff diff_images(const Image& a, const Image& b) {
  if (a.width() != b.width() || a.height() != b.height())
    throw InputError("images differ in size: " + std::to_string(a.width()) + "x" + std::to_string(a.height()) +
                     " and " + std::to_string(b.width()) + "x" + std::to_string(b.height()));
  ImageDiff d;
  double sum_sq = 0;
  const std::size_t n = a.rgba().size();
  for (std::size_t i = 0; i < n; ++i) {
    const double x = a.rgba()[i], y = b.rgba()[i];
    if (!std::isfinite(x) || !std::isfinite(y)) {
      // NaN, or an infinity the other image does not share: beyond any bound
      if (!(x == y)) ++d.non_finite;
      continue;
    }
    const double e = std::abs(x - y);
    d.max_abs = std::max(d.max_abs, e);
    sum_sq += e * e;
  }
  d.rmse = n ? std::sqrt(sum_sq / double(n)) : 0.0;
  if (d.non_finite > 0) d.max_abs = d.rmse = std::numeric_limits<double>::infinity();
  d.psnr = d.rmse > 0 ? 20 * std::log10(1.0 / d.rmse) : std::numeric_limits<double>::infinity();
  return d;
}

}  // namespace volcast
