// The image writers without the output rules: each writes `temp` (a temporary that
// OutputFiles later moves to `path`, the name used in messages). write_exr and write_png
// are these through io::write_output; the CLI writes its EXR and PNG through one
// OutputFiles transaction.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "volcast/image.h"

namespace volcast::io {

// The EXRs volcast reads and writes alike (so no file it writes is one it refuses to read):
// 1 to 65536 pixels a side and at most 2^28 pixels, the camera's limit (volcast/camera.h).
// check_exr_size throws InputError "cannot `verb` EXR 'path': ..." with both sizes.
constexpr std::int64_t kMaxExrSide = 65536, kMaxExrPixels = std::int64_t(1) << 28;
void check_exr_size(std::int64_t width, std::int64_t height, const std::string& path, const char* verb);

void write_exr_file(const Image& image, const std::string& path, const std::string& temp, ExrPixelType type);
void write_png_file(const Image& image, const std::string& path, const std::string& temp, std::optional<Vec3d> under);

}  // namespace volcast::io
