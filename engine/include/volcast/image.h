// A float RGBA image, premultiplied alpha, row 0 at the top, with a depth plane Z (world
// units along the primary ray, +inf where nothing was found; docs/model.md section 10) and
// metadata that the EXR writer stores as header attributes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "volcast/vec.h"

namespace volcast {

struct ImageMetadata {
  std::map<std::string, std::string> strings;
  std::map<std::string, double> numbers;
};

class Image {
 public:
  Image() = default;
  Image(int width, int height);

  int width() const { return width_; }
  int height() const { return height_; }
  float* pixel(int x, int y) { return &rgba_[4 * (static_cast<std::size_t>(y) * width_ + x)]; }
  const float* pixel(int x, int y) const { return &rgba_[4 * (static_cast<std::size_t>(y) * width_ + x)]; }
  std::vector<float>& rgba() { return rgba_; }
  const std::vector<float>& rgba() const { return rgba_; }
  float& depth(int x, int y) { return depth_[static_cast<std::size_t>(y) * width_ + x]; }
  float depth(int x, int y) const { return depth_[static_cast<std::size_t>(y) * width_ + x]; }
  std::vector<float>& depth() { return depth_; }
  const std::vector<float>& depth() const { return depth_; }
  // The per-pixel error estimate (docs/model.md section 18, "Per pixel"; the EXR's `error`
  // channel), width x height row 0 first, or empty: an image without one
  std::vector<float>& error() { return error_; }
  const std::vector<float>& error() const { return error_; }

  ImageMetadata metadata;

 private:
  int width_ = 0, height_ = 0;
  std::vector<float> rgba_;
  std::vector<float> depth_;
  std::vector<float> error_;
};

enum class ExrPixelType { float32, half };

// Writes R, G, B, A, Z (Z always 32-bit float), `error` where the image has one (32-bit float) and the metadata (attribute names "volcast:<key>") atomically: to a
// temporary file in the same directory, then renamed over `path`. On failure nothing is
// left behind and an existing `path` is untouched. The output rules of
// docs/input-errors.md hold: a symlink is followed, an existing file keeps its mode, a
// character device is written in place, and a directory, FIFO, socket or block device is
// refused (InputError, before anything is written). Write failures throw RuntimeError.
void write_exr(const Image& image, const std::string& path, ExrPixelType type = ExrPixelType::float32);

// Reads R, G, B, A, Z (a missing A reads as 1, a missing Z as +inf), `error` where the file
// has one, and the volcast metadata. Throws InputError naming the file when it cannot be
// read, is not a regular file, or declares more pixels than the memory budget holds (checked
// from the header, before the pixels are allocated).
Image read_exr(const std::string& path);

// What a PNG (which has no alpha) shows where the image is transparent when no background is
// given: a near-black, for the CLI's --png of a scene file and of a volume file alike, and
// Python's to_srgb8 and save_png (docs/model.md, "Defaults"; render.background sets another)
inline const Vec3d kPreviewBackground{0.02, 0.02, 0.03};

// Writes an 8-bit sRGB PNG preview: the premultiplied image composited over `under`
// (kPreviewBackground when unset), atomically like write_exr.
void write_png(const Image& image, const std::string& path, std::optional<Vec3d> under = std::nullopt);

// The 8-bit sRGB bytes of that preview, R G B per pixel, row 0 first: the premultiplied image
// composited over `under` (kPreviewBackground when unset), each channel clamped to [0, 1], through the
// sRGB curve (IEC 61966-2-1) and rounded to nearest
std::vector<std::uint8_t> srgb8(const Image& image, std::optional<Vec3d> under = std::nullopt);

struct ImageDiff {
  double max_abs = 0;  // over all channels; +inf when non_finite > 0
  double rmse = 0;     // over all channels; +inf when non_finite > 0
  std::uint64_t non_finite = 0;  // channels where either is NaN, or an infinity the other lacks
  double psnr = 0;     // 20 log10(1 / rmse), +inf when identical
};
// Throws InputError when the sizes differ.
ImageDiff diff_images(const Image& a, const Image& b);

}  // namespace volcast
