// Camera validation and frame (docs/model.md section 2).
#include "volcast/camera.h"

#include <cmath>
#include <cstdint>
#include <string>

#include "enum_names.h"
#include "format.h"
#include "volcast/error.h"

namespace volcast {

std::string_view to_string(Projection v) { return names::name(v); }
Projection parse_projection(std::string_view s) { return names::parse<Projection>(s, "projection"); }

void Camera::validate(const std::string& where) const {
  auto fail = [&](const std::string& key, const std::string& what) {
    throw InputError(where + "." + key + ": " + what);
  };
  if (!is_finite(eye)) fail("eye", "must be three finite numbers");
  if (!is_finite(center)) fail("center", "must be three finite numbers");
  if (!is_finite(up)) fail("up", "must be three finite numbers");
  if (!is_finite(eye - center))
    fail("eye", "eye - center overflows double: place eye and center within 1e308 of each other");
  if (scaled_length(eye - center) == 0) fail("center", "must differ from eye (the view direction is undefined)");
  if (scaled_length(up) == 0) fail("up", "must not be the zero vector");
  if (!(length(cross(scaled_normalize(up), w())) > 1e-6))
    fail("up", "must not be parallel to the view direction (eye - center)");
  if (projection == Projection::perspective && !(std::isfinite(fov_y) && fov_y > 0 && fov_y < 180))
    fail("fov_y", "must be in (0, 180) degrees, got " + num(fov_y));
  if (projection == Projection::orthographic && !(std::isfinite(view_height) && view_height > 0))
    fail("view_height", "must be a finite number > 0, got " + num(view_height));
  if (width < 1) fail("width", "must be >= 1, got " + std::to_string(width));
  if (height < 1) fail("height", "must be >= 1, got " + std::to_string(height));
  if (std::int64_t(width) * std::int64_t(height) > (std::int64_t(1) << 28))
    fail("width", std::to_string(width) + " x " + std::to_string(height) +
                      " pixels exceed the 2^28 (268435456) an image may have");
}

Vec3d Camera::w() const { return scaled_normalize(eye - center); }
Vec3d Camera::u() const { return normalize(cross(scaled_normalize(up), w())); }
Vec3d Camera::v() const { return cross(w(), u()); }

Camera::Ray Camera::ray(int px, int py) const {
  const double sx = 2 * (px + 0.5) / width - 1, sy = 1 - 2 * (py + 0.5) / height;
  const double aspect = double(width) / double(height);
  const Vec3d W = w(), U = u(), V = v();
  if (projection == Projection::orthographic)
    return {eye + (sx * aspect * view_height / 2) * U + (sy * view_height / 2) * V, -W};
  const double h = std::tan(fov_y * std::acos(-1.0) / 360);
  return {eye, normalize((sx * aspect * h) * U + (sy * h) * V - W)};
}

}  // namespace volcast
