// The 8-bit sRGB encoding of linear values (IEC 61966-2-1), as volcast's PNG previews, Python's
// to_srgb8 and the viewer's frames take it.
#pragma once

#include <cstdint>

namespace volcast::io {

// round(255 * sRGB(clamp(linear, 0, 1))), the curve's formula in double; computed by finding
// `linear` among the 255 values where the byte steps up (each found once by bisection on the
// formula itself, so the bytes are the formula's), without a power per value
std::uint8_t srgb8_of(double linear);

// The formula, a power per value (the reference srgb8_of equals)
std::uint8_t srgb8_formula(double linear);

}  // namespace volcast::io
