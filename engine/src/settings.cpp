// Render settings: names and validation.
#include "volcast/settings.h"

#include <cmath>
#include <string>

#include "volcast/error.h"

namespace volcast {

std::string_view to_string(Interpolation interpolation) {
  return interpolation == Interpolation::nearest ? "nearest" : "trilinear";
}

Interpolation parse_interpolation(std::string_view name) {
  if (name == "nearest") return Interpolation::nearest;
  if (name == "trilinear") return Interpolation::trilinear;
  throw InputError("unknown interpolation '" + std::string(name) + "', expected one of: nearest, trilinear");
}

std::string_view to_string(Precision precision) {
  return precision == Precision::float32 ? "float" : "double";
}

Precision parse_precision(std::string_view name) {
  if (name == "float") return Precision::float32;
  if (name == "double") return Precision::float64;
  throw InputError("unknown precision '" + std::string(name) + "', expected one of: float, double");
}

void RenderSettings::validate(const std::string& where) const {
  auto fail = [&](const std::string& key, const std::string& what) {
    throw InputError(where + "." + key + ": " + what);
  };
  if (!(std::isfinite(step) && step > 0)) fail("step", "must be a finite number > 0, got " + std::to_string(step));
  if (!(std::isfinite(early_termination) && early_termination > 0 && early_termination <= 1))
    fail("early_termination", "must be in (0, 1], got " + std::to_string(early_termination));
  if (background) {
    if (!is_finite(*background) || background->x < 0 || background->y < 0 || background->z < 0)
      fail("background", "must be three finite numbers >= 0");
  }
  if (threads < 0) fail("threads", "must be >= 0 (0 = all hardware threads), got " + std::to_string(threads));
}

}  // namespace volcast
