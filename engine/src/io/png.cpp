// 8-bit sRGB PNG previews through libpng.
#include <png.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "io/image_files.h"
#include "io/output_files.h"
#include "io/srgb.h"
#include "parallel_for.h"
#include "volcast/error.h"
#include "volcast/image.h"

namespace volcast {

namespace {

// libpng's output through stdio, keeping the system's reason for a failed write (ENOSPC,
// EFBIG) and libpng's own message, which its defaults print to stderr and drop
struct PngSink {
  std::FILE* file = nullptr;
  int write_errno = 0;
  std::string message;
};

extern "C" void png_sink_error(png_structp png, png_const_charp message) {
  static_cast<PngSink*>(png_get_error_ptr(png))->message = message ? message : "error";
  png_longjmp(png, 1);
}

extern "C" void png_sink_warning(png_structp, png_const_charp) {}

extern "C" void png_sink_write(png_structp png, png_bytep data, png_size_t size) {
  auto* sink = static_cast<PngSink*>(png_get_io_ptr(png));
  errno = 0;
  if (std::fwrite(data, 1, size, sink->file) != size) {
    sink->write_errno = errno ? errno : EIO;
    png_error(png, "write failed");
  }
}

extern "C" void png_sink_flush(png_structp png) {
  auto* sink = static_cast<PngSink*>(png_get_io_ptr(png));
  if (std::fflush(sink->file) != 0) {
    sink->write_errno = errno ? errno : EIO;
    png_error(png, "flush failed");
  }
}

}  // namespace

namespace io {

void write_png_file(const Image& image, const std::string& path, const std::string& temp, std::optional<Vec3d> under) {
  const std::vector<std::uint8_t> rgb = srgb8(image, under);
  {
    PngSink sink;
    sink.file = std::fopen(temp.c_str(), "wb");
    if (!sink.file)
      throw RuntimeError("cannot write '" + path + "': cannot open the temporary file '" + temp + "': " +
                         std::strerror(errno));
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &sink, png_sink_error, png_sink_warning);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    if (!png || !info || setjmp(png_jmpbuf(png))) {
      png_destroy_write_struct(&png, &info);
      std::fclose(sink.file);
      throw RuntimeError("cannot write '" + path + "': " +
                         (sink.write_errno ? "writing the temporary file '" + temp + "': " + std::strerror(sink.write_errno)
                                           : "libpng: " + (sink.message.empty() ? std::string("out of memory") : sink.message)));
    }
    png_set_write_fn(png, &sink, png_sink_write, png_sink_flush);
    png_set_IHDR(png, info, png_uint_32(image.width()), png_uint_32(image.height()), 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
    png_write_info(png, info);
    for (int y = 0; y < image.height(); ++y) png_write_row(png, &rgb[3 * std::size_t(y) * image.width()]);
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    // (the last buffered bytes reach the file here: a full disk may say so only now)
    if (std::fclose(sink.file) != 0)
      throw RuntimeError("cannot write '" + path + "': closing the temporary file '" + temp + "': " + std::strerror(errno));
  }
}

}  // namespace io

std::vector<std::uint8_t> srgb8(const Image& image, std::optional<Vec3d> under) {
  const Vec3d bg = under.value_or(kPreviewBackground);
  // Composite the premultiplied image over the background: C + (1 - A) * bg
  // (rows on the host's threads: a viewer's frame is encoded at every pass)
  std::vector<std::uint8_t> rgb(3 * std::size_t(image.width()) * std::size_t(image.height()));
  parallel_for(std::uint64_t(image.height()), [&](std::uint64_t y0, std::uint64_t y1) {
    for (int y = int(y0); y < int(y1); ++y)
      for (int x = 0; x < image.width(); ++x) {
        const float* p = image.pixel(x, y);
        const double t = 1.0 - double(p[3]);
        std::uint8_t* o = &rgb[3 * (std::size_t(y) * image.width() + x)];
        for (int c = 0; c < 3; ++c) o[c] = io::srgb8_of(double(p[c]) + t * bg[c]);
      }
  }, 0, 64);
  return rgb;
}

void write_png(const Image& image, const std::string& path, std::optional<Vec3d> under) {
  io::write_output(path, "output", [&](const std::string& temp) { io::write_png_file(image, path, temp, under); });
}

}  // namespace volcast
