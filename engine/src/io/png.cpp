// 8-bit sRGB PNG previews through libpng.
#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "io/image_files.h"
#include "io/output_files.h"
#include "volcast/error.h"
#include "volcast/image.h"

namespace volcast {

namespace {

// The sRGB transfer curve (IEC 61966-2-1) of a linear value clamped to [0, 1]
std::uint8_t to_srgb8(double linear) {
  const double x = std::clamp(linear, 0.0, 1.0);
  const double s = x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055;
  return static_cast<std::uint8_t>(std::lround(s * 255.0));
}

}  // namespace

namespace io {

void write_png_file(const Image& image, const std::string& path, const std::string& temp, std::optional<Vec3d> under) {
  const Vec3d bg = under.value_or(Vec3d(1, 1, 1));
  // Composite the premultiplied image over the background: C + (1 - A) * bg
  std::vector<std::uint8_t> rgb(3 * std::size_t(image.width()) * std::size_t(image.height()));
  for (int y = 0; y < image.height(); ++y)
    for (int x = 0; x < image.width(); ++x) {
      const float* p = image.pixel(x, y);
      const double t = 1.0 - double(p[3]);
      std::uint8_t* o = &rgb[3 * (std::size_t(y) * image.width() + x)];
      for (int c = 0; c < 3; ++c) o[c] = to_srgb8(double(p[c]) + t * bg[c]);
    }
  {
    std::FILE* f = std::fopen(temp.c_str(), "wb");
    if (!f) throw RuntimeError("cannot write '" + path + "': cannot open the temporary file");
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    if (!png || !info || setjmp(png_jmpbuf(png))) {
      png_destroy_write_struct(&png, &info);
      std::fclose(f);
      throw RuntimeError("cannot write '" + path + "': libpng failed");
    }
    png_init_io(png, f);
    png_set_IHDR(png, info, png_uint_32(image.width()), png_uint_32(image.height()), 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
    png_write_info(png, info);
    for (int y = 0; y < image.height(); ++y) png_write_row(png, &rgb[3 * std::size_t(y) * image.width()]);
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    if (std::fclose(f) != 0) throw RuntimeError("cannot write '" + path + "': close failed");
  }
}

}  // namespace io

void write_png(const Image& image, const std::string& path, std::optional<Vec3d> under) {
  io::write_output(path, "output", [&](const std::string& temp) { io::write_png_file(image, path, temp, under); });
}

}  // namespace volcast
