// The image writers without the output rules: each writes `temp` (a temporary that
// OutputFiles later moves to `path`, the name used in messages). write_exr and write_png
// are these through io::write_output; the CLI writes its EXR and PNG through one
// OutputFiles transaction.
#pragma once

#include <optional>
#include <string>

#include "volcast/image.h"

namespace volcast::io {

void write_exr_file(const Image& image, const std::string& path, const std::string& temp, ExrPixelType type);
void write_png_file(const Image& image, const std::string& path, const std::string& temp, std::optional<Vec3d> under);

}  // namespace volcast::io
